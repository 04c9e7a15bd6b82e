within ServoLab.Blocks;
package Interfaces "Signal connectors"
  annotation (Documentation(info="<html>
<p>Connectors of Real, Boolean and Integer signals, as in
<code>Modelica.Blocks.Interfaces</code>.</p>
</html>"));
end Interfaces;
