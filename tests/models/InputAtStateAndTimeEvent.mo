model InputAtStateAndTimeEvent "A time event sampling an input at the instant a state event switches a relation"
  input Real u(start = 0) "Sampled at t = 0.5";
  parameter Real c = 0.5 "Threshold of the relation on x";
  Real x(start = 0, fixed = true) "Ramp, x = t";
  Real w "1 once x > c";
  discrete Real s(start = 0, fixed = true) "u sampled at t = 0.5";
equation
  der(x) = 1;
  w = if x > c then 1 else 0;
  when time >= 0.5 then
    s = u;
  end when;
  annotation(experiment(StopTime = 1), __servolab(solver = "exponential"));
end InputAtStateAndTimeEvent;
