within ServoLab.Mechanics.Planar;
package Examples "Examples of planar mechanisms"
  annotation (Documentation(info="<html>
<p>Small mechanisms that show the components; each has an <code>experiment</code> annotation.</p>
</html>"));
end Examples;
