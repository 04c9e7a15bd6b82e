within ServoLab.Plants.BaseClasses;
partial model PartialTwoDriveArm "2-link arm with the parameters of a geared DC-motor drive per joint and drive 2's housing on link 1, without the drives"
  import SI = ServoLab.SIunits;
  extends ServoLab.Plants.BaseClasses.PartialTwoLinkArm;

  parameter SI.Resistance R1=1.9 "Armature resistance of drive 1";
  parameter SI.Inductance L1=65e-6 "Armature inductance of drive 1";
  parameter SI.ElectricalTorqueConstant Kt1=13.4e-3 "Torque constant of drive 1";
  parameter SI.Inertia Im1=5.8e-7 "Rotor inertia of motor 1";
  parameter Real r1(min=1, unit="1")=66 "Gear reduction of drive 1";
  parameter SI.Resistance R2=1.9 "Armature resistance of drive 2";
  parameter SI.Inductance L2=65e-6 "Armature inductance of drive 2";
  parameter SI.ElectricalTorqueConstant Kt2=13.4e-3 "Torque constant of drive 2";
  parameter SI.Inertia Im2=5.8e-7 "Rotor inertia of motor 2";
  parameter Real r2(min=1, unit="1")=66 "Gear reduction of drive 2";
  parameter SI.Mass m_drive2=0.15 "Mass of drive 2 (motor and gear housing), carried by link 1 at the elbow";
  parameter SI.Inertia I_drive2=2e-5 "Moment of inertia of drive 2's housing about the elbow axis";

  ServoLab.Mechanics.Planar.Parts.Body drive2Housing(final m=m_drive2, final I=I_drive2) "Mass and inertia of drive 2 at the elbow";
equation
  // the drives' own checks of R, L, Kt, Im are on final-bound parameters, which rumoca 0.10.2
  // evaluates at translation: checked here, on the plant's parameters
  assert(R1 >= 0, "armature resistance R1 must be >= 0");
  assert(L1 > 0, "armature inductance L1 must be > 0");
  assert(Kt1 > 0, "torque constant Kt1 must be > 0 (swap the motor's terminals to reverse it)");
  assert(Im1 > 0, "rotor inertia Im1 must be > 0");
  assert(R2 >= 0, "armature resistance R2 must be >= 0");
  assert(L2 > 0, "armature inductance L2 must be > 0");
  assert(Kt2 > 0, "torque constant Kt2 must be > 0 (swap the motor's terminals to reverse it)");
  assert(Im2 > 0, "rotor inertia Im2 must be > 0");
  assert(m_drive2 >= 0, "mass m_drive2 must be >= 0");
  assert(I_drive2 >= 0, "inertia I_drive2 must be >= 0");
  connect(link1.frame_b, drive2Housing.frame_a);
  annotation (Documentation(info="<html>
<p>What every two-axis robot shares: the arm of
<a href=\"modelica://ServoLab.Plants.BaseClasses.PartialTwoLinkArm\">PartialTwoLinkArm</a>,
the parameters of a <a href=\"modelica://ServoLab.Drives\">joint drive</a> in each joint and the
housing of drive 2 on link 1 at the elbow (<code>m_drive2</code>, <code>I_drive2</code>), with
their checks. Per-joint drive parameters carry the joint number: <code>R1, L1, Kt1, Im1, r1</code>
and <code>R2, L2, Kt2, Im2, r2</code> (note <code>L1, L2</code> are inductances, <code>l1, l2</code>
link lengths). Extending models declare the drives with these parameters and connect them.</p>
</html>"));
end PartialTwoDriveArm;
