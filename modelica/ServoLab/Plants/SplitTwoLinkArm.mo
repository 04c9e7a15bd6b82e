within ServoLab.Plants;
model SplitTwoLinkArm "2-link arm carrying drive 2's housing, driven by joint torques and drive 2's rotor reaction (arm FMU of the split robot)"
  import SI = ServoLab.SIunits;
  extends ServoLab.Plants.TwoLinkArm;

  parameter SI.Mass m_drive2=0.15 "Mass of drive 2 (motor and gear housing), carried by link 1 at the elbow";
  parameter SI.Inertia I_drive2=2e-5 "Moment of inertia of drive 2's housing about the elbow axis";

  input SI.Torque tau_r2(start=0) "Torque of drive 2's rotor on link 1 besides the joint reaction (drive 2's tau_r)";

  output SI.AngularAcceleration a1 = shoulder.a "Absolute angular acceleration of link 1 (drive 2's housing)";

  ServoLab.Mechanics.Planar.Parts.Body drive2Housing(final m=m_drive2, final I=I_drive2) "Mass and inertia of drive 2 at the elbow";
  ServoLab.Mechanics.Planar.Sources.WorldForce rotorReaction "Drive 2's rotor reaction on link 1";
equation
  assert(m_drive2 >= 0, "mass m_drive2 must be >= 0");
  assert(I_drive2 >= 0, "inertia I_drive2 must be >= 0");
  rotorReaction.F_x = 0;
  rotorReaction.F_y = 0;
  rotorReaction.t = tau_r2;
  connect(link1.frame_b, drive2Housing.frame_a);
  connect(link1.frame_b, rotorReaction.frame_b);
  annotation (
    experiment(StartTime=0, StopTime=1, Tolerance=1e-8, Interval=0.01),
    Documentation(info="<html>
<p>The arm of <a href=\"modelica://ServoLab.Plants.TwoLinkArm\">TwoLinkArm</a> as the arm FMU of
the split robot: link 1 carries drive 2's housing (<code>m_drive2</code>, <code>I_drive2</code>,
as in <a href=\"modelica://ServoLab.Plants.CompliantTwoAxisRobot\">CompliantTwoAxisRobot</a>).
Inputs: the joint torques <code>tau1, tau2</code> (the drives' <code>tau</code>; joint 2's
reaction acts on link 1), drive 2's rotor reaction <code>tau_r2</code> on link 1 (drive 2's
<code>tau_r</code>) and the endpoint force. Outputs those of TwoLinkArm and link 1's absolute
acceleration <code>a1</code>, the housing acceleration drive 2 needs
(<code>a_support</code>).</p>
<p>Connections of the split robot (drive <code>k</code> an instance of
<a href=\"modelica://ServoLab.Plants.CompliantVoltageDrive\">CompliantVoltageDrive</a> or a
variant): <code>drive1.tau &rarr; arm.tau1</code>, <code>drive2.tau &rarr; arm.tau2</code>,
<code>drive2.tau_r &rarr; arm.tau_r2</code>, <code>arm.q1, arm.w1 &rarr; drive1.phi_load,
w_load</code>, <code>arm.q2, arm.w2 &rarr; drive2.phi_load, w_load</code> (joint 2 relative to
link 1, drive 2's housing), <code>arm.a1 &rarr; drive2.a_support</code>.</p>
</html>"));
end SplitTwoLinkArm;
