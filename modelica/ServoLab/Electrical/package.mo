within ServoLab;
package Electrical "Analog electrical components (ideal, linear)"
  annotation (Documentation(info="<html>
<p>Basic analog components following <code>Modelica.Electrical.Analog</code>: passive
elements, ground, sources, sensors and the electro-mechanical converter <code>EMF</code>.</p>
</html>"));
end Electrical;
