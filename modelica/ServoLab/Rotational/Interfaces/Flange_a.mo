within ServoLab.Rotational.Interfaces;
connector Flange_a "One-dimensional rotational flange of a shaft (filled circle icon)"
  import SI = ServoLab.SIunits;
  SI.Angle phi "Absolute rotation angle of the flange";
  flow SI.Torque tau "Cut torque in the flange";
  annotation (Documentation(info="<html>
<p>Flange of a one-dimensional rotational shaft: absolute angle <code>phi</code>, cut torque <code>tau</code> (positive into the component). Same variables as <a href=\"modelica://ServoLab.Rotational.Interfaces.Flange_b\">Flange_b</a>; by convention the left (driving) flange of a component.</p>
</html>"));
end Flange_a;
