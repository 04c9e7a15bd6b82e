within ServoLab.Electrical;
model VoltageSensor "Sensor to measure the voltage between two pins"
  ServoLab.Interfaces.PositivePin p "Positive pin";
  ServoLab.Interfaces.NegativePin n "Negative pin";
  ServoLab.Interfaces.RealOutput v(unit="V") "Voltage between pin p and n (= p.v - n.v) as output signal";
equation
  p.i = 0;
  n.i = 0;
  v = p.v - n.v;
end VoltageSensor;
