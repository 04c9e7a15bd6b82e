model WhenSampler "Sample-and-hold by a when-clause on time, a counter with pre(), and a state-triggered when"
  parameter Real T(unit = "s") = 0.1 "Sampling period";
  parameter Real a(unit = "1/s") = 2 "Decay rate of x";
  Real x(start = 1, fixed = true) "Decaying state: x = exp(-a*t)";
  discrete Real x_held(start = 0, fixed = true) "x sampled at t = k*T (held between samples)";
  discrete Real t_next(start = 0, fixed = true) "Next sampling instant";
  Integer k(start = 0, fixed = true) "Number of samples taken";
  discrete Real t_half(start = -1, fixed = true) "Time x fell below 0.5: ln(2)/a";
  output Real y "x_held + k";
equation
  der(x) = -a*x;
  when {initial(), time >= pre(t_next)} then
    x_held = x;
    k = pre(k) + 1;
    t_next = k*T;
  end when;
  when x < 0.5 then
    t_half = time;
  end when;
  y = x_held + k;
  annotation (
    experiment(StartTime = 0, StopTime = 0.55, Tolerance = 1e-8),
    Documentation(info = "<html><p>Samples at t = 0, T, 2T, ...: for k*T &lt;= t &lt; (k+1)*T,
x_held = exp(-a*k*T) and the counter is k + 1. t_half = ln(2)/a = 0.34657.</p></html>"));
end WhenSampler;
