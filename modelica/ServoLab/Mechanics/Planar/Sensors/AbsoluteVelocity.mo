within ServoLab.Mechanics.Planar.Sensors;
model AbsoluteVelocity "Velocity and angular velocity of a frame in the world frame"
  ServoLab.Mechanics.Planar.Interfaces.Frame_a frame_a "Measured frame";
  ServoLab.Blocks.Interfaces.RealOutput vx(unit="m/s") "Velocity of the frame origin along the world x axis";
  ServoLab.Blocks.Interfaces.RealOutput vy(unit="m/s") "Velocity of the frame origin along the world y axis";
  ServoLab.Blocks.Interfaces.RealOutput w(unit="rad/s") "Angular velocity of the frame";
equation
  vx = der(frame_a.x);
  vy = der(frame_a.y);
  w = der(frame_a.phi);
  frame_a.fx = 0;
  frame_a.fy = 0;
  frame_a.t = 0;
  annotation (Documentation(info="<html>
<p>Ideal sensor: the time derivatives of the position and angle of <code>frame_a</code>.</p>
</html>"));
end AbsoluteVelocity;
