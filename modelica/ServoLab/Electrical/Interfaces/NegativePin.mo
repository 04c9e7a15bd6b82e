within ServoLab.Electrical.Interfaces;
connector NegativePin "Negative pin of an electrical component"
  import SI = ServoLab.SIunits;
  SI.ElectricPotential v "Potential at the pin";
  flow SI.Current i "Current flowing into the pin";
  annotation (Documentation(info="<html>
<p>Pin with the variables of <a href=\"modelica://ServoLab.Electrical.Interfaces.Pin\">Pin</a>, used as the negative terminal of a component.</p>
</html>"));
end NegativePin;
