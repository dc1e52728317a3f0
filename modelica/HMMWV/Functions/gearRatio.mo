within HMMWV.Functions;
function gearRatio "Ratio of gear g from the ratio table (clamped to the valid gears)"
  input Integer g "Gear number";
  input Real ratios[:](each unit="1") "Gear ratios, first gear first";
  output Real r(unit="1") "Ratio of gear g";
algorithm
  r := ratios[1];
  for i in 2:size(ratios, 1) loop
    if g >= i then
      r := ratios[i];
    end if;
  end for;
  annotation(Documentation(info="<html>
<p>Selects <code>ratios[g]</code> with a loop instead of a variable subscript, so the exporter needs
no variable array indexing. Gears below 1 give the first ratio, above <code>size(ratios,1)</code>
the last.</p>
</html>"));
end gearRatio;
