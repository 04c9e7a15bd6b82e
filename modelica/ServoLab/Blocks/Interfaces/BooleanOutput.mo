within ServoLab.Blocks.Interfaces;
connector BooleanOutput = output Boolean "'output Boolean' as connector"
  annotation (Documentation(info="<html>
<p>Connector of a Boolean output signal.</p>
</html>"));
