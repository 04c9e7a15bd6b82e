within ServoLab;
package Blocks "Signal (causal block) connectors"
  annotation (Documentation(info="<html>
<p>The signal side of the library, following <code>Modelica.Blocks</code>; for now only its
<a href=\"modelica://ServoLab.Blocks.Interfaces\">Interfaces</a>.</p>
</html>"));
end Blocks;
