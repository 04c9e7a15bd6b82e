within ServoLab.Electrical;
model IdealDiode "Ideal diode with knee voltage (parametric form with Ron, Goff and Vknee)"
  import SI = ServoLab.SIunits;
  extends ServoLab.Electrical.Interfaces.OnePort;
  parameter SI.Resistance Ron(final min=0) = 1e-3 "Forward state-on differential resistance";
  parameter SI.Conductance Goff(final min=0) = 1e-6 "Backward state-off conductance";
  parameter SI.Voltage Vknee(final min=0) = 0 "Forward threshold voltage";
  Boolean off(start=true) "true while the diode blocks";
  Real s(start=0, final unit="1") "Auxiliary variable: current if conducting, voltage if blocking (scaled)";
equation
  off = s < 0;
  v = s*(if off then 1 else Ron) + Vknee;
  i = s*(if off then Goff else 1) + Goff*Vknee;
  annotation (Documentation(info="<html>
<p>Conducts (<code>v = Vknee + Ron*i</code>) when forward biased, blocks
(<code>i = Goff*v</code>) otherwise; the state changes when the auxiliary <code>s</code>
crosses zero, a state event located inside the solver step.</p>
</html>"));
end IdealDiode;
