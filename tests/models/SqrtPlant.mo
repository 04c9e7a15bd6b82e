model SqrtPlant "der(x) = sqrt(u): the FMU fails (non-finite values) as soon as u < 0"
  input Real u(start = 1);
  output Real x;
  Real xs(start = 0);
equation
  der(xs) = sqrt(u);
  x = xs;
end SqrtPlant;
