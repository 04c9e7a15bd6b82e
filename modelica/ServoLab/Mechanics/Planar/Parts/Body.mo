within ServoLab.Mechanics.Planar.Parts;
model Body "Rigid body with mass and inertia; its frame is at the centre of mass"
  import SI = ServoLab.SIunits;
  outer ServoLab.Mechanics.Planar.World world "Gravity field";
  parameter SI.Mass m(min=0)=1 "Mass";
  parameter SI.Inertia I(min=0)=0.001 "Moment of inertia about the centre of mass (z axis)";
  ServoLab.Mechanics.Planar.Interfaces.Frame_a frame_a "Frame at the centre of mass";
  SI.Velocity v[2] "Velocity of the centre of mass (world frame)";
  SI.Acceleration a[2] "Acceleration of the centre of mass (world frame)";
  SI.AngularVelocity w "Angular velocity";
  SI.AngularAcceleration z "Angular acceleration";
equation
  v = {der(frame_a.x), der(frame_a.y)};
  a = der(v);
  w = der(frame_a.phi);
  z = der(w);
  // Newton, written per component: rumoca 0.10.2 folds parameters in whole-array products
  // (world.g*world.n) to their default values
  m*(a[1] - world.g*world.n[1]) = frame_a.fx "Newton along x: the weight m*g*n acts on the centre of mass";
  m*(a[2] - world.g*world.n[2]) = frame_a.fy "Newton along y";
  I*z = frame_a.t "Euler about the centre of mass";
  annotation (Documentation(info="<html>
<p>Newton's and Euler's equations of a rigid body in the plane (Asada ch. 7.1): the cut force at
the frame plus the weight <code>m*g*n</code> of the <code>outer</code> world accelerate the centre
of mass; the cut torque accelerates the rotation with <code>I</code> about the centre of mass.
Position and velocity are not preferred as states: in a mechanism the joint coordinates are.</p>
</html>"));
end Body;
