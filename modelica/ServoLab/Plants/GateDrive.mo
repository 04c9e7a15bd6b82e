within ServoLab.Plants;
model GateDrive "Joint drive with direct control of the four H-bridge gates (forward, reverse, coast, brake)"
  import SI = ServoLab.SIunits;
  extends ServoLab.Plants.BaseClasses.PartialJointDrive;
  extends ServoLab.Drives.GateBridgeFed;
  annotation (
    experiment(StartTime=0, StopTime=0.05, Tolerance=1e-6),
    __servolab(solver="exponential"),
    Documentation(info="<html>
<p>The four operating modes of the H-bridge (lecture notes Fig. 2.3.7): forward (A, D on),
reverse (B, C on), coast (all off: the current decays through the diodes, then the motor
spins freely) and brake (C, D on: the armature is short-circuited). With
<code>freewheeling = false</code>, switching off a current shows the inductive kick
(Fig. 2.3.6).</p>
<p>Structure: the drive <a href=\"modelica://ServoLab.Drives.GateBridgeFed\">Drives.GateBridgeFed</a>
with the load of <a href=\"modelica://ServoLab.Plants.BaseClasses.PartialJointDrive\">PartialJointDrive</a>;
the drive's support is fixed.</p>
</html>"));
end GateDrive;
