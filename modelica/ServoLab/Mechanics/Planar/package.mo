within ServoLab.Mechanics;
package Planar "Planar multibody components: frames, joints, bodies, forces, sensors"
  annotation (Documentation(info="<html>
<p>Mechanisms moving in the x-y plane, modelled the way the DLR PlanarMechanics library and the
MSL MultiBody library do it. Every component is connected through
<a href=\"modelica://ServoLab.Mechanics.Planar.Interfaces.Frame\">frames</a> carrying the position
<code>x, y</code> and the orientation angle <code>phi</code> of a coordinate system (potential
variables) and the cut force <code>fx, fy</code> (resolved in the world frame) and cut torque
<code>t</code> (flow variables).</p>
<p>Gravity comes from one <code>inner</code>
<a href=\"modelica://ServoLab.Mechanics.Planar.World\">World</a> per model (g and its direction,
default &minus;y). Joints (<a href=\"modelica://ServoLab.Mechanics.Planar.Joints.Revolute\">Revolute</a>,
<a href=\"modelica://ServoLab.Mechanics.Planar.Joints.Prismatic\">Prismatic</a>) prefer their
coordinates as states (<code>StateSelect.prefer</code>), so a serial chain is integrated in joint
coordinates: the compiler differentiates the position constraints of the bodies (index reduction)
and keeps the joint angles and speeds as states.</p>
<p>The 2-link arm of Asada, <em>Introduction to Robotics</em>, ch. 7 is
<a href=\"modelica://ServoLab.Mechanics.Planar.Examples.TwoLinkArmSwing\">Examples.TwoLinkArmSwing</a>
and <a href=\"modelica://ServoLab.Plants.TwoLinkArm\">Plants.TwoLinkArm</a>.</p>
</html>"));
end Planar;
