within ServoLab;
package Electrical "Analog electrical components (ideal, linear), switches, diodes, H-bridge and PWM"
  annotation (Documentation(info="<html>
<p>Basic analog components following <code>Modelica.Electrical.Analog</code>: passive
elements, ground, sources, sensors and the electro-mechanical converter <code>EMF</code> (with a
rotational support flange); the ideal switch and diode, the H-bridge and the PWM modulator of the
switched drives. Pins and partial models are in
<a href=\"modelica://ServoLab.Electrical.Interfaces\">Interfaces</a>.</p>
</html>"));
end Electrical;
