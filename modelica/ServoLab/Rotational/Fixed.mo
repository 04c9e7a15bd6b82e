within ServoLab.Rotational;
model Fixed "Flange fixed in housing at a given angle"
  import SI = ServoLab.SIunits;
  parameter SI.Angle phi0=0 "Fixed offset angle of housing";
  ServoLab.Rotational.Interfaces.Flange_b flange "Flange fixed in housing at a given angle";
equation
  flange.phi = phi0;
  annotation (Documentation(info="<html>
<p>The flange is fixed at the angle <code>phi0</code> in the inertial frame: the housing or robot base. Connect supports of motors, gears and torque sources to it when they are fixed.</p>
</html>"));
end Fixed;
