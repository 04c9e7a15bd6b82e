within ServoLab.Electrical;
model Capacitor "Ideal linear capacitor"
  import SI = ServoLab.SIunits;
  extends ServoLab.Interfaces.OnePort(v(start=0));
  parameter SI.Capacitance C(start=1) "Capacitance";
equation
  i = C*der(v);
end Capacitor;
