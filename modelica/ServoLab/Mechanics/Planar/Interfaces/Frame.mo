within ServoLab.Mechanics.Planar.Interfaces;
connector Frame "Coordinate system fixed to a component: position and angle, cut force and torque"
  import SI = ServoLab.SIunits;
  SI.Position x "x coordinate of the frame origin in the world frame";
  SI.Position y "y coordinate of the frame origin in the world frame";
  SI.Angle phi "Angle of the frame's x axis against the world x axis (counter-clockwise)";
  flow SI.Force fx "Cut force along the world x axis";
  flow SI.Force fy "Cut force along the world y axis";
  flow SI.Torque t "Cut torque about the z axis";
  annotation (Documentation(info="<html>
<p>The potential variables locate the frame; the flow variables are the force and torque
acting on the component at the frame, resolved in the world frame (as in PlanarMechanics).</p>
</html>"));
end Frame;
