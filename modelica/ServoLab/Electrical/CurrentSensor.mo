within ServoLab.Electrical;
model CurrentSensor "Sensor to measure the current in a branch"
  ServoLab.Electrical.Interfaces.PositivePin p "Positive pin";
  ServoLab.Electrical.Interfaces.NegativePin n "Negative pin";
  ServoLab.Blocks.Interfaces.RealOutput i(unit="A") "Current in the branch from p to n as output signal";
equation
  p.v = n.v;
  p.i = i;
  n.i = -i;
  annotation (Documentation(info="<html>
<p>Ideal current sensor: no voltage drop, the current from <code>p</code> to <code>n</code> as the output signal <code>i</code>.</p>
</html>"));
end CurrentSensor;
