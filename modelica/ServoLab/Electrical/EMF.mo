within ServoLab.Electrical;
model EMF "Ideal electro-mechanical energy converter (torque constant Kt = back-EMF constant)"
  import SI = ServoLab.SIunits;
  parameter SI.ElectricalTorqueConstant Kt(start=1) "Torque constant = back-EMF constant (eq. 2.1.1, 2.1.3)";
  SI.Voltage v "Voltage drop between the two pins = back EMF E";
  SI.Current i "Current flowing from pin p to pin n";
  SI.Angle phi(start=0) "Angle of the shaft flange with respect to the (fixed) support";
  SI.AngularVelocity w(start=0) "Angular velocity of the shaft flange";
  SI.Torque tau "Electrical torque exerted on the shaft (= Kt*i)";
  ServoLab.Interfaces.PositivePin p "Positive electrical pin";
  ServoLab.Interfaces.NegativePin n "Negative electrical pin";
  ServoLab.Interfaces.Flange_b flange "Shaft flange";
equation
  v = p.v - n.v;
  0 = p.i + n.i;
  i = p.i;
  phi = flange.phi;
  w = der(phi);
  v = Kt*w "Back EMF, eq. 2.1.3";
  tau = Kt*i "Motor torque, eq. 2.1.1";
  flange.tau = -tau;
end EMF;
