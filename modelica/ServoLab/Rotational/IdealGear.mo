within ServoLab.Rotational;
model IdealGear "Ideal gear without inertia (flange_a.phi = ratio*flange_b.phi)"
  import SI = ServoLab.SIunits;
  extends ServoLab.Interfaces.PartialTwoFlanges;
  parameter Real ratio(start=1, unit="1") "Transmission ratio (flange_a.phi/flange_b.phi); r > 1 is a reduction";
equation
  flange_a.phi = ratio*flange_b.phi;
  0 = ratio*flange_a.tau + flange_b.tau;
end IdealGear;
