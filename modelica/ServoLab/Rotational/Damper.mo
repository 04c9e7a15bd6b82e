within ServoLab.Rotational;
model Damper "Linear 1D rotational damper"
  import SI = ServoLab.SIunits;
  extends ServoLab.Rotational.Interfaces.PartialCompliant;
  parameter SI.RotationalDampingConstant d(start=0) "Damping constant";
  SI.AngularVelocity w_rel(start=0) "Relative angular velocity (= der(phi_rel))";
equation
  w_rel = der(phi_rel);
  tau = d*w_rel;
  annotation (Documentation(info="<html>
<p>Linear viscous damper between two flanges: <code>tau = d*der(phi_rel)</code>. A damper to the housing is connected between <a href=\"modelica://ServoLab.Rotational.Fixed\">Fixed</a> (or a support) and the shaft.</p>
</html>"));
end Damper;
