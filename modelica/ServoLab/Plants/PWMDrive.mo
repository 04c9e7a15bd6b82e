within ServoLab.Plants;
model PWMDrive "Joint drive powered through a switch-level PWM H-bridge with free-wheeling diodes"
  import SI = ServoLab.SIunits;
  extends ServoLab.Plants.BaseClasses.PartialJointDrive;
  extends ServoLab.Drives.PWMBridgeFed;
  annotation (
    experiment(StartTime=0, StopTime=0.02, Tolerance=1e-6),
    __servolab(solver="exponential"),
    Documentation(info="<html>
<p>The plant of <code>VoltageDrive</code> (same motor, gear, load and public names) driven
through a switch-level H-bridge (lecture notes &sect;2.3, Fig. 2.3.7) from a DC supply
<code>Vdc</code>. Input <code>m</code> is the signed duty, the mean armature voltage over
<code>Vdc</code>; the <code>PWM</code> block samples it at the start of each PWM period.
Additional outputs: <code>v_arm</code>, the armature terminal voltage, and
<code>i_dc</code>, the supply current.</p>
<p>Every switching edge is a time event, every diode turn-on/off a state event, both
located exactly inside a co-simulation step. The plant uses the exact exponential solver
(it is affine between events): an open switch and a blocking diode leave the armature
inductance with a time constant of <code>L*Goff</code>, nanoseconds.</p>
<p>Structure: the drive <a href=\"modelica://ServoLab.Drives.PWMBridgeFed\">Drives.PWMBridgeFed</a>
with the load of <a href=\"modelica://ServoLab.Plants.BaseClasses.PartialJointDrive\">PartialJointDrive</a>;
the drive's support is fixed.</p>
</html>"));
end PWMDrive;
