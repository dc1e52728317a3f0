within HMMWV;
package Functions "Functions (each returns one scalar; all arguments are passed positionally)"
  annotation(Documentation(info="<html>
<p>Pure functions used by the components. They follow the exporter's rules: one scalar output,
algorithm sections with assignments, <code>if</code> and <code>for</code> only, array inputs allowed,
no default or named arguments. Relations inside functions create no events.</p>
</html>"));
end Functions;
