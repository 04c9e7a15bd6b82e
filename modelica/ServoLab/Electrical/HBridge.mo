within ServoLab.Electrical;
model HBridge "H-bridge of four ideal switches with anti-parallel free-wheeling diodes (lecture notes Fig. 2.3.7)"
  import SI = ServoLab.SIunits;
  parameter SI.Resistance Ron(final min=0) = 1e-3 "On-resistance of switches and diodes";
  parameter SI.Conductance Goff(final min=0) = 1e-6 "Off-conductance of switches and diodes";
  parameter SI.Voltage Vknee(final min=0) = 0 "Forward voltage of the free-wheeling diodes";
  parameter Boolean freewheeling = true "= false to remove the free-wheeling diodes (inductive kick study)";

  ServoLab.Electrical.Interfaces.PositivePin dc_p "Supply +, to the high switches A and B";
  ServoLab.Electrical.Interfaces.NegativePin dc_n "Supply -, to the low switches C and D";
  ServoLab.Electrical.Interfaces.PositivePin arm_p "Armature terminal at the midpoint of leg A/C";
  ServoLab.Electrical.Interfaces.NegativePin arm_n "Armature terminal at the midpoint of leg B/D";
  ServoLab.Blocks.Interfaces.BooleanInput gA "Gate of high switch A (leg 1)";
  ServoLab.Blocks.Interfaces.BooleanInput gB "Gate of high switch B (leg 2)";
  ServoLab.Blocks.Interfaces.BooleanInput gC "Gate of low switch C (leg 1)";
  ServoLab.Blocks.Interfaces.BooleanInput gD "Gate of low switch D (leg 2)";

  IdealSwitch sA(final Ron=Ron, final Goff=Goff) "High switch, leg 1";
  IdealSwitch sB(final Ron=Ron, final Goff=Goff) "High switch, leg 2";
  IdealSwitch sC(final Ron=Ron, final Goff=Goff) "Low switch, leg 1";
  IdealSwitch sD(final Ron=Ron, final Goff=Goff) "Low switch, leg 2";
  IdealDiode dA(final Ron=if freewheeling then Ron else 1/Goff, final Goff=Goff, final Vknee=Vknee)
    "Free-wheeling diode across A (conducts towards dc_p)";
  IdealDiode dB(final Ron=if freewheeling then Ron else 1/Goff, final Goff=Goff, final Vknee=Vknee)
    "Free-wheeling diode across B (conducts towards dc_p)";
  IdealDiode dC(final Ron=if freewheeling then Ron else 1/Goff, final Goff=Goff, final Vknee=Vknee)
    "Free-wheeling diode across C (conducts from dc_n)";
  IdealDiode dD(final Ron=if freewheeling then Ron else 1/Goff, final Goff=Goff, final Vknee=Vknee)
    "Free-wheeling diode across D (conducts from dc_n)";
equation
  sA.control = gA;
  sB.control = gB;
  sC.control = gC;
  sD.control = gD;
  connect(dc_p, sA.p);
  connect(sA.n, arm_p);
  connect(dc_p, sB.p);
  connect(sB.n, arm_n);
  connect(arm_p, sC.p);
  connect(sC.n, dc_n);
  connect(arm_n, sD.p);
  connect(sD.n, dc_n);
  connect(arm_p, dA.p);
  connect(dA.n, dc_p);
  connect(arm_n, dB.p);
  connect(dB.n, dc_p);
  connect(dc_n, dC.p);
  connect(dC.n, arm_p);
  connect(dc_n, dD.p);
  connect(dD.n, arm_n);
  annotation (Documentation(info="<html>
<p>Leg 1: high switch A from <code>dc_p</code> to <code>arm_p</code>, low switch C from
<code>arm_p</code> to <code>dc_n</code>; leg 2: B and D likewise at <code>arm_n</code>
(lecture notes Fig. 2.3.7). Gates A+D drive the armature forward, B+C reverse; all off
coasts, C+D brakes.</p>
<p>Each switch has an anti-parallel diode, so an inductive armature current always finds
a path back to the supply and the terminal voltage is clamped at <code>Vdc + Vknee</code>
/ <code>-Vknee</code> (notes Fig. 2.3.6). With <code>freewheeling = false</code> the diodes
are replaced by their off-conductance (their on-resistance becomes <code>1/Goff</code>),
and switching off a current gives the inductive voltage spike.</p>
<p>The gates are driven as given: the <code>PWM</code> block guarantees that the two switches
of one leg are never on together; driving them directly, avoiding shoot-through is up to
the user.</p>
</html>"));
end HBridge;
