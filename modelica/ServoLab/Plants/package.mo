within ServoLab;
package Plants "Complete joint-drive plants with a fixed public interface, exported as FMUs"
  annotation (Documentation(info="<html>
<p>Each plant has top-level <code>input</code> and <code>output</code> variables and
top-level parameters only; the names of these are the public FMU interface and must not
change without a version bump.</p>
</html>"));
end Plants;
