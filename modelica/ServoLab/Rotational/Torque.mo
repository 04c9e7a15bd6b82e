within ServoLab.Rotational;
model Torque "Input signal acting as external torque on a flange"
  ServoLab.Interfaces.RealInput tau(unit="N.m") "Accelerating torque acting at flange (= -flange.tau)";
  ServoLab.Interfaces.Flange_b flange "Flange on which the torque acts";
equation
  flange.tau = -tau;
end Torque;
