within ServoLab.Electrical;
model DCSupply "Constant DC voltage source that also reports the current it delivers"
  import SI = ServoLab.SIunits;
  extends ServoLab.Interfaces.OnePort;
  parameter SI.Voltage V(start=12) "Supply voltage";
  SI.Current i_out = -i "Current delivered from pin p into the circuit";
equation
  v = V;
end DCSupply;
