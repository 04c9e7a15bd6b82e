within ServoLab.Electrical;
model Ground "Ground node (potential zero)"
  ServoLab.Interfaces.Pin p "Ground pin";
equation
  p.v = 0;
end Ground;
