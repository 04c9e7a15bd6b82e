model ExponentialNonlinear "Asks for the exponential solver but is not affine in its state"
  Real x(start = 1, fixed = true) "State";
equation
  der(x) = -x^2;
  annotation (__servolab(solver = "exponential"));
end ExponentialNonlinear;
