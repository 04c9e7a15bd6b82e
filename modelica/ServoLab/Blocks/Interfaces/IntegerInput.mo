within ServoLab.Blocks.Interfaces;
connector IntegerInput = input Integer "'input Integer' as connector"
  annotation (Documentation(info="<html>
<p>Connector of an Integer input signal.</p>
</html>"));
