model DiodeResistor "Exponential diode in series with a resistor, fed by a ramp voltage: nonlinear algebraic loop, no states"
  parameter Real Is(unit = "A") = 1e-12 "Diode saturation current";
  parameter Real Vt(unit = "V") = 0.025 "Thermal voltage";
  parameter Real R(unit = "Ohm") = 100 "Series resistance";
  parameter Real V1(unit = "V") = -2 "Source voltage at t = 0";
  parameter Real V2(unit = "V") = 2 "Source voltage at t = 1";
  Real vs(unit = "V") "Source voltage, ramp V1 + (V2 - V1)*time";
  Real vd(unit = "V", start = 0.6) "Diode voltage";
  Real vr(unit = "V") "Resistor voltage";
  output Real i(unit = "A", start = 0) "Loop current: Vt/R*W(Is*R/Vt*exp((vs + Is*R)/Vt)) - Is (W = Lambert W)";
  output Real v_d(unit = "V") "Diode voltage: vs - R*i";
equation
  vs = V1 + (V2 - V1)*time;
  vs = vd + vr;
  vr = R*i;
  i = Is*(exp(vd/Vt) - 1);
  v_d = vd;
  annotation (
    experiment(StartTime = 0, StopTime = 1, Tolerance = 1e-6),
    Documentation(info = "<html><p>Closed form with the Lambert W function:
i = Vt/R*W(Is*R/Vt*exp((vs + Is*R)/Vt)) - Is, vd = vs - R*i.
Defaults at t = 1 (vs = 2 V): i = 1.4156638e-2 A, vd = 0.58433624 V;
at t = 0 (vs = -2 V): i = -Is*(1 - exp(-80)) = -1e-12 A.</p></html>"));
end DiodeResistor;
