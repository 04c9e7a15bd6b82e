model ZeroHoldGE "x = 0 until t = 0.5, then falling: x >= 0 holds with its indicator exactly 0 until then"
  Real x(start = 0, fixed = true) "0 until t = 0.5, then 0.5 - t";
  Real y "1 while x >= 0, -1 after";
  discrete Real n(start = 0, fixed = true) "Times y < 0 became true";
  discrete Real tx(start = -1, fixed = true) "Time it last did";
equation
  der(x) = if time < 0.5 then 0 else -1;
  y = if x >= 0 then 1 else -1;
  when y < 0 then
    n = pre(n) + 1;
    tx = time;
  end when;
  annotation(experiment(StopTime = 1));
end ZeroHoldGE;
