within ServoLab.Rotational.Interfaces;
connector Support "Support/housing flange of a one-dimensional rotational component"
  import SI = ServoLab.SIunits;
  SI.Angle phi "Absolute rotation angle of the support/housing";
  flow SI.Torque tau "Reaction torque in the support/housing";
  annotation (Documentation(info="<html>
<p>The flange of the housing (stator, gearbox casing) of a component: the same variables as
<a href=\"modelica://ServoLab.Rotational.Interfaces.Flange_a\">Flange_a</a> (absolute angle
<code>phi</code>, cut torque <code>tau</code>, positive into the component), so a support can be
connected to any flange: to <a href=\"modelica://ServoLab.Rotational.Fixed\">Fixed</a> for a
housing fixed in the inertial frame, or to the flange of a moving body (a motor and gear mounted
on a robot link) that then takes the reaction torque. Counterpart of
<code>Modelica.Mechanics.Rotational.Interfaces.Support</code>.</p>
</html>"));
end Support;
