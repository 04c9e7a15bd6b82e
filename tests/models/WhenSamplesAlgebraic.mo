model WhenSamplesAlgebraic "A when-clause sampling an algebraic variable at time events of an affine model (exponential solver)"
  parameter Real a(unit = "1/s") = 0.5 "Decay rate of x";
  Real x(start = 0, fixed = true) "x = (1 - exp(-a*t))/a";
  Real y "Algebraic: 3*x + 1";
  discrete Real yh(start = 0, fixed = true) "y sampled at t = 0.2, 0.4, 0.6, 0.8";
  output Real out "yh";
equation
  der(x) = 1 - a*x;
  y = 3*x + 1;
  when {time >= 0.2, time >= 0.4, time >= 0.6, time >= 0.8} then
    yh = y;
  end when;
  out = yh;
  annotation (
    experiment(StartTime = 0, StopTime = 1, Tolerance = 1e-8),
    __servolab(solver = "exponential"),
    Documentation(info = "<html><p>After the sample at t_k: yh = 3*(1 - exp(-a*t_k))/a + 1.  The
variable sampled is computed by the model's evaluation, not a state: the event must see it at
the event instant (in a single doStep over all four samples too).</p></html>"));
end WhenSamplesAlgebraic;
