within ServoLab.Rotational.Interfaces;
partial model PartialCompliant "Compliant connection of two rotational flanges (relative angle and torque)"
  import SI = ServoLab.SIunits;
  SI.Angle phi_rel(start=0) "Relative rotation angle (= flange_b.phi - flange_a.phi)";
  SI.Torque tau "Torque between flanges (= flange_b.tau)";
  Flange_a flange_a "Left flange of compliant 1-dim. rotational component";
  Flange_b flange_b "Right flange of compliant 1-dim. rotational component";
equation
  phi_rel = flange_b.phi - flange_a.phi;
  flange_b.tau = tau;
  flange_a.tau = -tau;
  annotation (Documentation(info="<html>
<p>Partial model of a compliant element between two flanges (spring, damper): relative angle <code>phi_rel = flange_b.phi - flange_a.phi</code> and torque <code>tau = flange_b.tau = -flange_a.tau</code>. The element has no inertia and needs no support: the torques on its two flanges balance.</p>
</html>"));
end PartialCompliant;
