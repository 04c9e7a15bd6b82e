model WhenTwoTriggers "Two triggers of one when-clause that a time event makes true together, and a chain of relations it switches"
  Real x(start = 0, fixed = true) "Ramp, x = t";
  Real v "x - 1 from t = 0.5 on, x before";
  Real w "2 while v < 0, else 1";
  discrete Real n(start = 0, fixed = true) "Activations of the two-trigger clause";
  discrete Real y(start = 0, fixed = true) "w sampled at t = 0.5";
equation
  der(x) = 1;
  v = if time >= 0.5 then x - 1 else x;
  w = if v < 0 then 2 else 1;
  when {time >= 0.5, v < 0} then
    n = pre(n) + 1;
  end when;
  when time >= 0.5 then
    y = w;
  end when;
  annotation(experiment(StopTime = 1), __servolab(solver = "exponential"));
end WhenTwoTriggers;
