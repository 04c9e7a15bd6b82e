within ServoLab.Electrical;
model Resistor "Ideal linear resistor"
  import SI = ServoLab.SIunits;
  extends ServoLab.Interfaces.OnePort;
  parameter SI.Resistance R(start=1) "Resistance";
equation
  v = R*i;
end Resistor;
