within ServoLab.Rotational;
model AngleSensor "Ideal sensor to measure the absolute flange angle"
  ServoLab.Rotational.Interfaces.Flange_a flange "Flange whose angle is measured";
  ServoLab.Blocks.Interfaces.RealOutput phi(unit="rad") "Absolute angle of flange as output signal";
equation
  phi = flange.phi;
  0 = flange.tau;
  annotation (Documentation(info="<html>
<p>Ideal sensor: the absolute angle of <code>flange</code> as the output signal <code>phi</code>; no torque.</p>
</html>"));
end AngleSensor;
