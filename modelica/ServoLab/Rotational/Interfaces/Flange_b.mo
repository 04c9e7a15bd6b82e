within ServoLab.Interfaces;
connector Flange_b "One-dimensional rotational flange of a shaft (non-filled circle icon)"
  import SI = ServoLab.SIunits;
  SI.Angle phi "Absolute rotation angle of the flange";
  flow SI.Torque tau "Cut torque in the flange";
end Flange_b;
