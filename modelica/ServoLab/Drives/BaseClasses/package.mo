within ServoLab.Drives;
package BaseClasses "Partial drive shared by the drive variants"
  annotation (Documentation(info="<html>
<p>Not for direct use: the drives of <a href=\"modelica://ServoLab.Drives\">Drives</a> extend
these.</p>
</html>"));
end BaseClasses;
