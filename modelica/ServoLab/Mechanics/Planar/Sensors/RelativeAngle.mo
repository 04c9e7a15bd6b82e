within ServoLab.Mechanics.Planar.Sensors;
model RelativeAngle "Angle of frame_b relative to frame_a"
  extends ServoLab.Mechanics.Planar.Interfaces.PartialTwoFrames;
  ServoLab.Blocks.Interfaces.RealOutput phi_rel(unit="rad") "frame_b.phi - frame_a.phi";
equation
  phi_rel = frame_b.phi - frame_a.phi;
  frame_a.fx = 0;
  frame_a.fy = 0;
  frame_a.t = 0;
  frame_b.fx = 0;
  frame_b.fy = 0;
  frame_b.t = 0;
  annotation (Documentation(info="<html>
<p>Ideal sensor: the rotation of frame_b against frame_a (e.g. a joint angle measured outside
the joint).</p>
</html>"));
end RelativeAngle;
