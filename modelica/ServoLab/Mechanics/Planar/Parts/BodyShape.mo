within ServoLab.Mechanics.Planar.Parts;
model BodyShape "Rigid link between two frames with a body at its centre of mass"
  import SI = ServoLab.SIunits;
  extends ServoLab.Mechanics.Planar.Interfaces.PartialTwoFrames;
  parameter SI.Position r[2]={1, 0} "Vector from frame_a to frame_b, resolved in frame_a";
  parameter SI.Position r_CM[2]={0.5, 0} "Vector from frame_a to the centre of mass, resolved in frame_a";
  parameter SI.Mass m(min=0)=1 "Mass of the link";
  parameter SI.Inertia I(min=0)=0.001 "Moment of inertia about the centre of mass";
  ServoLab.Mechanics.Planar.Parts.FixedTranslation frameTranslation(final r=r) "frame_a to frame_b";
  ServoLab.Mechanics.Planar.Parts.FixedTranslation toCentreOfMass(final r=r_CM) "frame_a to the centre of mass";
  ServoLab.Mechanics.Planar.Parts.Body body(final m=m, final I=I) "Mass and inertia at the centre of mass";
equation
  connect(frame_a, frameTranslation.frame_a);
  connect(frameTranslation.frame_b, frame_b);
  connect(frame_a, toCentreOfMass.frame_a);
  connect(toCentreOfMass.frame_b, body.frame_a);
  annotation (Documentation(info="<html>
<p>A link of a mechanism, as MSL MultiBody's BodyShape: the rigid vector <code>r</code> from
frame_a (proximal joint) to frame_b (distal joint or tip) and the body at <code>r_CM</code>. For the
links of the 2-link arm <code>r = {l, 0}</code>, <code>r_CM = {lc, 0}</code> (Asada Fig. 7.1.x).</p>
</html>"));
end BodyShape;
