within ServoLab.Plants;
package BaseClasses "Partial plants shared by the exported drives"
  annotation (Documentation(info="<html>
<p>Not for direct use: the exported plants extend these.</p>
</html>"));
end BaseClasses;
