within ServoLab.Plants.BaseClasses;
partial model PartialCompliantJointDrive "Geared DC motor whose compliant gear output is cut at the load: load angle and speed in, torque out (a drive FMU of a split robot)"
  import SI = ServoLab.SIunits;

  // Motor and gear with their parameters R, L, Kt, Im, r and outputs i, phi_m, w_m, tau_m
  extends ServoLab.Drives.BaseClasses.PartialGearedMotor;

  parameter SI.RotationalSpringConstant c=2000 "Torsional stiffness of the gear output (small harmonic drive, 1e3-5e3 N.m/rad)";
  parameter SI.RotationalDampingConstant d=0.2 "Damping of the gear's torsional compliance";

  input SI.Angle phi_load(start=0) "Angle of the load (joint) relative to the drive housing";
  input SI.AngularVelocity w_load(start=0) "Angular velocity of the load (joint) relative to the drive housing";
  input SI.AngularAcceleration a_support(start=0) "Absolute angular acceleration of the housing (0 on a fixed base)";

  output SI.Torque tau = c*(phi_g - phi_load) + d*(w_g - w_load) "Torque of the compliance on the load (joint torque), reaction on the body carrying the housing";
  output SI.Torque tau_r = tau/r - tau_m "Torque of the rotor on the body carrying the housing besides -tau: -Im*(absolute rotor acceleration)";
  output SI.Angle phi_g = gearAngle.phi "Gear output angle relative to the housing";
  output SI.AngularVelocity w_g = gearSpeed.w "Gear output angular velocity relative to the housing";

  ServoLab.Rotational.Fixed fixed "Housing (the drive's own frame)";
  ServoLab.Rotational.Torque loadTorque "Torque of the load on the gear output (-tau)";
  ServoLab.Rotational.Torque inertialTorque "Inertial torque -Im*a_support on the rotor, the housing's acceleration seen in its own frame";
  ServoLab.Rotational.AngleSensor gearAngle "Gear output angle";
  ServoLab.Rotational.SpeedSensor gearSpeed "Gear output speed";
equation
  loadTorque.tau = -tau;
  inertialTorque.tau = -Im*a_support;
  connect(support, fixed.flange);
  connect(flange, loadTorque.flange);
  connect(loadTorque.support, fixed.flange);
  connect(inertialTorque.flange, motor.flange);
  connect(inertialTorque.support, fixed.flange);
  connect(flange, gearAngle.flange);
  connect(flange, gearSpeed.flange);
  annotation (Documentation(info="<html>
<p>A <a href=\"modelica://ServoLab.Drives\">joint drive</a> (DC motor and ideal gear) whose
mechanical port is made causal so that it can be exported alone and coupled to an arm FMU by a
co-simulation master: the gear output drives the load through the gear's torsional compliance,
a <a href=\"modelica://ServoLab.Rotational.SpringDamper\">SpringDamper</a> <code>c</code>,
<code>d</code> whose far flange is the load, given by the inputs <code>phi_load</code>,
<code>w_load</code> (the joint angle and speed, relative to the housing). The output
<code>tau = c*(phi_g - phi_load) + d*(w_g - w_load)</code> is the joint torque.</p>
<p>Coordinates are those of the housing. A housing carried by a moving body (the elbow drive on
link 1) turns with that body's absolute acceleration <code>a_support</code>; in the housing's
frame the rotor then feels the inertial torque <code>-Im*a_support</code>, which is applied to
it, so the rotor follows its absolute motion exactly as in the monolithic robot. The body
carrying the housing takes, besides the reaction <code>-tau</code> of the joint torque, the
rotor's reaction <code>tau_r = -Im*(absolute rotor acceleration) = tau/r - tau_m</code>
(torque balance of the rotor and the lossless gear; no acceleration needed). With both outputs
applied to the arm, the split robot has the equations of
<a href=\"modelica://ServoLab.Plants.CompliantTwoAxisRobot\">CompliantTwoAxisRobot</a>.</p>
<p>Why the cut is at the compliance: a rigid gear output would make the load's acceleration
depend algebraically on the drive's torque and vice versa (an algebraic loop between the FMUs,
or a constraint that only the monolithic model can solve). The compliance makes the
interface torque a function of the states and the inputs, and the joint angles and speeds
states of the arm. The default stiffness is that of a small harmonic drive; with the reflected
rotor inertia <code>r^2*Im</code> against the link the compliance mode is near 140 Hz, which a
1 kHz controller does not excite and a macro step of 0.1 ms resolves.</p>
<p>The rotor starts at 0 (gear output at 0): the arm's pose should start at 0, or set the
drive's states (<code>motor.rotor.phi</code>, <code>motor.rotor.w</code>) as start values.</p>
</html>"));
end PartialCompliantJointDrive;
