within ServoLab;
package Examples "Small example models (simulate these)"
  annotation (Documentation(info="<html>
<p>Examples that exercise the components; every example has an
<code>experiment</code> annotation.</p>
</html>"));
end Examples;
