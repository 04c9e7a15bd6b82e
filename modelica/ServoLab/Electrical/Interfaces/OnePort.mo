within ServoLab.Electrical.Interfaces;
partial model OnePort "Component with two electrical pins p and n and current i from p to n"
  import SI = ServoLab.SIunits;
  SI.Voltage v "Voltage drop between the two pins (= p.v - n.v)";
  SI.Current i "Current flowing from pin p to pin n";
  PositivePin p "Positive electrical pin";
  NegativePin n "Negative electrical pin";
equation
  v = p.v - n.v;
  0 = p.i + n.i;
  i = p.i;
  annotation (Documentation(info="<html>
<p>Partial model of a component with two pins through which the same current <code>i</code> flows (from <code>p</code> to <code>n</code>) and the voltage <code>v = p.v - n.v</code>; resistors, inductors, sources and sensors extend it.</p>
</html>"));
end OnePort;
