within ServoLab.Mechanics.Planar;
package Interfaces "Connectors and partial models of planar mechanics"
  annotation (Documentation(info="<html>
<p>The frame connectors and the partial model with two frames.</p>
</html>"));
end Interfaces;
