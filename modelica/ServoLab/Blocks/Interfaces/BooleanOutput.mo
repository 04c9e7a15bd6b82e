within ServoLab.Interfaces;
connector BooleanOutput = output Boolean "'output Boolean' as connector";
