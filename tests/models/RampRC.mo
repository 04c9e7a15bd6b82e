model RampRC "RC low-pass driven by a ramp, switched off at t_off (affine between events: exact exponential solver)"
  parameter Real k(unit = "V/s") = 10 "Slope of the source voltage";
  parameter Real tau(unit = "s") = 0.02 "Time constant R*C";
  parameter Real t_off(unit = "s") = 0.05 "Source off from t_off";
  Real v(start = 0, fixed = true) "Capacitor voltage";
  output Real y "Capacitor voltage";
equation
  tau*der(v) = (if time < t_off then k*time else 0) - v;
  y = v;
  annotation (
    experiment(StartTime = 0, StopTime = 0.1, Tolerance = 1e-6),
    __servolab(solver = "exponential"),
    Documentation(info = "<html><p>For t &lt; t_off: v = k*(t - tau*(1 - exp(-t/tau)));
after: v = v(t_off)*exp(-(t - t_off)/tau).</p></html>"));
end RampRC;
