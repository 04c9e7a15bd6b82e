within ServoLab.Mechanics.Planar;
package Parts "Rigid parts: fixed frame, rigid translation, bodies"
  annotation (Documentation(info="<html>
<p>Components without degrees of freedom of their own (Fixed, FixedTranslation) and the bodies
that carry mass and inertia (Body, BodyShape).</p>
</html>"));
end Parts;
