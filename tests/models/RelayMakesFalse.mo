model RelayMakesFalse "Two relations crossing at one instant, the first's switch making the second false again"
  parameter Real x0 = -0.25 "Start of the ramp";
  Real x(start = x0, fixed = true) "Ramp, x = x0 + t";
  Real v "2 x up to x = 0, x - 1 after: never positive";
  discrete Real n(start = 0, fixed = true) "Times v > 0 became true";
equation
  der(x) = 1;
  v = if x > 0 then x - 1 else 2 * x;
  when v > 0 then
    n = pre(n) + 1;
  end when;
  annotation(experiment(StopTime = 1), __servolab(solver = "exponential"));
end RelayMakesFalse;
