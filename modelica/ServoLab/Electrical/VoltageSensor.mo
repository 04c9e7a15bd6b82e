within ServoLab.Electrical;
model VoltageSensor "Sensor to measure the voltage between two pins"
  ServoLab.Electrical.Interfaces.PositivePin p "Positive pin";
  ServoLab.Electrical.Interfaces.NegativePin n "Negative pin";
  ServoLab.Blocks.Interfaces.RealOutput v(unit="V") "Voltage between pin p and n (= p.v - n.v) as output signal";
equation
  p.i = 0;
  n.i = 0;
  v = p.v - n.v;
  annotation (Documentation(info="<html>
<p>Ideal voltage sensor: no current, the voltage <code>p.v - n.v</code> as the output signal <code>v</code>.</p>
</html>"));
end VoltageSensor;
