within ServoLab.Blocks.Interfaces;
connector RealOutput = output Real "'output Real' as connector"
  annotation (Documentation(info="<html>
<p>Connector of a Real output signal.</p>
</html>"));
