model SwitchedRLC "Series RLC under a relay on the integral of its capacitor voltage (affine and time-invariant between events: exponential solver)"
  parameter Real V0(unit = "V") = 10 "Source voltage: V0 while e < e_max, else -V0";
  parameter Real e_max(unit = "V.s") = 0.02 "Threshold of the relay on e";
  parameter Real R(unit = "Ohm") = 200 "Resistance (overdamped above 2*sqrt(L/C))";
  parameter Real L(unit = "H") = 1e-2 "Inductance";
  parameter Real C(unit = "F") = 1e-5 "Capacitance";
  Real i(start = 0, fixed = true) "Current";
  Real v(start = 0, fixed = true) "Capacitor voltage";
  Real e(start = 0, fixed = true) "Integral of v (a zero eigenvalue)";
  output Real y "Integral of the capacitor voltage";
equation
  L*der(i) = (if e < e_max then V0 else -V0) - R*i - v;
  C*der(v) = i;
  der(e) = v;
  y = e;
  annotation (
    experiment(StartTime = 0, StopTime = 0.02, Tolerance = 1e-6),
    __servolab(solver = "exponential"),
    Documentation(info = "<html><p>Between events x = (i, v, e) follows x' = A x + b with the
source +V0 or -V0: the piecewise exact solution is expm of the augmented matrix, the events the
roots of e = e_max (a limit cycle about a millisecond apart).  Real eigenvalues for
R &gt; 2*sqrt(L/C), a complex pair below, a double one at it.</p></html>"));
end SwitchedRLC;
