within ServoLab.Blocks.Interfaces;
connector BooleanInput = input Boolean "'input Boolean' as connector"
  annotation (Documentation(info="<html>
<p>Connector of a Boolean input signal.</p>
</html>"));
