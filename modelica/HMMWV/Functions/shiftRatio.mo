within HMMWV.Functions;
function shiftRatio "Ratio during a gear shift: smooth C1 ramp from the old to the new ratio"
  input Real r_from(unit="1") "Ratio at the start of the shift";
  input Real r_to(unit="1") "Ratio of the new gear";
  input Real t(unit="s") "Time since the start of the shift";
  input Real T(unit="s") "Shift duration (> 0)";
  output Real r(unit="1") "Ratio";
protected
  Real x "Normalised shift progress 0..1";
algorithm
  x := min(max(t/T, 0), 1);
  r := r_from + (r_to - r_from)*x*x*(3 - 2*x);
  annotation(Documentation(info="<html>
<p>The transmission ratio moves from <code>r_from</code> to <code>r_to</code> along the cubic
<code>3x<sup>2</sup> - 2x<sup>3</sup></code>, <code>x = t/T</code> clamped to [0, 1]. The ratio
is continuous and has a continuous derivative at both ends of the shift, so no event is needed
when a shift ends. This is a kinematic stand-in for the overlapping clutch-to-clutch shift that
the paper does not describe. The vehicle's response to a shift follows from the ratio change
acting through the torque converter and the engine inertia; it is not scripted.</p>
</html>"));
end shiftRatio;
