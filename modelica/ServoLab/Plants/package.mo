within ServoLab;
package Plants "Complete joint-drive plants with a fixed public interface, exported as FMUs"
  annotation (Documentation(info="<html>
<p>Each plant has top-level <code>input</code> and <code>output</code> variables and
top-level parameters only; the names of these are the public FMU interface and must not
change without a version bump.</p>
<p>Each joint-drive plant is a drive of <a href=\"modelica://ServoLab.Drives\">Drives</a>
(motor, gear, power stage) with the load of
<a href=\"modelica://ServoLab.Plants.BaseClasses.PartialJointDrive\">BaseClasses.PartialJointDrive</a>
(load inertia, bearing damping, external torque) on a fixed base.</p>
</html>"));
end Plants;
