within ServoLab.Rotational;
model TorqueSensor "Ideal sensor to measure the torque between two flanges (= flange_a.tau)"
  ServoLab.Rotational.Interfaces.Flange_a flange_a "Left flange of shaft";
  ServoLab.Rotational.Interfaces.Flange_b flange_b "Right flange of shaft";
  ServoLab.Blocks.Interfaces.RealOutput tau(unit="N.m") "Torque in flange flange_a and flange_b (tau = flange_a.tau = -flange_b.tau) as output signal";
equation
  flange_a.phi = flange_b.phi;
  flange_a.tau = tau;
  flange_b.tau = -tau;
  annotation (Documentation(info="<html>
<p>Ideal sensor between two flanges that are rigidly connected: the torque transmitted, <code>tau = flange_a.tau</code>, as the output signal.</p>
</html>"));
end TorqueSensor;
