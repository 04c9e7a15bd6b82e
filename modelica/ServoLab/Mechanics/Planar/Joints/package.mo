within ServoLab.Mechanics.Planar;
package Joints "Joints: revolute and prismatic"
  annotation (Documentation(info="<html>
<p>Joints with one degree of freedom. Their coordinate and its derivative are preferred as
states (<code>stateSelect</code> parameter), so a serial chain is integrated in joint
coordinates.</p>
</html>"));
end Joints;
