within ServoLab.Rotational;
model IdealGear "Ideal gear without inertia (flange_a.phi - support.phi = ratio*(flange_b.phi - support.phi)), with a support flange"
  import SI = ServoLab.SIunits;
  extends ServoLab.Rotational.Interfaces.PartialElementaryTwoFlangesAndSupport;
  parameter Real ratio(start=1, unit="1") "Transmission ratio (flange_a.phi/flange_b.phi); r > 1 is a reduction";
  SI.Angle phi_a "Angle of flange_a with respect to the support (= flange_a.phi - support.phi)";
  SI.Angle phi_b "Angle of flange_b with respect to the support (= flange_b.phi - support.phi)";
equation
  phi_a = flange_a.phi - support.phi;
  phi_b = flange_b.phi - support.phi;
  phi_a = ratio*phi_b;
  0 = ratio*flange_a.tau + flange_b.tau;
  annotation (Documentation(info="<html>
<p>Ideal gear as <code>Modelica.Mechanics.Rotational.Components.IdealGear</code>: the angles of
the two flanges relative to the gearbox housing (<code>support</code>) are in the ratio
<code>ratio</code> (eq. 2.2.2 with <code>ratio = r</code>: <code>w_m = r*w_l</code>), the torques
in the inverse ratio (<code>tau_b = -ratio*tau_a</code>, lossless), and the housing takes the
reaction torque <code>support.tau = -flange_a.tau - flange_b.tau = (ratio - 1)*flange_a.tau</code>.
No inertia, no backlash, no friction.</p>
<p>The support is always present: connect it to
<a href=\"modelica://ServoLab.Rotational.Fixed\">Fixed</a> for a housing fixed in the inertial
frame, or to the body the gear is mounted on.</p>
</html>"));
end IdealGear;
