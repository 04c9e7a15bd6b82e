within ServoLab.Interfaces;
connector IntegerInput = input Integer "'input Integer' as connector";
