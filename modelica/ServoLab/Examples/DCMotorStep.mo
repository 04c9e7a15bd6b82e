within ServoLab.Examples;
model DCMotorStep "Unloaded DC motor switched onto a constant 12 V source at t = 0"
  import SI = ServoLab.SIunits;
  parameter SI.Voltage U=12 "Source voltage";
  ServoLab.Electrical.ConstantVoltage source(V=U) "Constant voltage source";
  ServoLab.Electrical.Ground ground "Electrical ground";
  ServoLab.Machines.DCMotor motor "DC motor with default parameters, no load";
  ServoLab.Electrical.CurrentSensor currentSensor "Armature current sensor";
  ServoLab.Rotational.SpeedSensor speedSensor "Motor speed sensor";
  output SI.Current i = currentSensor.i "Armature current (no-load steady state 0)";
  output SI.AngularVelocity w = speedSensor.w "Motor speed (no-load steady state U/Kt)";
equation
  connect(source.p, currentSensor.p);
  connect(currentSensor.n, motor.p);
  connect(motor.n, source.n);
  connect(source.n, ground.p);
  connect(motor.flange, speedSensor.flange);
  annotation (
    experiment(StartTime=0, StopTime=0.05, Tolerance=1e-6, Interval=1e-5),
    Documentation(info="<html>
<p>No-load step response: the speed rises with the mechanical time constant
R*Im/Kt^2 (about 6 ms) to <code>U/Kt</code> (895.5 rad/s); the current peaks early
(limited by L) and decays to 0.</p>
</html>"));
end DCMotorStep;
