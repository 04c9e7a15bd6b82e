model Unbalanced "Two unknowns, one equation"
  Real x(start = 1, fixed = true) "State";
  Real y "Undetermined";
equation
  der(x) = -x;
end Unbalanced;
