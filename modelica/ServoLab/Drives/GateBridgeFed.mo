within ServoLab.Drives;
model GateBridgeFed "Joint drive behind an H-bridge with direct gate control (forward, reverse, coast, brake): drive-side flange and support"
  import SI = ServoLab.SIunits;
  extends ServoLab.Drives.BaseClasses.PartialGearedMotor;

  parameter SI.Voltage Vdc=12 "DC supply voltage";
  parameter SI.Resistance Ron(final min=0) = 1e-3 "On-resistance of the switches and diodes";
  parameter SI.Conductance Goff(final min=0) = 1e-6 "Off-conductance of the switches and diodes";
  parameter SI.Voltage Vknee(final min=0) = 0.7 "Forward voltage of the free-wheeling diodes";
  parameter Boolean freewheeling=true "= false removes the free-wheeling diodes";

  input Integer gates(start=0) "Gate pattern: 1 forward (A+D), 2 reverse (B+C), 3 coast (all off), 4 brake (C+D), other: all off";

  output SI.Voltage v_arm = motor.v "Armature terminal voltage";
  output SI.Current i_dc = supply.i_out "Current drawn from the supply";
  output SI.Voltage v_A = bridge.sA.v "Voltage across switch A";

  ServoLab.Electrical.DCSupply supply(final V=Vdc) "DC supply";
  ServoLab.Electrical.Ground ground "Electrical ground at the supply minus";
  ServoLab.Electrical.HBridge bridge(final Ron=Ron, final Goff=Goff, final Vknee=Vknee,
    final freewheeling=freewheeling) "H-bridge";
equation
  assert(Vdc > 0, "GateDrive: the supply voltage Vdc must be positive");
  bridge.gA = gates == 1;
  bridge.gB = gates == 2;
  bridge.gC = gates == 2 or gates == 4;
  bridge.gD = gates == 1 or gates == 4;
  connect(supply.p, bridge.dc_p);
  connect(supply.n, bridge.dc_n);
  connect(supply.n, ground.p);
  connect(bridge.arm_p, motor.p);
  connect(bridge.arm_n, motor.n);
  annotation (Documentation(info="<html>
<p>The four operating modes of the H-bridge (lecture notes Fig. 2.3.7) selected by the input
<code>gates</code>: forward (A, D on), reverse (B, C on), coast (all off: the current decays
through the diodes, then the motor spins freely) and brake (C, D on: the armature is
short-circuited). With <code>freewheeling = false</code>, switching off a current shows the
inductive kick (Fig. 2.3.6). The drive of
<a href=\"modelica://ServoLab.Plants.GateDrive\">Plants.GateDrive</a> without the load; use the
exponential solver for models built on it. The assertion message names <code>GateDrive</code>,
the plant the drive was taken from.</p>
</html>"));
end GateBridgeFed;
