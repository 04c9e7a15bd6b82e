within ServoLab.Drives;
model AveragedBridgeFed "Joint drive fed through a duty-averaged H-bridge: geared DC motor with input duty m, drive-side flange and support"
  import SI = ServoLab.SIunits;
  extends ServoLab.Drives.BaseClasses.PartialGearedMotor;

  parameter SI.Voltage Vdc=12 "DC supply voltage";
  parameter SI.Frequency f_pwm=20e3 "PWM frequency (enters the dead-time error only)";
  parameter Integer pwm_mode=1 "1: bipolar, 2: unipolar (no effect on the average)";
  parameter Integer carrier=1 "1: sawtooth, 2: triangle (no effect on the average)";
  parameter SI.Time t_dead=0 "Dead time per leg";
  parameter SI.Resistance Ron(final min=0) = 1e-3 "On-resistance of the switches (two in series with the armature)";
  parameter SI.Conductance Goff(final min=0) = 1e-6 "Off-conductance (no effect on the average)";
  parameter SI.Voltage Vknee(final min=0) = 0 "Forward voltage of the free-wheeling diodes (no effect on the average)";
  parameter SI.Current i_smooth=1e-3 "Current below which the dead-time error fades out linearly (avoids chattering at i = 0)";

  input Real m(start=0, unit="1") "Signed duty: mean armature voltage / Vdc, in [-1, 1]";

  output SI.Voltage v_arm = motor.v "Armature terminal voltage (period average)";
  output SI.Current i_dc = v_mean*i/Vdc "Supply current (period average, lossless bridge)";

  SI.Voltage v_mean "Mean bridge output voltage over a PWM period";
  ServoLab.Electrical.SignalVoltage source "Averaged bridge output";
  ServoLab.Electrical.Resistor switches(final R=2*Ron) "The two conducting switches";
  ServoLab.Electrical.Ground ground "Electrical ground";
protected
  Real m_clamped = min(1, max(-1, m)) "Duty clamped to [-1, 1]";
equation
  assert(Vdc > 0, "AveragedDrive: the supply voltage Vdc must be positive");
  assert(f_pwm > 0, "AveragedDrive: f_pwm must be positive");
  assert(t_dead >= 0 and t_dead < 0.5/f_pwm, "AveragedDrive: t_dead must be in [0, half a PWM period)");
  assert(m >= -1 and m <= 1, "AveragedDrive: duty m outside [-1, 1] is clamped", AssertionLevel.warning);
  // dead time: each leg has two dead bands per period in which the diodes set the leg
  // voltage against the current; their mean error is 2*t_dead*f_pwm*Vdc (opposing i)
  v_mean = m_clamped*Vdc - 2*t_dead*f_pwm*Vdc*max(-1, min(1, i/i_smooth));
  source.v = v_mean;
  connect(source.p, switches.p);
  connect(switches.n, motor.p);
  connect(motor.n, source.n);
  connect(source.n, ground.p);
  annotation (Documentation(info="<html>
<p>The switching H-bridge of
<a href=\"modelica://ServoLab.Drives.PWMBridgeFed\">PWMBridgeFed</a> replaced by its average
over a PWM period: mean voltage <code>m*Vdc</code>, less the dead-time error
<code>2*t_dead*f_pwm*Vdc</code> opposing the current, behind the resistance of the two
conducting switches. Same inputs, outputs and parameters as <code>PWMBridgeFed</code>, no
switching events: the drive of
<a href=\"modelica://ServoLab.Plants.AveragedDrive\">Plants.AveragedDrive</a> without the load.
The assertion messages name <code>AveragedDrive</code>, the plant the drive was taken from.</p>
</html>"));
end AveragedBridgeFed;
