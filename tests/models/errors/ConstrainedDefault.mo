model ConstrainedDefault "A replaceable component whose constraining clause sets a parameter, not redeclared"
  model Gain "Ramp of slope k"
    parameter Real k = 1 "Slope";
    output Real y "Ramp";
  equation
    y = k*time;
  end Gain;

  parameter Real kk = 3 "Slope given to the component";
  replaceable Gain g constrainedby Gain(final k = kk) "The component, its default type";
  output Real y = g.y "The component's ramp";
  annotation (experiment(StartTime = 0, StopTime = 1));
end ConstrainedDefault;
