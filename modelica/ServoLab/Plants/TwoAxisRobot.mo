within ServoLab.Plants;
model TwoAxisRobot "2-link arm with a voltage-fed geared DC motor in each joint"
  import SI = ServoLab.SIunits;
  extends ServoLab.Plants.BaseClasses.PartialTwoAxisRobot(
    // the default drives, redeclared: rumoca 0.10.2 drops the constraining clause's modifiers
    // (R1, L1, ...) from a default that is not
    redeclare ServoLab.Drives.VoltageFed drive1,
    redeclare ServoLab.Drives.VoltageFed drive2);

  input SI.Voltage u1(start=0) "Armature voltage of drive 1";
  input SI.Voltage u2(start=0) "Armature voltage of drive 2";
equation
  drive1.u = u1;
  drive2.u = u2;
  annotation (
    experiment(StartTime=0, StopTime=2, Tolerance=1e-6, Interval=1e-3),
    __servolab(solver="exponential"),
    Documentation(info="<html>
<p>The two-axis robot of <a href=\"modelica://ServoLab.Plants.BaseClasses.PartialTwoAxisRobot\">PartialTwoAxisRobot</a>
with ideal amplifiers (<a href=\"modelica://ServoLab.Drives.VoltageFed\">VoltageFed</a> drives).
Inputs: armature voltages <code>u1, u2</code>, endpoint force <code>F_x, F_y</code>. Outputs:
joint angles and speeds, motor shaft angles and speeds (encoders), armature currents, tip
position and velocity.</p>
</html>"));
end TwoAxisRobot;
