within ServoLab;
package Machines "Electrical machines (brushed DC motor)"
  annotation (Documentation(info="<html>
<p>Electrical machines built from <a href=\"modelica://ServoLab.Electrical\">Electrical</a>
and <a href=\"modelica://ServoLab.Rotational\">Rotational</a> components.</p>
</html>"));
end Machines;
