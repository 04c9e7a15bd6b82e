model Singular "Balanced in count but structurally singular: y is never determined"
  Real x(start = 1, fixed = true) "State";
  Real y "Unknown appearing nowhere solvable";
  Real z "Over-determined";
equation
  der(x) = -x;
  z = x;
  z = 2*x;
end Singular;
