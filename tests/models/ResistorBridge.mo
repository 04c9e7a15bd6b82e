model ResistorBridge "Wheatstone bridge of five resistors fed by a constant voltage (linear algebraic loop), with a capacitor across R4 giving one state"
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

  parameter Real V0(unit = "V") = 10 "Source voltage";
  parameter Real C4(unit = "F") = 1e-3 "Capacitance across R4";

  ConstantVoltage source(V = V0) "Supply (node A to ground)";
  Ground ground "Ground";
  Resistor r1(R = 100) "Node A to node B";
  Resistor r2(R = 200) "Node B to ground";
  Resistor r3(R = 300) "Node A to node C";
  Resistor r4(R = 400) "Node C to ground";
  Resistor r5(R = 500) "Bridge resistor, node B to node C";
  Capacitor c4(C = C4) "Capacitor across R4 (node C to ground), starts discharged";

  output Real vB(unit = "V") = r2.v "Potential of node B";
  output Real vC(unit = "V") = c4.v "Potential of node C (capacitor voltage)";
  output Real i5(unit = "A") = r5.i "Bridge current from B to C";
equation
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
    experiment(StartTime = 0, StopTime = 1, Tolerance = 1e-6),
    Documentation(info = "<html>
<p>Steady state (capacitor open), nodal analysis with G = 1/R:
(G1 + G2 + G5)*vB - G5*vC = G1*V0, -G5*vB + (G3 + G4 + G5)*vC = G3*V0.
Defaults: vB = 6.5806452 V, vC = 5.9354839 V, i5 = 1.2903226e-3 A.</p>
<p>Transient: vC(t) = vCss*(1 - exp(-t/te)), te = C4*Rth with
Rth = R3 || R4 || (R5 + R1 || R2) = 131.61290 Ohm, te = 0.13161290 s; vB and i5 follow
from vB = (G1*V0 + G5*vC)/(G1 + G2 + G5), i5 = (vB - vC)/R5.
At t = 0: vC = 0, vB = 5.8823529 V, i5 = 0.011764706 A.</p></html>"));
end ResistorBridge;
