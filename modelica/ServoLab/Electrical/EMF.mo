within ServoLab.Electrical;
model EMF "Ideal electro-mechanical energy converter (torque constant Kt = back-EMF constant) with a support flange"
  import SI = ServoLab.SIunits;
  extends ServoLab.Rotational.Interfaces.PartialElementaryOneFlangeAndSupport;
  parameter SI.ElectricalTorqueConstant Kt(start=1) "Torque constant = back-EMF constant (eq. 2.1.1, 2.1.3)";
  SI.Voltage v "Voltage drop between the two pins = back EMF E";
  SI.Current i "Current flowing from pin p to pin n";
  SI.Angle phi(start=0) "Angle of the shaft flange with respect to the support (= flange.phi - support.phi)";
  SI.AngularVelocity w(start=0) "Angular velocity of the shaft flange with respect to the support (= der(phi))";
  SI.Torque tau "Electrical torque exerted on the shaft (= Kt*i); the support takes -tau";
  ServoLab.Electrical.Interfaces.PositivePin p "Positive electrical pin";
  ServoLab.Electrical.Interfaces.NegativePin n "Negative electrical pin";
equation
  v = p.v - n.v;
  0 = p.i + n.i;
  i = p.i;
  phi = flange.phi - support.phi;
  w = der(phi);
  v = Kt*w "Back EMF, eq. 2.1.3";
  tau = Kt*i "Motor torque, eq. 2.1.1";
  flange.tau = -tau;
  annotation (Documentation(info="<html>
<p>Converts electrical into mechanical power as <code>Modelica.Electrical.Analog.Basic.EMF</code>
does: back EMF <code>v = Kt*w</code> (eq. 2.1.3) and torque <code>tau = Kt*i</code> on the shaft
<code>flange</code> (eq. 2.1.1), both relative to the stator, the <code>support</code> flange,
which takes the reaction torque <code>support.tau = -flange.tau</code> (the motor torque acts
backwards on its housing). <code>phi</code> and <code>w</code> are the shaft angle and speed
with respect to the support: what an encoder on the motor measures.</p>
<p>The support is always present: connect it to
<a href=\"modelica://ServoLab.Rotational.Fixed\">Fixed</a> for a motor fixed in the inertial
frame, or to the body the motor is mounted on.</p>
</html>"));
end EMF;
