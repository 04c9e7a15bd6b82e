within ServoLab.Rotational;
model AngleSensor "Ideal sensor to measure the absolute flange angle"
  ServoLab.Interfaces.Flange_a flange "Flange whose angle is measured";
  ServoLab.Interfaces.RealOutput phi(unit="rad") "Absolute angle of flange as output signal";
equation
  phi = flange.phi;
  0 = flange.tau;
end AngleSensor;
