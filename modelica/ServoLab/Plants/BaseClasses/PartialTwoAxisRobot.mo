within ServoLab.Plants.BaseClasses;
partial model PartialTwoAxisRobot "2-link arm with a geared DC-motor drive in each joint; joint 2's drive is carried by link 1"
  import SI = ServoLab.SIunits;
  extends ServoLab.Plants.BaseClasses.PartialTwoDriveArm;

  output SI.Angle phi_m1 = drive1.phi_m "Motor 1 shaft angle relative to its housing (encoder 1)";
  output SI.Angle phi_m2 = drive2.phi_m "Motor 2 shaft angle relative to its housing on link 1 (encoder 2)";
  output SI.AngularVelocity w_m1 = drive1.w_m "Motor 1 shaft speed relative to its housing";
  output SI.AngularVelocity w_m2 = drive2.w_m "Motor 2 shaft speed relative to its housing";
  output SI.Current i1 = drive1.i "Armature current of drive 1";
  output SI.Current i2 = drive2.i "Armature current of drive 2";

  replaceable ServoLab.Drives.VoltageFed drive1 constrainedby ServoLab.Drives.BaseClasses.PartialGearedMotor(
    final R=R1, final L=L1, final Kt=Kt1, final Im=Im1, final r=r1) "Joint 1 drive, housing on the base";
  replaceable ServoLab.Drives.VoltageFed drive2 constrainedby ServoLab.Drives.BaseClasses.PartialGearedMotor(
    final R=R2, final L=L2, final Kt=Kt2, final Im=Im2, final r=r2) "Joint 2 drive, housing on link 1";
equation
  connect(drive1.flange, shoulder.flange_a);
  connect(drive1.support, shoulder.support);
  connect(drive2.flange, elbow.flange_a);
  connect(drive2.support, elbow.support);
  annotation (Documentation(info="<html>
<p>The arm of <a href=\"modelica://ServoLab.Plants.BaseClasses.PartialTwoDriveArm\">PartialTwoDriveArm</a>
with a <a href=\"modelica://ServoLab.Drives\">joint drive</a> (DC motor and gear, Asada ch. 2.1&ndash;2.2)
in each joint. Drive 1's housing sits on the base; drive 2's housing sits on link 1 at the elbow:
its mass and inertia (<code>m_drive2</code>, <code>I_drive2</code>) are carried by link 1 and its
reaction torque acts on link 1. Each rotor's inertia <code>Im</code> is reflected through the gear
(<code>r^2*Im</code> at the joint) and, for drive 2, also rotates with link 1.</p>
<p>The rotors start at the pose of the arm (their starts are not fixed: the joint angles and
speeds are the states, set by <code>q1_0, q2_0, w1_0, w2_0</code>); the armature currents start
at 0.</p>
<p>The encoders sit on the motor shafts: <code>phi_m1</code>, <code>phi_m2</code> are the shaft
angles relative to their housings, <code>phi_m = r*q</code> of their joint.</p>
<p>Per-joint drive parameters carry the joint number: <code>R1, L1, Kt1, Im1, r1</code> and
<code>R2, L2, Kt2, Im2, r2</code> (note <code>L1, L2</code> are inductances, <code>l1, l2</code>
link lengths). Extending models choose the drive (redeclare) and give it its input.</p>
</html>"));
end PartialTwoAxisRobot;
