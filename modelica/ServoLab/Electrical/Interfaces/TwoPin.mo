within ServoLab.Electrical.Interfaces;
partial model TwoPin "Component with two electrical pins p and n and voltage v across"
  import SI = ServoLab.SIunits;
  SI.Voltage v "Voltage drop between the two pins (= p.v - n.v)";
  PositivePin p "Positive electrical pin";
  NegativePin n "Negative electrical pin";
equation
  v = p.v - n.v;
  annotation (Documentation(info="<html>
<p>Partial model of a component with two pins and the voltage <code>v = p.v - n.v</code> across them; no current balance (for components that are not one-ports).</p>
</html>"));
end TwoPin;
