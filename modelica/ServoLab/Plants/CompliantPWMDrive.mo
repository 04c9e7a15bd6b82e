within ServoLab.Plants;
model CompliantPWMDrive "Joint drive of PWMDrive with a compliant gear output cut at the load (drive FMU of the split robot)"
  extends ServoLab.Plants.BaseClasses.PartialCompliantJointDrive;
  extends ServoLab.Drives.PWMBridgeFed;
  annotation (
    experiment(StartTime=0, StopTime=0.1, Tolerance=1e-6),
    __servolab(solver="exponential"),
    Documentation(info="<html>
<p>The drive <a href=\"modelica://ServoLab.Drives.PWMBridgeFed\">Drives.PWMBridgeFed</a> (the power stage
and inputs of <a href=\"modelica://ServoLab.Plants.PWMDrive\">PWMDrive</a>) with its gear output
cut at the compliance, see
<a href=\"modelica://ServoLab.Plants.BaseClasses.PartialCompliantJointDrive\">PartialCompliantJointDrive</a>:
inputs <code>phi_load, w_load, a_support</code>, outputs <code>tau, tau_r</code> besides those
of the drive. Coupled to <a href=\"modelica://ServoLab.Plants.SplitTwoLinkArm\">SplitTwoLinkArm</a>
by a co-simulation master (<code>servolab.sim.system</code>).</p>
</html>"));
end CompliantPWMDrive;
