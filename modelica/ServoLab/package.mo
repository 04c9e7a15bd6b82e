within;
package ServoLab "Acausal models of robot joint drives (DC motor, gear, load) for FMI 2.0 export"
  annotation (
    version="0.1.0",
    Documentation(info="<html>
<p>ServoLab models single-axis robot joint drives: a brushed DC motor
(armature resistance <code>R</code>, inductance <code>L</code>, torque constant
<code>Kt</code>, rotor inertia <code>Im</code>) driving a joint through an ideal gear
(reduction ratio <code>r</code> &gt; 1) into a load inertia <code>Il</code> with bearing
damping <code>b</code>. Notation and physics follow H. Harry Asada, <em>Introduction to
Robotics</em> (MIT 2.12 lecture notes), ch. 2.1 (eq. 2.1.1&ndash;2.1.9) and ch. 2.2
(eq. 2.2.1&ndash;2.2.9).</p>
<p>The library follows the layout and sign conventions of the Modelica Standard Library
(connectors with potential and flow variables, <code>OnePort</code>,
<code>PartialTwoFlanges</code>, <code>IdealGear</code> with
<code>flange_a.phi = ratio*flange_b.phi</code>) but does not depend on it.
Plants intended for FMU export are in <a href=\"modelica://ServoLab.Plants\">Plants</a>.</p>
</html>"));
end ServoLab;
