within ServoLab.Rotational.Interfaces;
connector Flange_b "One-dimensional rotational flange of a shaft (non-filled circle icon)"
  import SI = ServoLab.SIunits;
  SI.Angle phi "Absolute rotation angle of the flange";
  flow SI.Torque tau "Cut torque in the flange";
  annotation (Documentation(info="<html>
<p>Flange of a one-dimensional rotational shaft: absolute angle <code>phi</code>, cut torque <code>tau</code> (positive into the component). Same variables as <a href=\"modelica://ServoLab.Rotational.Interfaces.Flange_a\">Flange_a</a>; by convention the right (driven) flange of a component.</p>
</html>"));
end Flange_b;
