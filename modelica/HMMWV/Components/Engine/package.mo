within HMMWV.Components;
package Engine "Diesel engine and torque converter"
  annotation(Documentation(info="<html><p>Engine torque map with throttle lag and idle governor
(Table 2, eq. (10)), fuel-rate map, and the torque converter (eqs. (13)-(15)). The engine is a
massless torque producer: the crankshaft and pump inertias are one lumped
<code>Mechanics.Inertia</code> (eq. (12)) placed between engine and converter.</p></html>"));
end Engine;
