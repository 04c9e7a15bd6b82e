model WhenSamplesSwitched "A when-clause sampling, at a time event, a variable that the event's own relation switches"
  Real x(start = 0, fixed = true) "Ramp";
  Real v "2 x from t = 0.5 on, 0 before";
  discrete Real y(start = 0, fixed = true) "v sampled at t = 0.5";
equation
  der(x) = 1;
  v = if time >= 0.5 then 2 * x else 0;
  when time >= 0.5 then
    y = v;
  end when;
  annotation(experiment(StopTime = 1), __servolab(solver = "exponential"));
end WhenSamplesSwitched;
