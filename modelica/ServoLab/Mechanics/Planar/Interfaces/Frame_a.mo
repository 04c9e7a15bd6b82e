within ServoLab.Mechanics.Planar.Interfaces;
connector Frame_a "Frame of a component (filled icon)"
  extends Frame;
  annotation (Documentation(info="<html>
<p>Same as <a href=\"modelica://ServoLab.Mechanics.Planar.Interfaces.Frame\">Frame</a>; the
distinct name marks the side of a component (frame_a).</p>
</html>"));
end Frame_a;
