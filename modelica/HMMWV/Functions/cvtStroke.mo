within HMMWV.Functions;
function cvtStroke "CVT stroke s in [0, 1] giving ratio r = R_driven/R_driver (linear radii map)"
  input Real r(unit="1") "Wanted ratio R_driven/R_driver";
  input Real R_driver_min(unit="m") "Smallest driver radius (at s = 1)";
  input Real R_driver_max(unit="m") "Largest driver radius (at s = 0)";
  input Real R_driven_min(unit="m") "Smallest driven radius (at s = 0)";
  input Real R_driven_max(unit="m") "Largest driven radius (at s = 1)";
  output Real s(unit="1") "Stroke, clamped to [0, 1]";
algorithm
  s := (R_driver_max*r - R_driven_min)/((R_driven_max - R_driven_min) + (R_driver_max - R_driver_min)*r);
  s := min(max(s, 0), 1);
  annotation(Documentation(info="<html>
<p>Default map from ratio to pulley radii (Figure 12 is not in the text): one stroke
<code>s</code> moves both radii linearly, <code>R_driver = R_driver_max - (R_driver_max - R_driver_min) s</code>,
<code>R_driven = R_driven_min + (R_driven_max - R_driven_min) s</code>. Solving
<code>r = R_driven/R_driver</code> for <code>s</code> gives, with the paper's radii 25-72 mm and 44-77.5 mm,
<code>s = (72 r - 44)/(33.5 + 47 r)</code>; <code>s = 0</code> is ratio 0.611, <code>s = 1</code> ratio 3.10.</p>
</html>"));
end cvtStroke;
