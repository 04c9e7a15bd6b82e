within ServoLab.Plants.BaseClasses;
partial model PartialTwoLinkArm "2-link planar arm with an endpoint force, without joint actuators (Asada ch. 7)"
  import SI = ServoLab.SIunits;
  parameter SI.Length l1=0.3 "Length of link 1 (shoulder to elbow)";
  parameter SI.Length l2=0.25 "Length of link 2 (elbow to tip)";
  parameter SI.Length lc1=0.15 "Distance from the shoulder to the centre of mass of link 1";
  parameter SI.Length lc2=0.125 "Distance from the elbow to the centre of mass of link 2";
  parameter SI.Mass m1=1.0 "Mass of link 1";
  parameter SI.Mass m2=0.6 "Mass of link 2";
  parameter SI.Inertia I1=0.0075 "Moment of inertia of link 1 about its centre of mass (m1*l1^2/12)";
  parameter SI.Inertia I2=0.003125 "Moment of inertia of link 2 about its centre of mass (m2*l2^2/12)";
  parameter SI.Acceleration g=9.81 "Gravity acceleration, acting along -y";
  parameter SI.RotationalDampingConstant b1=0 "Viscous damping of joint 1";
  parameter SI.RotationalDampingConstant b2=0 "Viscous damping of joint 2";
  parameter SI.Angle q1_0=0 "Initial angle of link 1 from the x axis";
  parameter SI.Angle q2_0=0 "Initial angle of link 2 relative to link 1";
  parameter SI.AngularVelocity w1_0=0 "Initial speed of joint 1";
  parameter SI.AngularVelocity w2_0=0 "Initial speed of joint 2";

  input SI.Force F_x(start=0) "Endpoint force on the tip along the world x axis";
  input SI.Force F_y(start=0) "Endpoint force on the tip along the world y axis";

  output SI.Angle q1 = shoulder.phi "Angle of link 1 from the x axis (theta1)";
  output SI.Angle q2 = elbow.phi "Angle of link 2 relative to link 1 (theta2)";
  output SI.AngularVelocity w1 = shoulder.w "Speed of joint 1";
  output SI.AngularVelocity w2 = elbow.w "Speed of joint 2";
  output SI.Position x = tip.x "Tip position, world x";
  output SI.Position y = tip.y "Tip position, world y";
  output SI.Velocity vx = tipVelocity.vx "Tip velocity, world x";
  output SI.Velocity vy = tipVelocity.vy "Tip velocity, world y";

  inner ServoLab.Mechanics.Planar.World world(g=g) "Gravity along -y";
  ServoLab.Mechanics.Planar.Parts.Fixed base "Shoulder axis fixed at the origin";
  ServoLab.Mechanics.Planar.Joints.Revolute shoulder(d=b1, phi(start=q1_0, fixed=true), w(start=w1_0, fixed=true)) "Joint 1: its flange and support take the joint-1 actuator";
  ServoLab.Mechanics.Planar.Parts.BodyShape link1(r={l1, 0}, r_CM={lc1, 0}, m=m1, I=I1) "Link 1";
  ServoLab.Mechanics.Planar.Joints.Revolute elbow(d=b2, phi(start=q2_0, fixed=true), w(start=w2_0, fixed=true)) "Joint 2: its flange and support (on link 1) take the joint-2 actuator";
  ServoLab.Mechanics.Planar.Parts.BodyShape link2(r={l2, 0}, r_CM={lc2, 0}, m=m2, I=I2) "Link 2";
  ServoLab.Mechanics.Planar.Sources.WorldForce tipForce "Endpoint force";
  ServoLab.Mechanics.Planar.Sensors.AbsolutePosition tip "Tip position";
  ServoLab.Mechanics.Planar.Sensors.AbsoluteVelocity tipVelocity "Tip velocity";
equation
  assert(l1 > 0, "link length l1 must be > 0");
  assert(l2 > 0, "link length l2 must be > 0");
  assert(m1 >= 0, "mass m1 must be >= 0");
  assert(m2 >= 0, "mass m2 must be >= 0");
  assert(m1 + m2 > 0, "masses m1 and m2 are both 0");
  assert(I1 >= 0, "inertia I1 must be >= 0");
  assert(I2 >= 0, "inertia I2 must be >= 0");
  assert(lc1 >= 0 and lc1 <= l1, "centre of mass lc1 must lie on link 1 (0 <= lc1 <= l1)");
  assert(lc2 >= 0 and lc2 <= l2, "centre of mass lc2 must lie on link 2 (0 <= lc2 <= l2)");
  assert(m2*lc2^2 + I2 > 0, "link 2 has no inertia about joint 2 (m2*lc2^2 + I2 = 0)");
  tipForce.F_x = F_x;
  tipForce.F_y = F_y;
  tipForce.t = 0;
  connect(base.frame, shoulder.frame_a);
  connect(shoulder.frame_b, link1.frame_a);
  connect(link1.frame_b, elbow.frame_a);
  connect(elbow.frame_b, link2.frame_a);
  connect(link2.frame_b, tipForce.frame_b);
  connect(link2.frame_b, tip.frame_a);
  connect(link2.frame_b, tipVelocity.frame_a);
  annotation (Documentation(info="<html>
<p>The 2-link planar arm of Asada, <em>Introduction to Robotics</em>, ch. 7.1&ndash;7.2 (eq.
7.1.11&ndash;7.1.13), built from <a href=\"modelica://ServoLab.Mechanics.Planar\">planar
multibody</a> components. Angles as in Fig. 7.1.x: <code>q1</code> (theta1) of link 1 from the x
axis, <code>q2</code> (theta2) of link 2 relative to link 1; gravity along &minus;y. The states are
the joint angles and speeds; the initial pose and speeds are the parameters
<code>q1_0, q2_0, w1_0, w2_0</code>. Extending models drive the joints through
<code>shoulder.flange_a</code>/<code>shoulder.support</code> and
<code>elbow.flange_a</code>/<code>elbow.support</code>; the support of joint 2 turns with link 1,
so joint 2's reaction torque acts on link 1.</p>
<p>Defaults: a small desktop arm, links 0.3 m / 0.25 m of 1.0 kg / 0.6 kg, centres of mass at
mid-length, slender-rod inertias <code>m*l^2/12</code>. Rejected at initialization with a message
naming the parameter: <code>l1, l2 &le; 0</code>; negative masses or inertias; both masses 0; a
centre of mass off its link (<code>lc</code> outside <code>[0, l]</code>); link 2 without inertia
about joint 2.</p>
</html>"));
end PartialTwoLinkArm;
