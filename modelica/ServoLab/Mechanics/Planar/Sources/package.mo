within ServoLab.Mechanics.Planar;
package Sources "Forces and torques from signals"
  annotation (Documentation(info="<html>
<p>External loads on frames, driven by input signals.</p>
</html>"));
end Sources;
