within ServoLab.Electrical;
model Ground "Ground node (potential zero)"
  ServoLab.Electrical.Interfaces.Pin p "Ground pin";
equation
  p.v = 0;
  annotation (Documentation(info="<html>
<p>Ground node: the potential of its pin is zero. Every circuit needs one.</p>
</html>"));
end Ground;
