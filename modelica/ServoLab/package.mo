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
(one class per file, <code>package.order</code>; connectors with potential and flow variables;
every domain with its own <code>Interfaces</code>; <code>OnePort</code>,
<code>PartialTwoFlanges</code>, <code>IdealGear</code> with
<code>flange_a.phi - support.phi = ratio*(flange_b.phi - support.phi)</code>) but does not
depend on it. Packages:</p>
<ul>
<li><a href=\"modelica://ServoLab.SIunits\">SIunits</a>: SI types with units;</li>
<li><a href=\"modelica://ServoLab.Blocks\">Blocks</a>: signal connectors (<code>Blocks.Interfaces</code>);</li>
<li><a href=\"modelica://ServoLab.Electrical\">Electrical</a>: analog components, EMF, ideal
switch and diode, H-bridge, PWM (<code>Electrical.Interfaces</code>: pins, <code>OnePort</code>);</li>
<li><a href=\"modelica://ServoLab.Rotational\">Rotational</a>: 1-D rotational mechanics
(<code>Rotational.Interfaces</code>: <code>Flange_a</code>, <code>Flange_b</code>,
<code>Support</code> and the partial models); gear, torque source and EMF have an always-present
<code>support</code> flange that takes the reaction torque, so drives can sit on moving bodies;</li>
<li><code>Mechanics</code>: planar multibody mechanics (<code>Mechanics.Planar</code>);</li>
<li><a href=\"modelica://ServoLab.Machines\">Machines</a>: the brushed DC motor (with a support);</li>
<li><a href=\"modelica://ServoLab.Drives\">Drives</a>: reusable joint drives without load
(motor, gear and power stage, with a drive-side <code>flange</code> and a <code>support</code>):
<code>VoltageFed</code>, <code>AveragedBridgeFed</code>, <code>PWMBridgeFed</code>,
<code>GateBridgeFed</code>;</li>
<li><a href=\"modelica://ServoLab.Plants\">Plants</a>: the plants exported as FMUs, a drive
with its load and a fixed base;</li>
<li><a href=\"modelica://ServoLab.Examples\">Examples</a>: small models to simulate.</li>
</ul>
</html>"));
end ServoLab;
