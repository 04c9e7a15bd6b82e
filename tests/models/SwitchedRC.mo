model SwitchedRC "RC low-pass whose source switches from 0 to U at t_on (time event inside the first 0.1 s step)"
  parameter Real U(unit = "V") = 5 "Source voltage after switching";
  parameter Real t_on(unit = "s") = 0.05 "Switching time";
  parameter Real R(unit = "Ohm") = 1000 "Resistance";
  parameter Real C(unit = "F") = 2e-5 "Capacitance (R*C = 0.02 s)";
  Real u(unit = "V") "Source voltage";
  Real vc(unit = "V", start = 0, fixed = true) "Capacitor voltage (state)";
  output Real v(unit = "V") "Capacitor voltage: 0 for t < t_on, U*(1 - exp(-(t - t_on)/(R*C))) after";
  output Real i(unit = "A") "Capacitor current: (u - vc)/R";
equation
  u = if time >= t_on then U else 0;
  i = (u - vc)/R;
  C*der(vc) = i;
  v = vc;
  annotation (
    experiment(StartTime = 0, StopTime = 0.2, Tolerance = 1e-6),
    Documentation(info = "<html><p>v(t) = 0 for t &lt; 0.05; v(t) = 5*(1 - exp(-(t - 0.05)/0.02))
for t &ge; 0.05; i jumps from 0 to 5 mA at t = 0.05. v(0.1) = 4.5895753, v(0.2) = 4.9972346.</p></html>"));
end SwitchedRC;
