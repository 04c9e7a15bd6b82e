within ServoLab.Plants.BaseClasses;
partial model PartialJointDrive "DC motor, ideal gear and damped load inertia, with the common interface of the joint-drive plants"
  import SI = ServoLab.SIunits;

  // Parameters (public FMU interface); notation of Asada, ch. 2.1-2.2
  parameter SI.Resistance R=1.9 "Armature resistance (12 V coreless DC motor, approx. Faulhaber 2342 S 012 CR)";
  parameter SI.Inductance L=65e-6 "Armature inductance (approx. Faulhaber 2342 S 012 CR)";
  parameter SI.ElectricalTorqueConstant Kt=13.4e-3 "Torque constant = back-EMF constant (approx. Faulhaber 2342 S 012 CR)";
  parameter SI.Inertia Im=5.8e-7 "Motor rotor inertia (approx. Faulhaber 2342 S 012 CR: 5.8 g.cm2)";
  parameter Real r(min=1, unit="1")=66 "Gear reduction ratio r = w_m/w_l > 1 (typical planetary gearhead)";
  parameter SI.Inertia Il=2e-3 "Load (link) inertia about the joint axis (e.g. 0.3 kg at 8 cm radius of gyration)";
  parameter SI.RotationalDampingConstant b=1e-2 "Viscous damping of the joint bearings (load side, estimate)";

  input SI.Torque tau_ext(start=0) "External torque acting on the load (joint) shaft, positive in the direction of phi_l";

  output SI.Current i = motor.i "Armature current";
  output SI.Angle phi_m = motor.phi "Motor shaft angle";
  output SI.AngularVelocity w_m = motor.w "Motor shaft angular velocity";
  output SI.Angle phi_l = load.phi "Load (joint) shaft angle";
  output SI.AngularVelocity w_l = load.w "Load (joint) shaft angular velocity";
  output SI.Torque tau_m = motor.tau "Motor (EMF) torque = Kt*i";

  ServoLab.Machines.DCMotor motor(final R=R, final L=L, final Kt=Kt, final Im=Im) "DC motor";
  ServoLab.Rotational.IdealGear gear(final ratio=r) "Gear reduction";
  ServoLab.Rotational.Inertia load(final J=Il, phi(start=0), w(start=0)) "Load (link) inertia; its start values are consistent with the motor's (phi_l = phi_m/r)";
  ServoLab.Rotational.Damper bearing(final d=b) "Bearing damping of the joint axis";
  ServoLab.Rotational.Fixed fixed "Housing / robot base";
  ServoLab.Rotational.Torque extTorque "External torque on the load shaft";
equation
  extTorque.tau = tau_ext;
  connect(motor.flange, gear.flange_a);
  connect(gear.flange_b, load.flange_a);
  connect(load.flange_b, extTorque.flange);
  connect(fixed.flange, bearing.flange_a);
  connect(bearing.flange_b, load.flange_b);
  annotation (Documentation(info="<html>
<p>Single-axis joint drive of Asada, <em>Introduction to Robotics</em>, ch. 2.2: a brushed
DC motor (eq. 2.1.1&ndash;2.1.4) drives the load inertia <code>Il</code> through an ideal
gear with reduction <code>r</code> (eq. 2.2.2); the joint bearings add viscous damping
<code>b</code> (eq. 2.2.5). The external torque <code>tau_ext</code> acts on the load shaft.
Extending models connect a source to the armature pins <code>motor.p</code> and
<code>motor.n</code>.</p>
</html>"));
end PartialJointDrive;
