within ServoLab.Drives;
model VoltageFed "Joint drive fed with the armature voltage: geared DC motor with input u, drive-side flange and support"
  import SI = ServoLab.SIunits;
  extends ServoLab.Drives.BaseClasses.PartialGearedMotor;

  input SI.Voltage u(start=0) "Armature voltage";

  ServoLab.Electrical.SignalVoltage source "Armature voltage source";
  ServoLab.Electrical.Ground ground "Electrical ground";
equation
  source.v = u;
  connect(source.p, motor.p);
  connect(motor.n, source.n);
  connect(source.n, ground.p);
  annotation (Documentation(info="<html>
<p>The armature voltage <code>u</code> is applied directly to the motor (an ideal amplifier):
the drive of <a href=\"modelica://ServoLab.Plants.VoltageDrive\">Plants.VoltageDrive</a>
without the load. See
<a href=\"modelica://ServoLab.Drives.BaseClasses.PartialGearedMotor\">PartialGearedMotor</a>
for the flanges, parameters and outputs.</p>
</html>"));
end VoltageFed;
