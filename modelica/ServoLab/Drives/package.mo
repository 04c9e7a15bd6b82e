within ServoLab;
package Drives "Reusable joint drives: DC motor, gear and power stage, with a drive-side flange and a support flange, without the load"
  annotation (Documentation(info="<html>
<p>A joint drive is a brushed DC motor and an ideal gear in one housing, fed by a power stage.
Every drive has</p>
<ul>
<li>the drive-side <code>flange</code> (gear output), to be connected to the load or the joint;</li>
<li>the <code>support</code> flange (housing of motor and gear), to be connected to
<a href=\"modelica://ServoLab.Rotational.Fixed\">Rotational.Fixed</a> for a fixed base, or to the
body that carries the drive, which then takes the reaction torque;</li>
<li>the parameters <code>R</code>, <code>L</code>, <code>Kt</code>, <code>Im</code>, <code>r</code>
(notation of the lecture notes, ch. 2.1&ndash;2.2) with the defaults of the plants;</li>
<li>the outputs <code>i</code> (armature current), <code>phi_m</code>, <code>w_m</code> (motor
shaft angle and speed relative to the support: where the encoders sit) and <code>tau_m</code>
(motor torque <code>Kt*i</code>).</li>
</ul>
<p>Variants, by power stage and input:</p>
<table border=\"1\" cellspacing=\"0\" cellpadding=\"2\">
<tr><th>Drive</th><th>Input</th><th>Power stage</th><th>Plant built on it</th></tr>
<tr><td><a href=\"modelica://ServoLab.Drives.VoltageFed\">VoltageFed</a></td><td><code>u</code> [V]</td>
<td>ideal voltage source</td><td><code>Plants.VoltageDrive</code></td></tr>
<tr><td><a href=\"modelica://ServoLab.Drives.AveragedBridgeFed\">AveragedBridgeFed</a></td><td><code>m</code> (duty)</td>
<td>H-bridge averaged over a PWM period</td><td><code>Plants.AveragedDrive</code></td></tr>
<tr><td><a href=\"modelica://ServoLab.Drives.PWMBridgeFed\">PWMBridgeFed</a></td><td><code>m</code> (duty)</td>
<td>PWM modulator and switch-level H-bridge with free-wheeling diodes</td><td><code>Plants.PWMDrive</code></td></tr>
<tr><td><a href=\"modelica://ServoLab.Drives.GateBridgeFed\">GateBridgeFed</a></td><td><code>gates</code> (pattern)</td>
<td>switch-level H-bridge, gates set directly</td><td><code>Plants.GateDrive</code></td></tr>
</table>
<p>The names say how the motor is fed, so that they do not clash with the
<a href=\"modelica://ServoLab.Plants\">Plants</a>, which are a drive <em>with</em> its load
(<code>Plants.VoltageDrive</code> = <code>Drives.VoltageFed</code> + load inertia, bearing
damping and external torque). The plants extend the drive they are built on, so the drive's
components keep their names (<code>motor</code>, <code>gear</code>, ...) in the exported
FMUs.</p>
</html>"));
end Drives;
