model Integrator "Pure integrator der(x) = u, and the input fed through: exact answers by hand"
  input Real u(start = 0);
  input Real v(start = 0) "second input, fed through to y_v";
  output Real x;
  output Real y_u "= u (direct feedthrough)";
  output Real y_v "= v";
  Real xs(start = 0);
equation
  der(xs) = u;
  x = xs;
  y_u = u;
  y_v = v;
end Integrator;
