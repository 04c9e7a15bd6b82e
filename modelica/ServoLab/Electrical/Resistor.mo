within ServoLab.Electrical;
model Resistor "Ideal linear resistor"
  import SI = ServoLab.SIunits;
  extends ServoLab.Electrical.Interfaces.OnePort;
  parameter SI.Resistance R(start=1) "Resistance";
equation
  v = R*i;
  annotation (Documentation(info="<html>
<p>Ideal linear resistor: <code>v = R*i</code>.</p>
</html>"));
end Resistor;
