model SampledBridge "ResistorBridge with the resistance of R2 stepped at every sample: its linear system's matrix reads a discrete Real, so its factors are found again by their entries"
  connector Pin "Electrical pin"
    Real v(unit = "V") "Potential at the pin";
    flow Real i(unit = "A") "Current flowing into the pin";
  end Pin;

  partial model OnePort "Two-pin component with voltage v and current i from p to n"
    Pin p "Positive pin";
    Pin n "Negative pin";
    Real v(unit = "V") "Voltage drop p.v - n.v";
    Real i(unit = "A") "Current from p to n";
  equation
    v = p.v - n.v;
    0 = p.i + n.i;
    i = p.i;
  end OnePort;

  model Resistor "Ideal resistor"
    extends OnePort;
    parameter Real R(unit = "Ohm") = 1 "Resistance";
  equation
    v = R*i;
  end Resistor;

  model Capacitor "Ideal capacitor"
    extends OnePort(v(start = 0, fixed = true));
    parameter Real C(unit = "F") = 1 "Capacitance";
  equation
    i = C*der(v);
  end Capacitor;

  model ConstantVoltage "Ideal constant voltage source"
    extends OnePort;
    parameter Real V(unit = "V") = 1 "Source voltage";
  equation
    v = V;
  end ConstantVoltage;

  model Ground "Ground node"
    Pin p "Ground pin";
  equation
    p.v = 0;
  end Ground;

  model SampledResistor "Resistor whose resistance is an input held between events"
    extends OnePort;
    input Real R(unit = "Ohm") "Resistance";
  equation
    v = R*i;
  end SampledResistor;

  parameter Real V0(unit = "V") = 10 "Source voltage";
  parameter Real C4(unit = "F") = 1e-4 "Capacitance across R4";
  parameter Real R2(unit = "Ohm") = 50 "Resistance step of r2";
  parameter Real T(unit = "s") = 0.05 "Sampling period";
  discrete Real Rs(start = 500, fixed = true) "Resistance of r2: R2*(1 + |k - 10|) from the k-th sample on";
  discrete Real t_next(start = 0, fixed = true) "Next sampling instant";
  Integer k(start = 0, fixed = true) "Number of samples taken";

  ConstantVoltage source(V = V0) "Supply (node A to ground)";
  Ground ground "Ground";
  Resistor r1(R = 100) "Node A to node B";
  SampledResistor r2(R = Rs) "Node B to ground";
  Resistor r3(R = 300) "Node A to node C";
  Resistor r4(R = 400) "Node C to ground";
  Resistor r5(R = 500) "Bridge resistor, node B to node C";
  Capacitor c4(C = C4) "Capacitor across R4 (node C to ground), starts discharged";

  output Real vB(unit = "V") = r1.n.v "Potential of node B";
  output Real vC(unit = "V") = c4.v "Potential of node C (capacitor voltage)";
equation
  when {initial(), time >= pre(t_next)} then
    k = pre(k) + 1;
    t_next = k*T;
    Rs = R2*(1 + abs(k - 10));
  end when;
  connect(source.p, r1.p);
  connect(source.p, r3.p);
  connect(r1.n, r2.p);
  connect(r1.n, r5.p);
  connect(r3.n, r4.p);
  connect(r3.n, r5.n);
  connect(r3.n, c4.p);
  connect(r2.n, ground.p);
  connect(r4.n, ground.p);
  connect(c4.n, ground.p);
  connect(source.n, ground.p);
  annotation (
    experiment(StartTime = 0, StopTime = 1, Tolerance = 1e-8),
    Documentation(info = "<html>
<p>On [(k-1)T, kT) R2 is Rs = R2*(1 + |k - 10|): 10 different matrices on the way down and up again
(k = 1..20), more than the 8 a linear system keeps, so factors are evicted and found again.
Per interval the capacitor sees its Thevenin equivalent (node C with the capacitor removed):
vC relaxes to Vth with the time constant C4*Rth, Rth = R3 || R4 || (R5 + R1 || Rs).</p></html>"));
end SampledBridge;
