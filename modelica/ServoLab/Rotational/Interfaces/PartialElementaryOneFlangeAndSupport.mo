within ServoLab.Rotational.Interfaces;
partial model PartialElementaryOneFlangeAndSupport "Partial model of an elementary component with one shaft flange and a support (always present)"
  Flange_b flange "Flange of shaft";
  Support support "Support/housing of the component";
equation
  0 = flange.tau + support.tau "No inertia: the support takes the reaction torque";
  annotation (Documentation(info="<html>
<p>For textual models of elementary components without inertia that act between a shaft
<code>flange</code> and their housing <code>support</code> (torque source, EMF): the torque
balance <code>support.tau = -flange.tau</code> is part of this class. Angles of the component
are to be taken relative to <code>support.phi</code>.</p>
<p>Unlike <code>Modelica.Mechanics.Rotational.Interfaces.PartialElementaryOneFlangeAndSupport2</code>
the support is always present (no <code>useSupport</code> parameter): a structural parameter
would become a settable FMU parameter, and connecting the support to
<a href=\"modelica://ServoLab.Rotational.Fixed\">Fixed</a> costs nothing after alias
elimination. The support must be connected.</p>
</html>"));
end PartialElementaryOneFlangeAndSupport;
