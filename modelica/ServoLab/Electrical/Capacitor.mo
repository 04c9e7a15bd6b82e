within ServoLab.Electrical;
model Capacitor "Ideal linear capacitor"
  import SI = ServoLab.SIunits;
  extends ServoLab.Electrical.Interfaces.OnePort(v(start=0));
  parameter SI.Capacitance C(start=1) "Capacitance";
equation
  i = C*der(v);
  annotation (Documentation(info="<html>
<p>Ideal linear capacitor: <code>i = C*der(v)</code>.</p>
</html>"));
end Capacitor;
