within ServoLab.Plants;
model TwoLinkArm "2-link planar arm driven by joint torques, with an endpoint force (Asada ch. 7)"
  import SI = ServoLab.SIunits;
  extends ServoLab.Plants.BaseClasses.PartialTwoLinkArm;

  input SI.Torque tau1(start=0) "Torque of joint 1 (acts on link 1, reaction on the base)";
  input SI.Torque tau2(start=0) "Torque of joint 2 (acts on link 2, reaction on link 1)";

  ServoLab.Rotational.Torque torque1 "Joint 1 torque between the base and link 1";
  ServoLab.Rotational.Torque torque2 "Joint 2 torque between link 1 and link 2";
equation
  torque1.tau = tau1;
  torque2.tau = tau2;
  connect(torque1.flange, shoulder.flange_a);
  connect(torque1.support, shoulder.support);
  connect(torque2.flange, elbow.flange_a);
  connect(torque2.support, elbow.support);
  annotation (
    experiment(StartTime=0, StopTime=5, Tolerance=1e-8, Interval=0.01),
    Documentation(info="<html>
<p>The arm of <a href=\"modelica://ServoLab.Plants.BaseClasses.PartialTwoLinkArm\">PartialTwoLinkArm</a>
driven by ideal joint torques. Inputs: <code>tau1, tau2</code> (joint 2's reaction acts on link
1) and the endpoint force <code>F_x, F_y</code> in the world frame. Outputs: joint angles and
speeds <code>q1, q2, w1, w2</code>, tip position <code>x, y</code> and velocity
<code>vx, vy</code>.</p>
</html>"));
end TwoLinkArm;
