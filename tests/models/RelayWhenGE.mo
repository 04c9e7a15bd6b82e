model RelayWhenGE "RelayWhen with a relay that switches at equality: x >= c"
  parameter Real c = 0.3 "Threshold of the relay on x";
  Real x(start = 0, fixed = true) "Ramp, x = t";
  Real v "x - 1 once x >= c, x before";
  discrete Real n(start = 0, fixed = true) "Times v < 0 became true";
  discrete Real tv(start = -1, fixed = true) "Time it last did";
equation
  der(x) = 1;
  v = if x >= c then x - 1 else x;
  when v < 0 then
    n = pre(n) + 1;
    tv = time;
  end when;
  annotation(experiment(StopTime = 1), __servolab(solver = "exponential"));
end RelayWhenGE;
