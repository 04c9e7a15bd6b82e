within ServoLab.Rotational;
model SpeedSensor "Ideal sensor to measure the absolute flange angular velocity"
  ServoLab.Interfaces.Flange_a flange "Flange whose angular velocity is measured";
  ServoLab.Interfaces.RealOutput w(unit="rad/s") "Absolute angular velocity of flange as output signal";
equation
  w = der(flange.phi);
  0 = flange.tau;
end SpeedSensor;
