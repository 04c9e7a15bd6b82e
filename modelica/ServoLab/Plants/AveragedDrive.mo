within ServoLab.Plants;
model AveragedDrive "Joint drive with a duty-averaged H-bridge: the interface of PWMDrive for long runs and sweeps"
  import SI = ServoLab.SIunits;
  extends ServoLab.Plants.BaseClasses.PartialJointDrive;
  extends ServoLab.Drives.AveragedBridgeFed;
  annotation (
    experiment(StartTime=0, StopTime=0.1, Tolerance=1e-6),
    __servolab(solver="exponential"),
    Documentation(info="<html>
<p>Replaces the switching bridge of <code>PWMDrive</code> by its average over a PWM period:
mean voltage <code>m*Vdc</code>, less the dead-time error <code>2*t_dead*f_pwm*Vdc</code>
opposing the current, behind the resistance of the two conducting switches. Same inputs,
outputs and parameters as <code>PWMDrive</code>. No switching events: runs as fast as
<code>VoltageDrive</code>.</p>
<p>Structure: the drive <a href=\"modelica://ServoLab.Drives.AveragedBridgeFed\">Drives.AveragedBridgeFed</a>
with the load of <a href=\"modelica://ServoLab.Plants.BaseClasses.PartialJointDrive\">PartialJointDrive</a>;
the drive's support is fixed.</p>
</html>"));
end AveragedDrive;
