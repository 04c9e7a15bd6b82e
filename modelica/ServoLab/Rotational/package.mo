within ServoLab;
package Rotational "One-dimensional rotational mechanics with support flanges"
  annotation (Documentation(info="<html>
<p>Components following <code>Modelica.Mechanics.Rotational</code> and its sign conventions
(flange torques positive into the component). Components that exert a torque between a shaft
and their housing &mdash; the <a href=\"modelica://ServoLab.Rotational.IdealGear\">IdealGear</a>
and the torque source <a href=\"modelica://ServoLab.Rotational.Torque\">Torque</a> (and the
electrical <a href=\"modelica://ServoLab.Electrical.EMF\">EMF</a>) &mdash; have a
<code>support</code> flange that takes the reaction torque. Unlike the MSL's optional supports
(<code>useSupport</code>), it is always present: connect it to
<a href=\"modelica://ServoLab.Rotational.Fixed\">Fixed</a> for a housing fixed in the inertial
frame, or to the flange of the body the component is mounted on (a drive on a robot link).
Connectors and partial models are in <a href=\"modelica://ServoLab.Rotational.Interfaces\">Interfaces</a>.</p>
</html>"));
end Rotational;
