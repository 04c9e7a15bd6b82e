within ServoLab.Electrical;
model DCSupply "Constant DC voltage source that also reports the current it delivers"
  import SI = ServoLab.SIunits;
  extends ServoLab.Electrical.Interfaces.OnePort;
  parameter SI.Voltage V(start=12) "Supply voltage";
  SI.Current i_out = -i "Current delivered from pin p into the circuit";
equation
  v = V;
  annotation (Documentation(info="<html>
<p>Ideal DC supply of voltage <code>V</code> (a one-port with <code>v = V</code>); <code>i_out = -i</code> is the current it delivers into the circuit from pin <code>p</code>.</p>
</html>"));
end DCSupply;
