model VectorMatrix "Linear state-space model with array equations: der(x) = A*x + B*u, y = C*x"
  parameter Real A[2, 2] = [0, 1; -4, -0.8] "System matrix (damped oscillator, wn = 2 rad/s, zeta = 0.2)";
  parameter Real B[2] = {0, 4} "Input vector";
  parameter Real C[2, 2] = [1, 0; 0.5, 1] "Output matrix";
  parameter Real x0[2] = {0, 1} "Initial state";
  parameter Real u = 1 "Constant input";
  Real x[2](start = x0, each fixed = true) "State vector";
  output Real y[2] "Output vector y = C*x";
  output Real n2 "Squared norm of the state x*x";
equation
  der(x) = A*x + B*u;
  y = C*x;
  n2 = x*x;
  annotation (
    experiment(StartTime = 0, StopTime = 5, Tolerance = 1e-6),
    Documentation(info = "<html><p>x(t) = expm(A*t)*x0 + inv(A)*(expm(A*t) - I)*B*u, steady state
-inv(A)*B*u = {1, 0}; y = C*x tends to {1, 0.5}, n2 = x*x tends to 1.</p></html>"));
end VectorMatrix;
