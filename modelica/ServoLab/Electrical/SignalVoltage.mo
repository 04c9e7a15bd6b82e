within ServoLab.Electrical;
model SignalVoltage "Generic voltage source using the input signal as source voltage"
  import SI = ServoLab.SIunits;
  ServoLab.Electrical.Interfaces.PositivePin p "Positive electrical pin";
  ServoLab.Electrical.Interfaces.NegativePin n "Negative electrical pin";
  ServoLab.Blocks.Interfaces.RealInput v(unit="V") "Voltage between pin p and n (= p.v - n.v) as input signal";
  SI.Current i "Current flowing from pin p to pin n";
equation
  v = p.v - n.v;
  0 = p.i + n.i;
  i = p.i;
  annotation (Documentation(info="<html>
<p>Ideal voltage source whose voltage <code>p.v - n.v</code> is the input signal <code>v</code>.</p>
</html>"));
end SignalVoltage;
