model GearedInertias "Two inertias coupled by an ideal gear (index reduction), driven by a constant torque, with viscous damping on the output"
  connector Flange "Rotational flange"
    Real phi(unit = "rad") "Absolute rotation angle";
    flow Real tau(unit = "N.m") "Cut torque in the flange";
  end Flange;

  model Inertia "Rotational inertia"
    parameter Real J(unit = "kg.m2") = 1 "Moment of inertia";
    Flange flange_a "Left flange";
    Flange flange_b "Right flange";
    Real phi(unit = "rad", start = 0) "Rotation angle";
    Real w(unit = "rad/s", start = 0) "Angular velocity";
  equation
    phi = flange_a.phi;
    phi = flange_b.phi;
    w = der(phi);
    J*der(w) = flange_a.tau + flange_b.tau;
  end Inertia;

  model IdealGear "Ideal gear, flange_a.phi = ratio*flange_b.phi"
    parameter Real ratio = 1 "Transmission ratio";
    Flange flange_a "Input (fast) flange";
    Flange flange_b "Output (slow) flange";
  equation
    flange_a.phi = ratio*flange_b.phi;
    0 = ratio*flange_a.tau + flange_b.tau;
  end IdealGear;

  model Damper "Viscous damper to ground: torque d*der(flange.phi) opposing the motion"
    parameter Real d(unit = "N.m.s/rad") = 0 "Damping constant";
    Flange flange "Damped flange";
  equation
    flange.tau = d*der(flange.phi);
  end Damper;

  model ConstantTorque "Constant torque acting on a flange"
    parameter Real tau0(unit = "N.m") = 1 "Torque acting on the flange";
    Flange flange "Driven flange";
  equation
    flange.tau = -tau0;
  end ConstantTorque;

  parameter Real J1(unit = "kg.m2") = 0.01 "Inertia on the fast (input) side";
  parameter Real J2(unit = "kg.m2") = 0.5 "Inertia on the slow (output) side";
  parameter Real ratio = 10 "Gear ratio phi1/phi2";
  parameter Real d(unit = "N.m.s/rad") = 1.5 "Viscous damping on the output side";
  parameter Real T(unit = "N.m") = 1 "Constant driving torque on the input side";

  ConstantTorque drive(tau0 = T) "Driving torque";
  Inertia inertia1(J = J1, phi(fixed = true), w(fixed = true)) "Input inertia (starts at rest)";
  IdealGear gear(ratio = ratio) "Ideal gear";
  Inertia inertia2(J = J2) "Output inertia (start values consistent with inertia1: 0)";
  Damper damper(d = d) "Output damping";

  output Real w2(unit = "rad/s") = inertia2.w "Output speed: ratio*T/d*(1 - exp(-t/te)), te = (J2 + ratio^2*J1)/d";
  output Real phi2(unit = "rad") = inertia2.phi "Output angle: ratio*T/d*(t - te*(1 - exp(-t/te)))";
  output Real w1(unit = "rad/s") = inertia1.w "Input speed: ratio*w2";
equation
  connect(drive.flange, inertia1.flange_a);
  connect(inertia1.flange_b, gear.flange_a);
  connect(gear.flange_b, inertia2.flange_a);
  connect(inertia2.flange_b, damper.flange);
  annotation (
    experiment(StartTime = 0, StopTime = 3, Tolerance = 1e-6),
    Documentation(info = "<html><p>Reflected to the output: (J2 + ratio^2*J1)*der(w2) = ratio*T - d*w2.
Defaults: te = 1.5/1.5 = 1 s, final speed ratio*T/d = 6.6667 rad/s.
w2(t) = 6.6667*(1 - exp(-t)), phi2(t) = 6.6667*(t - 1 + exp(-t)), w1 = 10*w2.</p></html>"));
end GearedInertias;
