within ServoLab.Electrical;
model CurrentSensor "Sensor to measure the current in a branch"
  ServoLab.Interfaces.PositivePin p "Positive pin";
  ServoLab.Interfaces.NegativePin n "Negative pin";
  ServoLab.Interfaces.RealOutput i(unit="A") "Current in the branch from p to n as output signal";
equation
  p.v = n.v;
  p.i = i;
  n.i = -i;
end CurrentSensor;
