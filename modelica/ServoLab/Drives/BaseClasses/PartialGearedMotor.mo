within ServoLab.Drives.BaseClasses;
partial model PartialGearedMotor "DC motor and ideal gear in one housing, with a drive-side flange and a support flange, without the load"
  import SI = ServoLab.SIunits;

  // Parameters; notation of Asada, ch. 2.1-2.2
  parameter SI.Resistance R=1.9 "Armature resistance (12 V coreless DC motor, approx. Faulhaber 2342 S 012 CR)";
  parameter SI.Inductance L=65e-6 "Armature inductance (approx. Faulhaber 2342 S 012 CR)";
  parameter SI.ElectricalTorqueConstant Kt=13.4e-3 "Torque constant = back-EMF constant (approx. Faulhaber 2342 S 012 CR)";
  parameter SI.Inertia Im=5.8e-7 "Motor rotor inertia (approx. Faulhaber 2342 S 012 CR: 5.8 g.cm2)";
  parameter Real r(min=1, unit="1")=66 "Gear reduction ratio r = w_m/w_l > 1 (typical planetary gearhead)";

  output SI.Current i = motor.i "Armature current";
  output SI.Angle phi_m = motor.phi "Motor shaft angle";
  output SI.AngularVelocity w_m = motor.w "Motor shaft angular velocity";
  output SI.Torque tau_m = motor.tau "Motor (EMF) torque = Kt*i";

  ServoLab.Rotational.Interfaces.Flange_b flange "Drive-side flange (gear output), to the load or joint";
  ServoLab.Rotational.Interfaces.Support support "Housing of motor and gear (takes the reaction torque)";

  ServoLab.Machines.DCMotor motor(final R=R, final L=L, final Kt=Kt, final Im=Im) "DC motor";
  ServoLab.Rotational.IdealGear gear(final ratio=r) "Gear reduction";
equation
  connect(motor.flange, gear.flange_a);
  connect(gear.flange_b, flange);
  connect(motor.support, support);
  connect(gear.support, support);
  annotation (Documentation(info="<html>
<p>The part every joint drive shares: a brushed DC motor (eq. 2.1.1&ndash;2.1.4; parameters
<code>R</code>, <code>L</code>, <code>Kt</code>, <code>Im</code>) and an ideal gear with
reduction <code>r</code> (eq. 2.2.2, <code>w_m = r*w_l</code>), both mounted in one housing,
the <code>support</code> flange. The gear output is the drive-side <code>flange</code>; the load
is not part of the drive.</p>
<p>Outputs: armature current <code>i</code>, motor torque <code>tau_m = Kt*i</code>, and the
motor shaft angle and speed <code>phi_m</code>, <code>w_m</code> <em>relative to the
support</em>, i.e. what an encoder on the motor shaft measures (with a fixed support they are
the absolute angle and speed).</p>
<p>Mounting: connect <code>support</code> to
<a href=\"modelica://ServoLab.Rotational.Fixed\">Fixed</a> for a drive on a fixed base, or to the
body that carries the drive (the joint-2 drive of a 2-link arm sits on link 1); the reaction
torque of motor and gear then acts on that body (torque balance of the drive:
<code>flange.tau + support.tau = Im*der(motor.rotor.w)</code>, the absolute acceleration of the
rotor). Extending models connect an electrical source to the armature pins
<code>motor.p</code> and <code>motor.n</code>.</p>
</html>"));
end PartialGearedMotor;
