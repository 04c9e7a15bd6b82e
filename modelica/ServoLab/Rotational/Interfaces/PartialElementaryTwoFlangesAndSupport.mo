within ServoLab.Rotational.Interfaces;
partial model PartialElementaryTwoFlangesAndSupport "Partial model of an elementary component with two shaft flanges and a support (always present)"
  extends PartialTwoFlanges;
  Support support "Support/housing of the component";
equation
  0 = flange_a.tau + flange_b.tau + support.tau "No inertia: the support takes the reaction torque";
  annotation (Documentation(info="<html>
<p>For textual models of elementary components without inertia between two shaft flanges that
are mounted in a housing <code>support</code> (gear): the torque balance
<code>support.tau = -flange_a.tau - flange_b.tau</code> is part of this class. Angles of the
component are to be taken relative to <code>support.phi</code>.</p>
<p>Counterpart of <code>Modelica.Mechanics.Rotational.Interfaces.PartialElementaryTwoFlangesAndSupport2</code>
with the support always present (see
<a href=\"modelica://ServoLab.Rotational.Interfaces.PartialElementaryOneFlangeAndSupport\">PartialElementaryOneFlangeAndSupport</a>).
The support must be connected.</p>
</html>"));
end PartialElementaryTwoFlangesAndSupport;
