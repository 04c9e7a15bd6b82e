within ServoLab.Examples;
model PWMDriveStep "PWMDrive plant at half duty with 1 us dead time: the switched counterpart of VoltageDriveStep"
  import SI = ServoLab.SIunits;
  ServoLab.Plants.PWMDrive plant(m=0.5, tau_ext=0, t_dead=1e-6) "Switch-level drive at 20 kHz, bipolar";
  output SI.AngularVelocity w_m = plant.w_m "Motor speed";
  output SI.Current i = plant.i "Armature current (with the PWM ripple)";
  output SI.Voltage v_arm = plant.v_arm "Armature terminal voltage (+-Vdc while switching)";
  annotation (
    experiment(StartTime=0, StopTime=0.02, Tolerance=1e-6),
    __servolab(solver="exponential"),
    Documentation(info="<html>
<p>Half duty on a 12 V supply gives a mean armature voltage of about 6 V (slightly less:
the 1 us dead time costs 2*t_dead*f_pwm*Vdc = 0.48 V against the current); the speed rises
towards that of <code>VoltageDriveStep</code> at 6 V while the current ripples at 20 kHz.</p>
</html>"));
end PWMDriveStep;
