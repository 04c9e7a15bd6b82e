within ServoLab.Mechanics.Planar.Examples;
model TwoLinkArmSwing "Unactuated 2-link arm (double pendulum) released from rest"
  import SI = ServoLab.SIunits;
  inner ServoLab.Mechanics.Planar.World world "Gravity along -y";
  ServoLab.Mechanics.Planar.Parts.Fixed base "Shoulder fixed in the world";
  ServoLab.Mechanics.Planar.Joints.Revolute shoulder(phi(start=0.3, fixed=true), w(start=0, fixed=true)) "Joint 1";
  ServoLab.Mechanics.Planar.Parts.BodyShape link1(r={0.3, 0}, r_CM={0.15, 0}, m=1.0, I=0.0075) "Link 1";
  ServoLab.Mechanics.Planar.Joints.Revolute elbow(phi(start=0.5, fixed=true), w(start=0, fixed=true)) "Joint 2";
  ServoLab.Mechanics.Planar.Parts.BodyShape link2(r={0.25, 0}, r_CM={0.125, 0}, m=0.6, I=0.003125) "Link 2";
  output SI.Angle q1 = shoulder.phi "Angle of link 1 from the x axis";
  output SI.Angle q2 = elbow.phi "Angle of link 2 relative to link 1";
equation
  connect(base.frame, shoulder.frame_a);
  connect(shoulder.frame_b, link1.frame_a);
  connect(link1.frame_b, elbow.frame_a);
  connect(elbow.frame_b, link2.frame_a);
  annotation (
    experiment(StartTime=0, StopTime=5, Tolerance=1e-8, Interval=0.01),
    Documentation(info="<html>
<p>The arm of Asada ch. 7.1 without drives: released at q1 = 0.3 rad, q2 = 0.5 rad it swings
chaotically; total energy is conserved. The states are the joint angles and speeds.</p>
</html>"));
end TwoLinkArmSwing;
