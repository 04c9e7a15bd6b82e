within ServoLab.Electrical;
model IdealSwitch "Ideal electrical switch, closed while control is true (parametric form with Ron and Goff)"
  import SI = ServoLab.SIunits;
  extends ServoLab.Electrical.Interfaces.OnePort;
  parameter SI.Resistance Ron(final min=0) = 1e-3 "Closed switch resistance";
  parameter SI.Conductance Goff(final min=0) = 1e-6 "Opened switch conductance";
  ServoLab.Blocks.Interfaces.BooleanInput control "true: switch closed (gate on)";
  Real s(final unit="1") "Auxiliary variable: current if closed, voltage if open (scaled)";
equation
  v = s*(if control then Ron else 1);
  i = s*(if control then 1 else Goff);
  annotation (Documentation(info="<html>
<p>Parametric description of an ideal switch (as in the Modelica Standard Library): on the
curve (v, i) the point is given by the auxiliary <code>s</code>, so the circuit equations
stay linear and regular in both states. Closed: <code>v = Ron*i</code>; open:
<code>i = Goff*v</code>.</p>
<p>Defaults <code>Ron = 1e-3 Ohm</code> (a power MOSFET channel) and <code>Goff = 1e-6 S</code>
(leakage) instead of the MSL's 1e-5 / 1e-5: they change the drive's currents by less than
0.1 %, and the bridge equations are solved as one linear system by LU with partial
pivoting, so the wide ratio of coefficients needs no Newton iteration that could stall.
The resulting fast time constants (L*Goff) are handled by the stiff solver of the plants.</p>
</html>"));
end IdealSwitch;
