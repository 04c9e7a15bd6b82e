within ServoLab.Rotational;
model Fixed "Flange fixed in housing at a given angle"
  import SI = ServoLab.SIunits;
  parameter SI.Angle phi0=0 "Fixed offset angle of housing";
  ServoLab.Interfaces.Flange_b flange "Flange fixed in housing at a given angle";
equation
  flange.phi = phi0;
end Fixed;
