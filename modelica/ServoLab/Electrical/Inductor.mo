within ServoLab.Electrical;
model Inductor "Ideal linear inductor"
  import SI = ServoLab.SIunits;
  extends ServoLab.Electrical.Interfaces.OnePort(i(start=0));
  parameter SI.Inductance L(start=1) "Inductance";
equation
  L*der(i) = v;
  annotation (Documentation(info="<html>
<p>Ideal linear inductor: <code>L*der(i) = v</code>; the current is its state.</p>
</html>"));
end Inductor;
