model HeldAtRounding "x held at x0 until t = 0.5, then moving at slope s; relation x + a >= b, with x0 + a = b in decimals"
  parameter Real a = 0.509 "Offset";
  parameter Real b = 1.51 "Threshold";
  parameter Real x0 = 1.001 "Held value: x0 + a - b is 0 in doubles, (x0 + a) >= b is false";
  parameter Real s = -1 "Slope from t = 0.5";
  Real x(start = x0, fixed = true) "x0, then x0 + s (t - 0.5)";
  Real y "1 while x + a >= b, -1 else";
  discrete Real nr(start = 0, fixed = true) "Times y > 0 became true";
  discrete Real nf(start = 0, fixed = true) "Times y < 0 became true";
  discrete Real tf(start = -1, fixed = true) "Time it last did";
equation
  der(x) = if time < 0.5 then 0 else s;
  y = if x + a >= b then 1 else -1;
  when y > 0 then
    nr = pre(nr) + 1;
  end when;
  when y < 0 then
    nf = pre(nf) + 1;
    tf = time;
  end when;
  annotation(experiment(StopTime = 1));
end HeldAtRounding;
