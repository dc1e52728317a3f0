within HMMWV.Functions;
function interp1 "1-D linear table interpolation with end clamping"
  input Real x "Abscissa";
  input Real xs[:] "Table abscissae, strictly increasing";
  input Real ys[size(xs, 1)] "Table ordinates";
  output Real y "Interpolated value (ys[1] below xs[1], ys[end] above xs[end])";
algorithm
  y := ys[1];
  for i in 1:size(xs, 1) - 1 loop
    if x > xs[i] then
      y := ys[i] + (ys[i + 1] - ys[i])*(min(x, xs[i + 1]) - xs[i])/(xs[i + 1] - xs[i]);
    end if;
  end for;
  annotation(Documentation(info="<html>
<p>Piecewise-linear interpolation in the table <code>(xs, ys)</code>; outside the table the end
values are held (clamping). The loop walks all segments, the last segment with
<code>x &gt; xs[i]</code> wins, and <code>min(x, xs[i+1])</code> clamps the upper end, so no
<code>while</code> loop and no early exit are needed.</p>
</html>"));
end interp1;
