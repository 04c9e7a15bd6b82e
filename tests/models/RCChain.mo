model RCChain "Chain of n RC sections driven by a step: a linear model with n states"
  constant Integer n = 2000 "Number of sections";
  parameter Real R = 1 "Resistance of each section";
  parameter Real C = 1e-3 "Capacitance of each section";
  parameter Real u = 1 "Source voltage";
  Real v[n](each start = 0, each fixed = true) "Capacitor voltages";
equation
  C*der(v[1]) = (u - v[1])/R - (v[1] - v[2])/R;
  for i in 2:n-1 loop
    C*der(v[i]) = (v[i-1] - v[i])/R - (v[i] - v[i+1])/R;
  end for;
  C*der(v[2000]) = (v[1999] - v[2000])/R;
end RCChain;
