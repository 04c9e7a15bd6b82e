within ServoLab.Rotational;
model Inertia "1D-rotational component with inertia"
  import SI = ServoLab.SIunits;
  extends ServoLab.Rotational.Interfaces.PartialTwoFlanges;
  parameter SI.Inertia J(min=0, start=1) "Moment of inertia";
  SI.Angle phi(start=0) "Absolute rotation angle of component";
  SI.AngularVelocity w(start=0) "Absolute angular velocity of component (= der(phi))";
  SI.AngularAcceleration a "Absolute angular acceleration of component (= der(w))";
equation
  phi = flange_a.phi;
  phi = flange_b.phi;
  w = der(phi);
  a = der(w);
  J*a = flange_a.tau + flange_b.tau;
  annotation (Documentation(info="<html>
<p>Rigid shaft with moment of inertia <code>J</code> about its axis: <code>J*der(w) = flange_a.tau + flange_b.tau</code>, with the absolute angle <code>phi</code> and speed <code>w</code> of the shaft.</p>
</html>"));
end Inertia;
