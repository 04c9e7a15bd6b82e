within ServoLab.Electrical;
model ConstantVoltage "Source for constant voltage"
  import SI = ServoLab.SIunits;
  extends ServoLab.Interfaces.OnePort;
  parameter SI.Voltage V(start=1) "Value of constant voltage";
equation
  v = V;
end ConstantVoltage;
