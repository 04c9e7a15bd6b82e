model ParameterBindings "Parameters bound to other parameters, and a state start value bound to a parameter"
  parameter Real p1 = 2 "Free parameter (decay rate)";
  parameter Real p2 = 2*p1 "Derived parameter (= 4)";
  parameter Real p3 = p2 + p1 "Derived parameter (= 6), initial value of x";
  parameter Integer n = 3 "Integer parameter";
  parameter Real p4 = n*p3/p2 "Derived from an Integer and Reals (= 4.5)";
  final parameter Real p5 = p4 - p1 "Final derived parameter (= 2.5)";
  Real x(start = p3, fixed = true) "State: x(t) = p2/p1 + (p3 - p2/p1)*exp(-p1*t)";
  output Real y1 "y1 = x";
  output Real y2 "y2 = p5*x + p4";
equation
  der(x) = -p1*x + p2;
  y1 = x;
  y2 = p5*x + p4;
  annotation (
    experiment(StartTime = 0, StopTime = 2, Tolerance = 1e-6),
    Documentation(info = "<html><p>Defaults: x(t) = 2 + 4*exp(-2*t), y2 = 2.5*x + 4.5.</p></html>"));
end ParameterBindings;
