within ServoLab.Mechanics.Planar;
package Sensors "Ideal sensors of frames"
  annotation (Documentation(info="<html>
<p>Ideal measurements of frame positions, velocities and relative angles; they take no force.</p>
</html>"));
end Sensors;
