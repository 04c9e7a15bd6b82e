within ServoLab.Mechanics.Planar.Interfaces;
partial model PartialTwoFrames "Component with two frames"
  ServoLab.Mechanics.Planar.Interfaces.Frame_a frame_a "First frame of the component";
  ServoLab.Mechanics.Planar.Interfaces.Frame_b frame_b "Second frame of the component";
  annotation (Documentation(info="<html>
<p>Base of the components that connect two frames (joints, rigid translations, links).</p>
</html>"));
end PartialTwoFrames;
