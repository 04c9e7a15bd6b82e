model NoEvent "noEvent(if ...) with a continuous right-hand side, and an event-generating if on a state relation"
  parameter Real x0 = 2 "Initial value of x";
  parameter Real c = 1 "Threshold";
  parameter Real a = 1 "Decay rate above the threshold";
  Real x(start = x0, fixed = true) "State: linear decay above c, exponential decay below";
  Real y(start = 0, fixed = true) "State integrating 1 while x > c (time spent above the threshold)";
  output Real x_out "x(t) = x0 - a*t for t <= t1 = (x0 - c)/a, c*exp(-a*(t - t1)/c) after";
  output Real y_out "y(t) = min(t, t1)";
  output Real s "Indicator: 1 while x > c, -1 after (event-generating if)";
equation
  der(x) = noEvent(if x > c then -a else -a*x/c);
  der(y) = if x > c then 1 else 0;
  s = if x > c then 1 else -1;
  x_out = x;
  y_out = y;
  annotation (
    experiment(StartTime = 0, StopTime = 3, Tolerance = 1e-6),
    Documentation(info = "<html><p>Defaults: t1 = 1; x = 2 - t on [0, 1], x = exp(-(t - 1)) after;
y = min(t, 1); s = 1 before t1, -1 after. The right-hand side of der(x) is continuous at t1
(both branches give -a), so noEvent is harmless there; der(y) jumps and needs the event.</p></html>"));
end NoEvent;
