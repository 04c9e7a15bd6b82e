within ServoLab.Electrical.Interfaces;
connector Pin "Pin of an electrical component"
  import SI = ServoLab.SIunits;
  SI.ElectricPotential v "Potential at the pin";
  flow SI.Current i "Current flowing into the pin";
  annotation (Documentation(info="<html>
<p>Generic electrical pin: potential <code>v</code>, current <code>i</code> flowing into the component (as <code>Modelica.Electrical.Analog.Interfaces.Pin</code>).</p>
</html>"));
end Pin;
