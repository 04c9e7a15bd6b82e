within ServoLab.Blocks.Interfaces;
connector RealInput = input Real "'input Real' as connector"
  annotation (Documentation(info="<html>
<p>Connector of a Real input signal.</p>
</html>"));
