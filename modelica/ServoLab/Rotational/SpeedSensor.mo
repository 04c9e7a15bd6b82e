within ServoLab.Rotational;
model SpeedSensor "Ideal sensor to measure the absolute flange angular velocity"
  ServoLab.Rotational.Interfaces.Flange_a flange "Flange whose angular velocity is measured";
  ServoLab.Blocks.Interfaces.RealOutput w(unit="rad/s") "Absolute angular velocity of flange as output signal";
equation
  w = der(flange.phi);
  0 = flange.tau;
  annotation (Documentation(info="<html>
<p>Ideal sensor: the absolute angular velocity of <code>flange</code> as the output signal <code>w</code>; no torque.</p>
</html>"));
end SpeedSensor;
