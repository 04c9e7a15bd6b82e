model ExponentialNonlinear "Nonlinear, with a stiff affine part: the exponential (Rosenbrock) solver"
  parameter Real k = 1e4 "Rate of the stiff linear part [1/s]";
  Real x(start = 1, fixed = true) "Nonlinear state: x = 1/(1 + t)";
  Real y(start = 0, fixed = true) "Follows x^2 with time constant 1/k";
equation
  der(x) = -x^2;
  der(y) = -k*(y - x^2);
  annotation (__servolab(solver = "exponential"));
end ExponentialNonlinear;
