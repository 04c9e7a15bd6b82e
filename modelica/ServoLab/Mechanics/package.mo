within ServoLab;
package Mechanics "Mechanical systems beyond one-dimensional rotation"
  annotation (Documentation(info="<html>
<p>Multibody mechanics. <a href=\"modelica://ServoLab.Mechanics.Planar\">Planar</a> holds the
planar multibody components the 2-link arm is built from.</p>
</html>"));
end Mechanics;
