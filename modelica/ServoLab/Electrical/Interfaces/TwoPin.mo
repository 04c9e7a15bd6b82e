within ServoLab.Interfaces;
partial model TwoPin "Component with two electrical pins p and n and voltage v across"
  import SI = ServoLab.SIunits;
  SI.Voltage v "Voltage drop between the two pins (= p.v - n.v)";
  PositivePin p "Positive electrical pin";
  NegativePin n "Negative electrical pin";
equation
  v = p.v - n.v;
end TwoPin;
