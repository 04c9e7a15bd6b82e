within ServoLab.Rotational;
model Torque "Input signal acting as external torque on a flange, the reaction on the support"
  extends ServoLab.Rotational.Interfaces.PartialElementaryOneFlangeAndSupport;
  ServoLab.Blocks.Interfaces.RealInput tau(unit="N.m") "Accelerating torque acting at flange (= -flange.tau)";
equation
  flange.tau = -tau;
  annotation (Documentation(info="<html>
<p>The input <code>tau</code> accelerates the <code>flange</code> in the positive direction
(<code>flange.tau = -tau</code>, as <code>Modelica.Mechanics.Rotational.Sources.Torque</code>);
the <code>support</code> takes the reaction torque (<code>support.tau = tau</code>). Connect the
support to <a href=\"modelica://ServoLab.Rotational.Fixed\">Fixed</a> for a torque from the
inertial frame, or to the body that exerts it.</p>
</html>"));
end Torque;
