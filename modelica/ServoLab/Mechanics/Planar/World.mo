within ServoLab.Mechanics.Planar;
model World "Gravity field of a planar model (use as inner world)"
  import SI = ServoLab.SIunits;
  parameter SI.Acceleration g=9.81 "Magnitude of the gravity acceleration";
  parameter Real n[2]={0, -1} "Direction of gravity (unit vector in the world frame), default -y";
  annotation (
    defaultComponentName="world",
    defaultComponentPrefixes="inner",
    Documentation(info="<html>
<p>Every <a href=\"modelica://ServoLab.Mechanics.Planar.Parts.Body\">Body</a> refers to the
<code>outer World world</code>: the gravity acceleration acting on it is <code>g*n</code>. Put one
<code>inner World world</code> at the top of each model; <code>g = 0</code> switches gravity off.</p>
</html>"));
end World;
