within ServoLab.Electrical;
model Inductor "Ideal linear inductor"
  import SI = ServoLab.SIunits;
  extends ServoLab.Interfaces.OnePort(i(start=0));
  parameter SI.Inductance L(start=1) "Inductance";
equation
  L*der(i) = v;
end Inductor;
