model SyntaxError "Missing semicolon after an equation"
  Real x(start = 1, fixed = true) "State";
equation
  der(x) = -x
end SyntaxError;
