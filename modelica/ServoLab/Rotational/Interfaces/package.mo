within ServoLab.Rotational;
package Interfaces "Connectors and partial models of one-dimensional rotational mechanics"
  annotation (Documentation(info="<html>
<p>Flanges (potential <code>phi</code>, flow <code>tau</code>): <code>Flange_a</code>,
<code>Flange_b</code> and the housing flange <code>Support</code>; the partial models the
components extend, following <code>Modelica.Mechanics.Rotational.Interfaces</code>.
Components that exert a torque between a shaft and their housing (torque source, gear, EMF)
have an always-present <code>support</code>.</p>
</html>"));
end Interfaces;
