model WhenEquation "Uses a when-equation (not supported)"
  Real x(start = 1, fixed = true) "State";
  discrete Real t_cross(start = 0, fixed = true) "Time x crossed 0.5";
equation
  der(x) = -x;
  when x < 0.5 then
    t_cross = time;
  end when;
end WhenEquation;
