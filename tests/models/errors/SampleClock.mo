model SampleClock "Uses sample() (not supported: its period would be frozen at compile time)"
  Real x(start = 1, fixed = true) "State";
  discrete Real x_held(start = 0, fixed = true) "Sampled x";
equation
  der(x) = -x;
  when sample(0, 0.1) then
    x_held = x;
  end when;
end SampleClock;
