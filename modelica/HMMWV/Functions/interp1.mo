within HMMWV.Functions;
function interp1 "1-D linear table interpolation with end clamping"
  input Real x "Abscissa";
  input Real xs[:] "Table abscissae, strictly increasing";
  input Real ys[size(xs, 1)] "Table ordinates";
  output Real y "Interpolated value (ys[1] below xs[1], ys[end] above xs[end])";
protected
  Integer k "The highest segment [xs[k], xs[k+1]] with x > xs[k] (1 if there is none)";
algorithm
  k := 1;
  for i in 2:size(xs, 1) - 1 loop
    if x > xs[i] then
      k := i;
    end if;
  end for;
  y := if size(xs, 1) > 1 and x > xs[k]
    then ys[k] + (ys[k + 1] - ys[k])*(min(x, xs[k + 1]) - xs[k])/(xs[k + 1] - xs[k]) else ys[1];
  annotation(Documentation(info="<html>
<p>Piecewise-linear interpolation in the table <code>(xs, ys)</code>; outside the table the end
values are held (clamping). The loop finds the highest segment <code>k</code> with
<code>x &gt; xs[k]</code> (comparisons only), the value is interpolated there once, and
<code>min(x, xs[k+1])</code> clamps the upper end; at or below <code>xs[1]</code> (or for a NaN)
it is <code>ys[1]</code>. (Interpolating in every segment below <code>x</code> cost a third of
the engine FMU's work per step.)</p>
</html>"));
end interp1;
