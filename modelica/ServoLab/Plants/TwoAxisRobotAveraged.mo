within ServoLab.Plants;
model TwoAxisRobotAveraged "2-link arm with a geared DC motor behind a duty-averaged H-bridge in each joint"
  import SI = ServoLab.SIunits;
  extends ServoLab.Plants.BaseClasses.PartialTwoAxisRobot(
    redeclare ServoLab.Drives.AveragedBridgeFed drive1(final Vdc=Vdc, final f_pwm=f_pwm, final t_dead=t_dead, final Ron=Ron),
    redeclare ServoLab.Drives.AveragedBridgeFed drive2(final Vdc=Vdc, final f_pwm=f_pwm, final t_dead=t_dead, final Ron=Ron));

  parameter SI.Voltage Vdc=12 "DC supply voltage of both bridges";
  parameter SI.Frequency f_pwm=20e3 "PWM frequency (enters the dead-time error only)";
  parameter SI.Time t_dead=0 "Dead time per bridge leg";
  parameter SI.Resistance Ron=1e-3 "On-resistance of the switches";

  input Real duty1(start=0) "Signed duty of bridge 1 in [-1, 1]: mean armature voltage / Vdc";
  input Real duty2(start=0) "Signed duty of bridge 2 in [-1, 1]";
equation
  drive1.m = duty1;
  drive2.m = duty2;
  annotation (
    experiment(StartTime=0, StopTime=2, Tolerance=1e-6, Interval=1e-3),
    __servolab(solver="exponential"),
    Documentation(info="<html>
<p>The two-axis robot with each bridge replaced by its PWM-period average
(<a href=\"modelica://ServoLab.Drives.AveragedBridgeFed\">AveragedBridgeFed</a>), for long runs
and sweeps. Inputs: the duties <code>duty1, duty2</code> (named so because <code>m1, m2</code>
are the link masses in the notation of the notes), endpoint force <code>F_x, F_y</code>.</p>
</html>"));
end TwoAxisRobotAveraged;
