within ServoLab.Drives;
model PWMBridgeFed "Joint drive fed through a switch-level PWM H-bridge with free-wheeling diodes: input duty m, drive-side flange and support"
  import SI = ServoLab.SIunits;
  extends ServoLab.Drives.BaseClasses.PartialGearedMotor;

  parameter SI.Voltage Vdc=12 "DC supply voltage (the motor's nominal voltage)";
  parameter SI.Frequency f_pwm=20e3 "PWM frequency";
  parameter Integer pwm_mode=1 "1: bipolar, 2: unipolar";
  parameter Integer carrier=1 "1: sawtooth, 2: triangle";
  parameter SI.Time t_dead=0 "Dead time per leg";
  parameter SI.Resistance Ron(final min=0) = 1e-3 "On-resistance of the switches and diodes";
  parameter SI.Conductance Goff(final min=0) = 1e-6 "Off-conductance of the switches and diodes";
  parameter SI.Voltage Vknee(final min=0) = 0 "Forward voltage of the free-wheeling diodes";

  input Real m(start=0, unit="1") "Signed duty: mean armature voltage / Vdc, in [-1, 1]";

  output SI.Voltage v_arm = motor.v "Armature terminal voltage";
  output SI.Current i_dc = supply.i_out "Current drawn from the supply";

  ServoLab.Electrical.DCSupply supply(final V=Vdc) "DC supply";
  ServoLab.Electrical.Ground ground "Electrical ground at the supply minus";
  ServoLab.Electrical.PWM pwm(final f_pwm=f_pwm, final pwm_mode=pwm_mode, final carrier=carrier,
    final t_dead=t_dead) "PWM modulator";
  ServoLab.Electrical.HBridge bridge(final Ron=Ron, final Goff=Goff, final Vknee=Vknee) "H-bridge";
equation
  assert(Vdc > 0, "PWMDrive: the supply voltage Vdc must be positive");
  pwm.m = m;
  connect(pwm.gA, bridge.gA);
  connect(pwm.gB, bridge.gB);
  connect(pwm.gC, bridge.gC);
  connect(pwm.gD, bridge.gD);
  connect(supply.p, bridge.dc_p);
  connect(supply.n, bridge.dc_n);
  connect(supply.n, ground.p);
  connect(bridge.arm_p, motor.p);
  connect(bridge.arm_n, motor.n);
  annotation (Documentation(info="<html>
<p>A DC supply <code>Vdc</code>, the <a href=\"modelica://ServoLab.Electrical.PWM\">PWM</a>
modulator and the switch-level <a href=\"modelica://ServoLab.Electrical.HBridge\">HBridge</a>
(lecture notes &sect;2.3, Fig. 2.3.7) drive the geared motor. Input <code>m</code> is the
signed duty, the mean armature voltage over <code>Vdc</code>, sampled at the start of each PWM
period. Additional outputs: <code>v_arm</code>, the armature terminal voltage, and
<code>i_dc</code>, the supply current. The drive of
<a href=\"modelica://ServoLab.Plants.PWMDrive\">Plants.PWMDrive</a> without the load; a model
using it should ask for the exponential solver
(<code>annotation(__servolab(solver=\"exponential\"))</code>), as that plant does. The assertion
message names <code>PWMDrive</code>, the plant the drive was taken from.</p>
</html>"));
end PWMBridgeFed;
