within ServoLab.Mechanics.Planar.Joints;
model Revolute "Revolute joint with a rotational flange and support to drive it, optional viscous damping"
  import SI = ServoLab.SIunits;
  extends ServoLab.Mechanics.Planar.Interfaces.PartialTwoFrames;
  parameter SI.RotationalDampingConstant d(min=0)=0 "Viscous damping of the joint (torque -d*w between the frames)";
  parameter StateSelect stateSelect=StateSelect.prefer "Priority to use phi and w as states";
  SI.Angle phi(start=0, stateSelect=stateSelect) "Joint angle: rotation of frame_b relative to frame_a";
  SI.AngularVelocity w(start=0, stateSelect=stateSelect) "Joint speed (= der(phi))";
  SI.AngularAcceleration a "Joint acceleration (= der(w))";
  SI.Torque tau_d "Damping torque acting on frame_b (-d*w), reaction on frame_a";
  ServoLab.Rotational.Interfaces.Flange_a flange_a "Drive flange: rotates with frame_b (absolute angle frame_b.phi)";
  ServoLab.Rotational.Interfaces.Support support "Drive support: rotates with frame_a (absolute angle frame_a.phi)";
equation
  frame_b.x = frame_a.x;
  frame_b.y = frame_a.y;
  phi = frame_b.phi - frame_a.phi;
  w = der(phi);
  a = der(w);
  flange_a.phi = frame_b.phi;
  support.phi = frame_a.phi;
  tau_d = -d*w;
  0 = frame_a.fx + frame_b.fx;
  0 = frame_a.fy + frame_b.fy;
  0 = frame_b.t + flange_a.tau + tau_d "Torque balance of the frame_b side: free about the axis";
  0 = frame_a.t + support.tau - tau_d "Torque balance of the frame_a side";
  annotation (Documentation(info="<html>
<p>frame_b turns against frame_a by <code>phi</code> about the common origin. The joint itself is
free about its axis: torque reaches frame_b only through the drive <code>flange_a</code> (a motor,
gear or torque source whose housing is connected to <code>support</code>) and the optional
damping; its reaction goes into <code>support</code> and so into frame_a. With a motor mounted on
the previous link (support) the reaction torque of the drive acts on that link, as in a real arm.</p>
<p>The flanges carry absolute angles (<code>flange_a.phi = frame_b.phi</code>,
<code>support.phi = frame_a.phi</code>), so a drive between them sees the joint angle as its
relative rotation. Unused flanges are left unconnected (their torque is then zero).</p>
<p><code>phi</code> and <code>w</code> have <code>StateSelect.prefer</code> by default; the
acceleration <code>a = der(w)</code> is kept (as in the MSL) so that index reduction can make
<code>phi, w</code> the states of a serial chain.</p>
</html>"));
end Revolute;
