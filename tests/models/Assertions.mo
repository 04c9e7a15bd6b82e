model Assertions "assert() on parameters (errors at initialization) and a warning-level assert on an input"
  parameter Real f(unit = "Hz") = 1000 "Switching frequency";
  parameter Real td(unit = "s") = 1e-6 "Dead time";
  input Real m(start = 0.5) "Duty cycle";
  Real x(start = 0, fixed = true) "Integral of m";
equation
  assert(f > 0, "f_pwm must be positive");
  assert(td < 0.5/f, "t_dead must be less than half a period");
  assert(m >= -1 and m <= 1, "m outside [-1, 1] is clamped", AssertionLevel.warning);
  der(x) = m;
  annotation (experiment(StopTime = 1, Tolerance = 1e-6));
end Assertions;
