within ServoLab.Rotational.Interfaces;
partial model PartialTwoFlanges "Component with two rotational flanges flange_a and flange_b"
  Flange_a flange_a "Flange of left shaft";
  Flange_b flange_b "Flange of right shaft";
  annotation (Documentation(info="<html>
<p>Partial model of a component with two rotational flanges, without equations.</p>
</html>"));
end PartialTwoFlanges;
