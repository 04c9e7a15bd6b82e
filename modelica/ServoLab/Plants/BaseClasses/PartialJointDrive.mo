within ServoLab.Plants.BaseClasses;
partial model PartialJointDrive "Geared DC motor (Drives), damped load inertia and fixed base, with the common interface of the joint-drive plants"
  import SI = ServoLab.SIunits;

  // Motor and gear with their parameters R, L, Kt, Im, r and outputs i, phi_m, w_m, tau_m
  extends ServoLab.Drives.BaseClasses.PartialGearedMotor;

  // Parameters (public FMU interface); notation of Asada, ch. 2.1-2.2
  parameter SI.Inertia Il=2e-3 "Load (link) inertia about the joint axis (e.g. 0.3 kg at 8 cm radius of gyration)";
  parameter SI.RotationalDampingConstant b=1e-2 "Viscous damping of the joint bearings (load side, estimate)";

  input SI.Torque tau_ext(start=0) "External torque acting on the load (joint) shaft, positive in the direction of phi_l";

  output SI.Angle phi_l = load.phi "Load (joint) shaft angle";
  output SI.AngularVelocity w_l = load.w "Load (joint) shaft angular velocity";

  ServoLab.Rotational.Inertia load(final J=Il, phi(start=0), w(start=0)) "Load (link) inertia; its start values are consistent with the motor's (phi_l = phi_m/r)";
  ServoLab.Rotational.Damper bearing(final d=b) "Bearing damping of the joint axis";
  ServoLab.Rotational.Fixed fixed "Housing / robot base";
  ServoLab.Rotational.Torque extTorque "External torque on the load shaft";
equation
  extTorque.tau = tau_ext;
  connect(flange, load.flange_a);
  connect(support, fixed.flange);
  connect(load.flange_b, extTorque.flange);
  connect(extTorque.support, fixed.flange);
  connect(fixed.flange, bearing.flange_a);
  connect(bearing.flange_b, load.flange_b);
  annotation (Documentation(info="<html>
<p>Single-axis joint drive of Asada, <em>Introduction to Robotics</em>, ch. 2.2: a brushed
DC motor (eq. 2.1.1&ndash;2.1.4) drives the load inertia <code>Il</code> through an ideal
gear with reduction <code>r</code> (eq. 2.2.2); the joint bearings add viscous damping
<code>b</code> (eq. 2.2.5). The external torque <code>tau_ext</code> acts on the load shaft.</p>
<p>Motor and gear are those of
<a href=\"modelica://ServoLab.Drives.BaseClasses.PartialGearedMotor\">Drives.BaseClasses.PartialGearedMotor</a>,
extended here: the drive-side <code>flange</code> carries the load, the drive's
<code>support</code> is connected to the fixed base <code>fixed</code> (as are the bearing and
the reaction of the external torque). Each plant also extends the drive variant that gives it
its power stage (e.g. <code>Plants.VoltageDrive</code> extends this class and
<a href=\"modelica://ServoLab.Drives.VoltageFed\">Drives.VoltageFed</a>; the common base is
inherited once), so the component names (<code>motor</code>, <code>gear</code>,
<code>load</code>, ...) and the public interface are those the plants had before the Drives
package existed.</p>
</html>"));
end PartialJointDrive;
