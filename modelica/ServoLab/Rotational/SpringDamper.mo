within ServoLab.Rotational;
model SpringDamper "Linear 1D rotational spring and damper in parallel (torsional compliance of a gear or shaft)"
  import SI = ServoLab.SIunits;
  extends ServoLab.Rotational.Interfaces.PartialCompliant;
  parameter SI.RotationalSpringConstant c(final min=0, start=1e5) "Spring constant";
  parameter SI.RotationalDampingConstant d(final min=0, start=0) "Damping constant";
  parameter SI.Angle phi_rel0=0 "Unstretched spring angle";
  SI.AngularVelocity w_rel(start=0) "Relative angular velocity (= der(phi_rel))";
equation
  w_rel = der(phi_rel);
  tau = c*(phi_rel - phi_rel0) + d*w_rel;
  annotation (Documentation(info="<html>
<p>A torsional spring <code>c</code> and a damper <code>d</code> in parallel between two flanges
(<code>Modelica.Mechanics.Rotational.Components.SpringDamper</code>):
<code>tau = c*(phi_rel - phi_rel0) + d*der(phi_rel)</code>, <code>phi_rel = flange_b.phi -
flange_a.phi</code>. Without inertia and without a support, as in the MSL: the torques on the
two flanges balance. Between a gear output and its load it is the gear's torsional compliance
(the elastic part of <code>Modelica.Mechanics.Rotational.Components.ElastoBacklash</code> without
backlash).</p>
</html>"));
end SpringDamper;
