model SettleRC "An RC circuit charging towards V; a when-clause records when v passes a threshold close to V"
  parameter Real V = 10 "Source voltage";
  parameter Real T = 1e-3 "Time constant";
  parameter Real hi = 9.999 "Threshold";
  Real v(start = 0, fixed = true) "Capacitor voltage: V (1 - exp(-t/T))";
  discrete Real th(start = -1, fixed = true) "Time v > hi became true: T ln(V/(V - hi))";
equation
  T*der(v) = V - v;
  when v > hi then
    th = time;
  end when;
  annotation(experiment(StopTime = 0.04), __servolab(solver = "exponential"));
end SettleRC;
