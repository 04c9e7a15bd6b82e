model Aliases "Positive, negated, scaled and constant aliases around a one-state linear ODE"
  parameter Real tau = 0.5 "Time constant of the decay [s]";
  parameter Real k = 2.5 "Scale factor of the scaled alias";
  parameter Real x0 = 1 "Initial value of the state x";
  Real x(start = x0, fixed = true) "State; closed form x(t) = x0*exp(-t/tau)";
  Real a "Positive alias of x (a = x)";
  Real b "Negated alias of a (0 = a + b, so b = -x)";
  Real c "Scaled alias of b (c = k*b = -k*x)";
  Real d "Constant alias (d = 3)";
  Real e "Negated alias written on the left-hand side (-e = a, so e = -x)";
  output Real y1 "Positive alias of the state: y1 = x0*exp(-t/tau)";
  output Real y2 "Scaled alias: y2 = -k*x0*exp(-t/tau)";
  output Real y3 "Scaled alias plus constant alias plus negated alias: y3 = 3 - (k + 1)*x0*exp(-t/tau)";
equation
  der(x) = -a/tau;
  a = x;
  0 = a + b;
  c = k*b;
  d = 3;
  -e = a;
  y1 = a;
  -y2 = -c;
  y3 = c + d + e;
  annotation (
    experiment(StartTime = 0, StopTime = 2, Tolerance = 1e-6),
    Documentation(info = "<html><p>Closed form: x = x0*exp(-t/tau); y1 = x, y2 = -k*x,
y3 = 3 - (k + 1)*x. With the defaults at t = 2: x = exp(-4) = 0.0183156389.</p></html>"));
end Aliases;
