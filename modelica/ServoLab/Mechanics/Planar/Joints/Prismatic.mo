within ServoLab.Mechanics.Planar.Joints;
model Prismatic "Prismatic (sliding) joint along a fixed direction, with viscous damping"
  import SI = ServoLab.SIunits;
  extends ServoLab.Mechanics.Planar.Interfaces.PartialTwoFrames;
  parameter Real e[2]={1, 0} "Direction of the sliding axis, resolved in frame_a (unit vector)";
  parameter SI.TranslationalDampingConstant d(min=0)=0 "Viscous damping along the axis";
  parameter StateSelect stateSelect=StateSelect.prefer "Priority to use s and v as states";
  SI.Position s(start=0, stateSelect=stateSelect) "Displacement of frame_b along the axis";
  SI.Velocity v(start=0, stateSelect=stateSelect) "Sliding speed (= der(s))";
  SI.Acceleration a "Sliding acceleration (= der(v))";
  SI.Force f "Axial force on frame_b (damping, -d*v)";
  Real e0[2] "Axis direction in the world frame";
equation
  e0 = {cos(frame_a.phi)*e[1] - sin(frame_a.phi)*e[2], sin(frame_a.phi)*e[1] + cos(frame_a.phi)*e[2]};
  frame_b.x = frame_a.x + s*e0[1];
  frame_b.y = frame_a.y + s*e0[2];
  frame_b.phi = frame_a.phi;
  v = der(s);
  a = der(v);
  f = -d*v;
  0 = frame_a.fx + frame_b.fx;
  0 = frame_a.fy + frame_b.fy;
  0 = e0[1]*frame_b.fx + e0[2]*frame_b.fy + f "Free along the axis except for the damping";
  0 = frame_a.t + frame_b.t + s*(e0[1]*frame_b.fy - e0[2]*frame_b.fx);
  annotation (Documentation(info="<html>
<p>frame_b slides against frame_a by <code>s</code> along <code>e</code> (in frame_a) and keeps
its orientation. The joint transmits every force and torque except the force along the axis,
which is only the viscous damping <code>-d*v</code>. <code>e</code> must be a unit vector.</p>
</html>"));
end Prismatic;
