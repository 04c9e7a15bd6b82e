within ServoLab.Mechanics.Planar.Sensors;
model AbsolutePosition "Position and angle of a frame in the world frame"
  ServoLab.Mechanics.Planar.Interfaces.Frame_a frame_a "Measured frame";
  ServoLab.Blocks.Interfaces.RealOutput x(unit="m") "x coordinate of the frame";
  ServoLab.Blocks.Interfaces.RealOutput y(unit="m") "y coordinate of the frame";
  ServoLab.Blocks.Interfaces.RealOutput phi(unit="rad") "Angle of the frame";
equation
  x = frame_a.x;
  y = frame_a.y;
  phi = frame_a.phi;
  frame_a.fx = 0;
  frame_a.fy = 0;
  frame_a.t = 0;
  annotation (Documentation(info="<html>
<p>Ideal sensor: outputs the position and angle of <code>frame_a</code> in the world frame.</p>
</html>"));
end AbsolutePosition;
