within ServoLab.Mechanics.Planar.Sources;
model WorldForce "External force and torque on a frame, resolved in the world frame"
  ServoLab.Blocks.Interfaces.RealInput F_x(unit="N") "Force along the world x axis acting on the frame";
  ServoLab.Blocks.Interfaces.RealInput F_y(unit="N") "Force along the world y axis acting on the frame";
  ServoLab.Blocks.Interfaces.RealInput t(unit="N.m") "Torque about the z axis acting on the frame";
  ServoLab.Mechanics.Planar.Interfaces.Frame_b frame_b "Frame the load acts on";
equation
  frame_b.fx = -F_x;
  frame_b.fy = -F_y;
  frame_b.t = -t;
  annotation (Documentation(info="<html>
<p>The force <code>{F_x, F_y}</code> (world frame) and the torque <code>t</code> act on the
component connected to <code>frame_b</code> (the cut force of the source is their negative). For
an endpoint force on an arm connect it to the tip frame; at rest the joints then need the torques
<code>-J<sup>T</sup> F</code> to hold the pose (Asada ch. 6).</p>
</html>"));
end WorldForce;
