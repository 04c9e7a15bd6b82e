within ServoLab.Plants;
model CompliantTwoAxisRobot "2-link arm with a voltage-fed geared DC motor in each joint and a compliant gear output (monolithic reference of the split robot)"
  import SI = ServoLab.SIunits;
  extends ServoLab.Plants.BaseClasses.PartialTwoDriveArm;

  parameter SI.RotationalSpringConstant c1=2000 "Torsional stiffness of gear 1's output";
  parameter SI.RotationalDampingConstant d1=0.2 "Damping of gear 1's compliance";
  parameter SI.RotationalSpringConstant c2=2000 "Torsional stiffness of gear 2's output";
  parameter SI.RotationalDampingConstant d2=0.2 "Damping of gear 2's compliance";

  input SI.Voltage u1(start=0) "Armature voltage of drive 1";
  input SI.Voltage u2(start=0) "Armature voltage of drive 2";

  output SI.Angle phi_m1 = drive1.phi_m "Motor 1 shaft angle relative to its housing (encoder 1)";
  output SI.Angle phi_m2 = drive2.phi_m "Motor 2 shaft angle relative to its housing on link 1 (encoder 2)";
  output SI.AngularVelocity w_m1 = drive1.w_m "Motor 1 shaft speed relative to its housing";
  output SI.AngularVelocity w_m2 = drive2.w_m "Motor 2 shaft speed relative to its housing";
  output SI.Current i1 = drive1.i "Armature current of drive 1";
  output SI.Current i2 = drive2.i "Armature current of drive 2";
  output SI.Torque tau1 = -compliance1.tau "Joint torque of drive 1 on link 1 (of its compliance)";
  output SI.Torque tau2 = -compliance2.tau "Joint torque of drive 2 on link 2 (of its compliance)";

  ServoLab.Drives.VoltageFed drive1(final R=R1, final L=L1, final Kt=Kt1, final Im=Im1, final r=r1) "Joint 1 drive, housing on the base";
  ServoLab.Drives.VoltageFed drive2(final R=R2, final L=L2, final Kt=Kt2, final Im=Im2, final r=r2) "Joint 2 drive, housing on link 1";
  ServoLab.Rotational.SpringDamper compliance1(final c=c1, final d=d1) "Torsional compliance of gear 1's output";
  ServoLab.Rotational.SpringDamper compliance2(final c=c2, final d=d2) "Torsional compliance of gear 2's output";
equation
  drive1.u = u1;
  drive2.u = u2;
  connect(drive1.flange, compliance1.flange_a);
  connect(compliance1.flange_b, shoulder.flange_a);
  connect(drive1.support, shoulder.support);
  connect(drive2.flange, compliance2.flange_a);
  connect(compliance2.flange_b, elbow.flange_a);
  connect(drive2.support, elbow.support);
  annotation (
    experiment(StartTime=0, StopTime=2, Tolerance=1e-6, Interval=1e-3),
    __servolab(solver="rosenbrock"),
    Documentation(info="<html>
<p><a href=\"modelica://ServoLab.Plants.TwoAxisRobot\">TwoAxisRobot</a> with the torsional
compliance of each gear output (<a href=\"modelica://ServoLab.Rotational.SpringDamper\">SpringDamper</a>
<code>c1, d1</code>, <code>c2, d2</code>) between the drive and its joint: one FMU with the
equations of the split robot (two
<a href=\"modelica://ServoLab.Plants.CompliantVoltageDrive\">CompliantVoltageDrive</a> FMUs and
<a href=\"modelica://ServoLab.Plants.SplitTwoLinkArm\">SplitTwoLinkArm</a> coupled by the master),
so it is the reference the split robot is checked against. Drive 2's housing sits on link 1, as
in TwoAxisRobot. Inputs <code>u1, u2, F_x, F_y</code>; outputs those of TwoAxisRobot and the
joint torques <code>tau1, tau2</code>.</p>
<p>The rotors start at 0 (as the drive FMUs): start the arm at the pose 0 (the defaults), or the
compliance starts stretched.</p>
</html>"));
end CompliantTwoAxisRobot;
