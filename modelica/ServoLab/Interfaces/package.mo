within ServoLab;
package Interfaces "Connectors and partial models"
  annotation (Documentation(info="<html>
<p>Electrical pins (potential <code>v</code>, flow <code>i</code>), rotational flanges
(potential <code>phi</code>, flow <code>tau</code>), real signal connectors and the partial
models the components extend.</p>
</html>"));
end Interfaces;
