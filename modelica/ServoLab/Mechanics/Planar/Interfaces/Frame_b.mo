within ServoLab.Mechanics.Planar.Interfaces;
connector Frame_b "Frame of a component (hollow icon)"
  extends Frame;
  annotation (Documentation(info="<html>
<p>Same as <a href=\"modelica://ServoLab.Mechanics.Planar.Interfaces.Frame\">Frame</a>; the
distinct name marks the side of a component (frame_b).</p>
</html>"));
end Frame_b;
