within ServoLab.Rotational;
model Damper "Linear 1D rotational damper"
  import SI = ServoLab.SIunits;
  extends ServoLab.Interfaces.PartialCompliant;
  parameter SI.RotationalDampingConstant d(start=0) "Damping constant";
  SI.AngularVelocity w_rel(start=0) "Relative angular velocity (= der(phi_rel))";
equation
  w_rel = der(phi_rel);
  tau = d*w_rel;
end Damper;
