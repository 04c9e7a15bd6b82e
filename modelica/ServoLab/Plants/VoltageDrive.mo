within ServoLab.Plants;
model VoltageDrive "Voltage-driven DC motor, ideal gear and damped load inertia (single-axis joint drive)"
  import SI = ServoLab.SIunits;

  extends ServoLab.Plants.BaseClasses.PartialJointDrive;
  extends ServoLab.Drives.VoltageFed;
  annotation (
    experiment(StartTime=0, StopTime=0.1, Tolerance=1e-6, Interval=1e-4),
    __servolab(solver="exponential"),
    Documentation(info="<html>
<p>Single-axis joint drive of Asada, <em>Introduction to Robotics</em>, ch. 2.2: a brushed
DC motor (eq. 2.1.1&ndash;2.1.4) drives the load inertia <code>Il</code> through an ideal
gear with reduction <code>r</code> (eq. 2.2.2, <code>w_l = w_m/r</code>,
<code>tau_load = r*tau</code>); the joint bearings add viscous damping <code>b</code>
(eq. 2.2.5). The external torque <code>tau_ext</code> acts on the load shaft.</p>
<h4>Interface</h4>
<table border=\"1\" cellspacing=\"0\" cellpadding=\"2\">
<tr><th>Name</th><th>Causality</th><th>Unit</th><th>Meaning</th></tr>
<tr><td>u</td><td>input</td><td>V</td><td>armature voltage (start 0)</td></tr>
<tr><td>tau_ext</td><td>input</td><td>N.m</td><td>external torque on the load shaft (start 0)</td></tr>
<tr><td>i</td><td>output</td><td>A</td><td>armature current</td></tr>
<tr><td>phi_m</td><td>output</td><td>rad</td><td>motor shaft angle</td></tr>
<tr><td>w_m</td><td>output</td><td>rad/s</td><td>motor shaft angular velocity</td></tr>
<tr><td>phi_l</td><td>output</td><td>rad</td><td>load (joint) angle = phi_m/r</td></tr>
<tr><td>w_l</td><td>output</td><td>rad/s</td><td>load (joint) angular velocity = w_m/r</td></tr>
<tr><td>tau_m</td><td>output</td><td>N.m</td><td>motor (EMF) torque Kt*i</td></tr>
<tr><td>R, L, Kt, Im</td><td>parameter</td><td>Ohm, H, N.m/A, kg.m2</td><td>motor</td></tr>
<tr><td>r, Il, b</td><td>parameter</td><td>1, kg.m2, N.m.s/rad</td><td>gear ratio, load inertia, bearing damping</td></tr>
</table>
<h4>Structure</h4>
<p>The drive <a href=\"modelica://ServoLab.Drives.VoltageFed\">Drives.VoltageFed</a> (input
<code>u</code>, motor, gear) with the load of
<a href=\"modelica://ServoLab.Plants.BaseClasses.PartialJointDrive\">PartialJointDrive</a>; the
drive's support is fixed.</p>
<h4>Initial state</h4>
<p>Everything starts at rest: armature current 0, motor angle and speed 0 (fixed); the load
start values (0) are consistent with them through the gear.</p>
<h4>Default parameters</h4>
<p>Motor: approximately the catalogue values of a 12 V, 23 mm coreless brushed DC motor
(Faulhaber 2342 S 012 CR class: R = 1.9 Ohm, L = 65 uH, Kt = 13.4 mN.m/A,
Im = 5.8 g.cm2); representative rounded figures, not a certified datasheet copy.
Gear r = 66 (planetary gearhead; the notes give 20&ndash;100 as typical for robots).
Load Il = 2e-3 kg.m2 and bearing damping b = 0.01 N.m.s/rad are estimates for a small link.</p>
<p>Reflected to the joint (eq. 2.2.7&ndash;2.2.9): I = Il + r^2*Im = 4.53e-3 kg.m2,
B = b + r^2*Kt^2/R = 0.422 N.m.s/rad, k = r*Kt/R = 0.465 N.m/V; time constant
I/B = 10.7 ms. Steady state for constant u and tau_ext = 0:
w_m = Kt*u/(R*b/r^2 + Kt^2) (874 rad/s at 12 V).</p>
</html>"));
end VoltageDrive;
