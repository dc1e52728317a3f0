within;
package ForLoopTests "for-equations, among them the pattern rumoca 0.10.2 expands wrongly"
  model DecayChain "der(x[i]) = -i x[i] in a for-equation (rumoca: only 2 iterations kept)"
    parameter Integer n = 5 "Number of states";
    Real x[n](each start = 1, each fixed = true) "x[i] = exp(-i t)";
  equation
    for i in 1:n loop
      der(x[i]) = -i * x[i];
    end for;
    annotation(Documentation(info = "<html><p>rumoca 0.10.2 flattens this loop into der(x[1]) =
-x[1], der(x[2]) = -2 x[2] and der(x[i]) = 0.0 for the others; the exporter expands the loop body
itself.</p></html>"));
  end DecayChain;

  model Cascade "A chain of first-order lags starting at i = 2, with a step of the range"
    parameter Integer n = 5 "Number of stages";
    Real x[n](start = {1, 0, 0, 0, 0}, each fixed = true) "Stage contents";
  equation
    der(x[1]) = -x[1];
    for i in 2:n loop
      der(x[i]) = x[i - 1] - x[i];
    end for;
    annotation(Documentation(info = "<html><p>x[i] = t^(i-1) exp(-t)/(i-1)! (Erlang).</p></html>"));
  end Cascade;

  model SteppedRange "for i in 1:2:n and 2:2:n"
    parameter Integer n = 6 "Number of states";
    Real x[n](each start = 1, each fixed = true) "Odd ones decay, even ones grow linearly";
  equation
    for i in 1:2:n loop
      der(x[i]) = -i * x[i];
    end for;
    for i in 2:2:n loop
      der(x[i]) = 0.5 * i;
    end for;
    annotation(Documentation(info = "<html><p>x[i] = exp(-i t) for odd i, 1 + i t/2 for even
i.</p></html>"));
  end SteppedRange;

  model NestedLoops "Two nested for-equations over a matrix of states"
    Real x[3, 2](each start = 1, each fixed = true) "x[i,j] = exp(-(i + j) t)";
  equation
    for i in 1:3 loop
      for j in 1:2 loop
        der(x[i, j]) = -(i + j) * x[i, j];
      end for;
    end for;
    annotation(Documentation(info = "<html><p>Closed form per element.</p></html>"));
  end NestedLoops;

  model LoopWithAlgebraic "Two equations per iteration, one of them algebraic"
    parameter Integer n = 4 "Number of states";
    Real x[n](each start = 1, each fixed = true) "x[i] = exp(-i t)";
    Real y[n] "-i x[i]";
  equation
    for i in 1:n loop
      der(x[i]) = y[i];
      y[i] = -i * x[i];
    end for;
    annotation(Documentation(info = "<html><p>Closed form per element.</p></html>"));
  end LoopWithAlgebraic;

  model NeighbourChain "Each element relaxes towards its right neighbour, the last towards 0"
    parameter Integer n = 3;
    Real T[n](each start = 1, each fixed = true);
  equation
    for i in 1:n loop
      der(T[i]) = (if i == n then 0 else T[i + 1]) - T[i];
    end for;
    annotation(Documentation(info = "<html><p>T[n - k] = exp(-t) (1 + t + ... + t^k/k!).</p></html>"));
  end NeighbourChain;
  function firstTrueIndex
    "Modelica.Math.BooleanVectors.firstTrueIndex without its return: counted down, the last true element assigned is the first"
    input Boolean b[:] "Boolean vector";
    output Integer index "Index of its first true element, 0 if none";
  algorithm
    index := 0;
    for i in size(b, 1):-1:1 loop
      if b[i] then
        index := i;
      end if;
    end for;
  end firstTrueIndex;

  function rangeSum "The sum of the elements of from:step:to"
    input Integer from "First element";
    input Integer step "Step, of either sign";
    input Integer to "Bound";
    output Integer total "Sum of the range's elements";
  algorithm
    total := 0;
    for i in from:step:to loop
      total := total + i;
    end for;
  end rangeSum;

  model CountedDown "for-statements whose range counts down, by a step known at translation or only at run time"
    parameter Integer s = -1 "A step of run time";
    Integer first "0, 2 from t = 0.2, 1 from t = 0.5";
    Integer down "5 + 3 + 1";
    Integer up "1 + 4 + 7";
    Integer byParameter "3 + 2 + 1";
    Real x(start = 0, fixed = true) "Integral of first";
  equation
    first = firstTrueIndex({time > 0.5, time > 0.2, time > 0.8});
    down = rangeSum(5, -2, 1);
    up = rangeSum(1, 3, 7);
    byParameter = rangeSum(3, s, 1);
    der(x) = first;
    annotation(Documentation(info = "<html><p>first = 0 until t = 0.2, 2 until t = 0.5, then 1; x its integral; down = 9, up = 12, byParameter = 6.</p></html>"));
  end CountedDown;
  annotation(Documentation(info = "<html><p>Test models of for-equations and for-statements.</p></html>"));
end ForLoopTests;
