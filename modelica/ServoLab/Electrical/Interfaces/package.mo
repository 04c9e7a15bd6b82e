within ServoLab.Electrical;
package Interfaces "Connectors and partial models of analog electrical components"
  annotation (Documentation(info="<html>
<p>Pins (potential <code>v</code>, flow <code>i</code>) and the partial models
<code>TwoPin</code> and <code>OnePort</code>, following
<code>Modelica.Electrical.Analog.Interfaces</code>.</p>
</html>"));
end Interfaces;
