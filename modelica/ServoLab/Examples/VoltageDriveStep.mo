within ServoLab.Examples;
model VoltageDriveStep "VoltageDrive plant with a constant 12 V armature voltage and no external torque"
  import SI = ServoLab.SIunits;
  ServoLab.Plants.VoltageDrive plant(u=12, tau_ext=0) "Joint-drive plant with default parameters";
  output SI.AngularVelocity w_m = plant.w_m "Motor speed";
  output SI.AngularVelocity w_l = plant.w_l "Load (joint) speed";
  output SI.Current i = plant.i "Armature current";
  annotation (
    experiment(StartTime=0, StopTime=0.1, Tolerance=1e-6, Interval=1e-4),
    Documentation(info="<html>
<p>Step response of the default plant: w_m tends to Kt*u/(R*b/r^2 + Kt^2) = 874.3 rad/s
with time constant (Il + r^2*Im)/(b + r^2*Kt^2/R) = 10.7 ms.</p>
</html>"));
end VoltageDriveStep;
