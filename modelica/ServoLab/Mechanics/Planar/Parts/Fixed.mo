within ServoLab.Mechanics.Planar.Parts;
model Fixed "Frame fixed in the world at a given position and angle"
  import SI = ServoLab.SIunits;
  parameter SI.Position r[2]={0, 0} "Position of the frame in the world frame";
  parameter SI.Angle phi=0 "Angle of the frame against the world frame";
  ServoLab.Mechanics.Planar.Interfaces.Frame_b frame "Frame fixed in the world";
equation
  frame.x = r[1];
  frame.y = r[2];
  frame.phi = phi;
  annotation (Documentation(info="<html>
<p>The ground of a mechanism: the frame does not move; the force and torque it takes are the
support reactions.</p>
</html>"));
end Fixed;
