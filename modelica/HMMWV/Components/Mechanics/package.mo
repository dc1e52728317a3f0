within HMMWV.Components;
package Mechanics "Rotational mechanics: inertia, gears, differential"
  annotation(Documentation(info="<html><p>Rotational elements with speed/torque flanges. Only
<code>Inertia</code> has a state; gears and differential are massless so that they can sit between
two inertias without creating a constraint between states.</p></html>"));
end Mechanics;
