within ServoLab.Mechanics.Planar.Parts;
model FixedTranslation "Rigid, massless connection of two frames by a fixed vector"
  import SI = ServoLab.SIunits;
  extends ServoLab.Mechanics.Planar.Interfaces.PartialTwoFrames;
  parameter SI.Position r[2]={1, 0} "Vector from frame_a to frame_b, resolved in frame_a";
  SI.Position r0[2] "Vector from frame_a to frame_b, resolved in the world frame";
equation
  r0 = {cos(frame_a.phi)*r[1] - sin(frame_a.phi)*r[2], sin(frame_a.phi)*r[1] + cos(frame_a.phi)*r[2]};
  frame_b.x = frame_a.x + r0[1];
  frame_b.y = frame_a.y + r0[2];
  frame_b.phi = frame_a.phi;
  0 = frame_a.fx + frame_b.fx;
  0 = frame_a.fy + frame_b.fy;
  0 = frame_a.t + frame_b.t + r0[1]*frame_b.fy - r0[2]*frame_b.fx;
  annotation (Documentation(info="<html>
<p>frame_b is displaced from frame_a by <code>r</code> (in frame_a coordinates) and has its
orientation. Force and torque balance of a massless rod: the torque at frame_a includes the
moment of the force at frame_b about frame_a.</p>
</html>"));
end FixedTranslation;
