within ServoLab.Plants;
model TwoAxisRobotPWM "2-link arm with a geared DC motor behind a switch-level PWM H-bridge in each joint"
  import SI = ServoLab.SIunits;
  extends ServoLab.Plants.BaseClasses.PartialTwoAxisRobot(
    redeclare ServoLab.Drives.PWMBridgeFed drive1(final Vdc=Vdc, final f_pwm=f_pwm, final pwm_mode=pwm_mode,
      final carrier=carrier, final t_dead=t_dead, final Ron=Ron, final Goff=Goff, final Vknee=Vknee),
    redeclare ServoLab.Drives.PWMBridgeFed drive2(final Vdc=Vdc, final f_pwm=f_pwm, final pwm_mode=pwm_mode,
      final carrier=carrier, final t_dead=t_dead, final Ron=Ron, final Goff=Goff, final Vknee=Vknee));

  parameter SI.Voltage Vdc=12 "DC supply voltage of both bridges";
  parameter SI.Frequency f_pwm=20e3 "PWM frequency of both bridges";
  parameter Integer pwm_mode=1 "1: bipolar, 2: unipolar";
  parameter Integer carrier=1 "1: sawtooth, 2: triangle (centre-aligned)";
  parameter SI.Time t_dead=0 "Dead time per bridge leg";
  parameter SI.Resistance Ron=1e-3 "On-resistance of the switches and diodes";
  parameter SI.Conductance Goff=1e-6 "Off-conductance of the switches and diodes";
  parameter SI.Voltage Vknee=0 "Forward voltage of the free-wheeling diodes";

  input Real duty1(start=0) "Signed duty of bridge 1 in [-1, 1], sampled at the start of each PWM period";
  input Real duty2(start=0) "Signed duty of bridge 2 in [-1, 1]";
equation
  drive1.m = duty1;
  drive2.m = duty2;
  annotation (
    experiment(StartTime=0, StopTime=0.1, Tolerance=1e-6, Interval=1e-4),
    __servolab(solver="exponential"),
    Documentation(info="<html>
<p>The two-axis robot with switch-level H-bridges, free-wheeling diodes and PWM
(<a href=\"modelica://ServoLab.Drives.PWMBridgeFed\">PWMBridgeFed</a>, as
<a href=\"modelica://ServoLab.Plants.PWMDrive\">PWMDrive</a>): every gate edge is a time event,
every diode turn-on/off a state event. Inputs: the duties <code>duty1, duty2</code>, endpoint
force <code>F_x, F_y</code>.</p>
</html>"));
end TwoAxisRobotPWM;
