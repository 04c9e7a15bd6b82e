within ServoLab.Interfaces;
connector BooleanInput = input Boolean "'input Boolean' as connector";
