within HMMWV.Functions;
function wheelSlip "Longitudinal wheel slip, eq. (6), regularised at standstill"
  input Real v(unit="m/s") "Vehicle (hub) speed";
  input Real vw(unit="m/s") "Wheel circumferential speed w*R";
  input Real v_eps(unit="m/s") "Regularisation speed (> 0)";
  output Real lambda(unit="1") "Slip (negative while driving, positive while braking)";
algorithm
  lambda := (v - vw)/max(max(abs(v), abs(vw)), v_eps);
  annotation(Documentation(info="<html>
<p>Eq. (6) <code>lambda = (V - w R)/max(V, w R)</code> with the denominator replaced by
<code>max(|V|, |w R|, v_eps)</code>: identical to (6) for forward motion above <code>v_eps</code>,
finite at standstill (where slip goes to zero with both speeds) and valid for reverse motion.
The result lies in [-2, 2] and in [-1, 1] whenever V and w R have the same sign.</p>
</html>"));
end wheelSlip;
