within ServoLab.Machines;
model DCMotor "Permanent-magnet brushed DC motor: armature R-L circuit, EMF and rotor inertia, with a support flange"
  import SI = ServoLab.SIunits;
  parameter SI.Resistance R=1.9 "Armature (terminal) resistance";
  parameter SI.Inductance L=65e-6 "Armature (rotor) inductance";
  parameter SI.ElectricalTorqueConstant Kt=13.4e-3 "Torque constant = back-EMF constant";
  parameter SI.Inertia Im=5.8e-7 "Rotor moment of inertia";

  ServoLab.Electrical.Interfaces.PositivePin p "Positive armature terminal";
  ServoLab.Electrical.Interfaces.NegativePin n "Negative armature terminal";
  ServoLab.Rotational.Interfaces.Flange_b flange "Motor shaft";
  ServoLab.Rotational.Interfaces.Support support "Stator/housing of the motor (takes the reaction torque)";
  ServoLab.Electrical.Resistor resistor(final R=R) "Armature resistance";
  ServoLab.Electrical.Inductor inductor(final L=L, i(start=0, fixed=true)) "Armature inductance";
  ServoLab.Electrical.EMF emf(final Kt=Kt) "Electro-mechanical converter";
  ServoLab.Rotational.Inertia rotor(final J=Im, phi(start=0), w(start=0)) "Rotor inertia";

  SI.Current i = inductor.i "Armature current (from p to n)";
  SI.Voltage v = p.v - n.v "Armature terminal voltage u";
  SI.Voltage E = emf.v "Back EMF (eq. 2.1.3)";
  SI.Torque tau = emf.tau "Electrical torque on the rotor (= Kt*i, eq. 2.1.1)";
  SI.Angle phi = emf.phi "Rotor angle with respect to the stator (support): the encoder angle";
  SI.AngularVelocity w = emf.w "Rotor angular velocity with respect to the stator (support)";
equation
  assert(R >= 0, "DCMotor: the armature resistance R must not be negative");
  assert(L > 0, "DCMotor: the armature inductance L must be positive");
  assert(Im > 0, "DCMotor: the rotor inertia Im must be positive");
  assert(Kt > 0, "DCMotor: the torque constant Kt must be positive (swap the terminals p and n to reverse the motor)");
  connect(p, resistor.p);
  connect(resistor.n, inductor.p);
  connect(inductor.n, emf.p);
  connect(emf.n, n);
  connect(emf.flange, rotor.flange_a);
  connect(rotor.flange_b, flange);
  connect(emf.support, support);
  annotation (Documentation(info="<html>
<p>Armature circuit <code>u = R*i + L*di/dt + E</code> (eq. 2.1.4) with back EMF
<code>E = Kt*w</code> (eq. 2.1.3) and motor torque <code>tau = Kt*i</code> (eq. 2.1.1);
the rotor inertia <code>Im</code> is between the EMF and the shaft <code>flange</code>.
Friction is not modelled.</p>
<p>The stator is the <code>support</code> flange: while the EMF drives the rotor with
<code>tau</code>, the reaction <code>-tau</code> acts on the body the support is connected to
(cut torque <code>support.tau = tau</code>, MSL sign convention). Connect it to
<a href=\"modelica://ServoLab.Rotational.Fixed\">Fixed</a> for a motor fixed in the inertial
frame, or to the body the motor is mounted on (a motor on a robot link). <code>phi</code> and
<code>w</code> are the rotor angle and speed relative to the stator, as an encoder on the motor
measures them; the rotor inertia <code>Im</code> acts on its absolute motion
(<code>rotor.phi</code>).</p>
<p>The armature current starts at 0 (fixed). The rotor's start values are 0 but not fixed:
mounted alone they are the initial state (at rest); in a mechanism whose states are other
coordinates (the joints of an arm) the rotor starts where the mechanism puts it.</p>
<p>Default parameters are of a 12 V, ~17 W coreless (ironless) brushed DC motor of 23 mm
diameter; they are approximately the catalogue values of a Faulhaber 2342 S 012 CR
(R = 1.9 Ohm, L = 65 uH, Kt = 13.4 mN.m/A, rotor inertia 5.8 g.cm2; no-load speed
about 8100 rpm, mechanical time constant R*Im/Kt^2 = 6 ms). They are representative,
rounded figures; check the current datasheet before quantitative use.</p>
</html>"));
end DCMotor;
