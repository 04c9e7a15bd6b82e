within ServoLab;
package Rotational "One-dimensional rotational mechanics (without support flanges)"
  annotation (Documentation(info="<html>
<p>Components following <code>Modelica.Mechanics.Rotational</code> and its sign
conventions; the optional support flanges of the MSL are omitted (all housings are
fixed to the inertial frame).</p>
</html>"));
end Rotational;
