model TimeChainInteger "A time relation whose instant reads an Integer that another time relation decides"
  parameter Real t1 = 0.3 "Instant from which k = 1";
  Real x(start = 0, fixed = true) "Ramp, x = t";
  Integer k "1 from t1 on, 0 before";
  Real w "1 once time >= 10 - 10*k, i.e. from t1 on";
  discrete Real n(start = 0, fixed = true) "Activations of the clause on time >= 10 - 10*k";
  discrete Real tw(start = -1, fixed = true) "Time of the last activation";
equation
  der(x) = 1;
  k = if time >= t1 then 1 else 0;
  w = if time >= 10 - 10*k then 1 else 0;
  when time >= 10 - 10*k then
    n = pre(n) + 1;
    tw = time;
  end when;
  annotation(experiment(StopTime = 1), __servolab(solver = "exponential"));
end TimeChainInteger;
