within ServoLab.Electrical;
model ConstantVoltage "Source for constant voltage"
  import SI = ServoLab.SIunits;
  extends ServoLab.Electrical.Interfaces.OnePort;
  parameter SI.Voltage V(start=1) "Value of constant voltage";
equation
  v = V;
  annotation (Documentation(info="<html>
<p>Ideal source of the constant voltage <code>V</code> between pin <code>p</code> and pin <code>n</code>.</p>
</html>"));
end ConstantVoltage;
