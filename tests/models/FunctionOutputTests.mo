within;
package FunctionOutputTests "Functions with several outputs and with array outputs"
  function polar "Polar coordinates of a point"
    input Real x "Abscissa";
    input Real y "Ordinate";
    output Real r "Distance from the origin";
    output Real phi(unit = "rad") "Angle from the x axis";
  algorithm
    r := sqrt(x ^ 2 + y ^ 2);
    phi := atan2(y, x);
    annotation(Documentation(info = "<html><p>Two outputs.</p></html>"));
  end polar;

  function rotate "A plane vector rotated by an angle"
    input Real v[2] "Vector";
    input Real angle(unit = "rad") "Angle";
    output Real w[2] "Rotated vector";
  algorithm
    w := {cos(angle) * v[1] - sin(angle) * v[2], sin(angle) * v[1] + cos(angle) * v[2]};
    annotation(Documentation(info = "<html><p>An array output.</p></html>"));
  end rotate;

  function radius "The first output of polar, called with a tuple assignment"
    input Real x "Abscissa";
    input Real y "Ordinate";
    output Real r "Distance from the origin";
  protected
    Real phi "Angle, not used";
  algorithm
    (r, phi) := polar(x, y);
    annotation(Documentation(info = "<html><p>(r, phi) := polar(x, y) in a function.</p></html>"));
  end radius;

  function minmax "Smallest and largest of three numbers, and their mean"
    input Real a "First";
    input Real b "Second";
    input Real c "Third";
    output Real low "Smallest";
    output Real high "Largest";
    output Real mean "Mean";
  algorithm
    low := min(min(a, b), c);
    high := max(max(a, b), c);
    mean := (a + b + c) / 3;
    annotation(Documentation(info = "<html><p>Three outputs.</p></html>"));
  end minmax;

  function scaled "A vector and its sum, both scaled"
    input Real x "Scale";
    output Real v[2] "(x, 2 x)";
    output Real s "3 x";
  algorithm
    v := {x, 2 * x};
    s := v[1] + v[2];
    annotation(Documentation(info = "<html><p>An array output first, then a scalar one.</p></html>"));
  end scaled;

  function total "Calls scaled with a tuple assignment into a local array"
    input Real x "Scale";
    output Real y "6 x";
  protected
    Real w[2] "The vector of scaled";
    Real s "Its sum";
  algorithm
    (w, s) := scaled(x);
    y := w[1] + w[2] + s;
    annotation(Documentation(info = "<html><p>(w, s) := scaled(x) in a function, listed by
rumoca after the function that calls it.</p></html>"));
  end total;

  model Polar "(r, phi) = polar(...) of a point on the unit circle"
    Real r "Equals 1";
    Real phi(unit = "rad") "Equals t";
    Real r2 "Distance of (3, 4 t), through radius()";
  equation
    (r, phi) = polar(cos(time), sin(time));
    r2 = radius(3, 4 * time);
    annotation(Documentation(info = "<html><p>r = 1, phi = t, r2 = sqrt(9 + 16 t^2).</p></html>"));
  end Polar;

  model ArrayOutput "w = rotate(v, t): circular motion from a function with an array output"
    Real w[2] "(cos t, sin t)";
    Real x(start = 0, fixed = true) "Integral of w[2]: 1 - cos t";
  equation
    w = rotate({1, 0}, time);
    der(x) = w[2];
    annotation(Documentation(info = "<html><p>Closed forms.</p></html>"));
  end ArrayOutput;

  model ArrayThenScalar "(v, s) = scaled(t): an array output before a scalar one"
    Real v[2] "(t, 2 t)";
    Real s "3 t";
    Real y "6 t, through total()";
  equation
    (v, s) = scaled(time);
    y = total(time);
    annotation(Documentation(info = "<html><p>Closed forms.</p></html>"));
  end ArrayThenScalar;

  model SkippedOutputs "Outputs left out at the end of a tuple; outputs in an algebraic loop"
    Real low "min(t, 1 - t, 0.3)";
    Real high "max(t, 1 - t, 0.3)";
    Real r1 "1 + t, the first output of polar(1 + t, 0) alone";
    Real s(start = 0.5) "The mean of (s, 2 t, 1): t + 1/2";
    Real s_low "min(s, 2 t, 1)";
    Real s_high "max(s, 2 t, 1)";
  equation
    (low, high, ) = minmax(time, 1 - time, 0.3);
    (r1, ) = polar(1 + time, 0);
    (s_low, s_high, s) = minmax(s, 2 * time, 1);
    annotation(Documentation(info = "<html><p>s = mean(s, 2 t, 1) is an implicit equation
(Newton): s = t + 1/2.  (rumoca 0.10.2 fails on a tuple whose first element is left out,
(, b) = f(x), and wants a slot for every output: (a, b, ) = f(x) for three.)</p></html>"));
  end SkippedOutputs;
  function filled "fill, zeros and ones assigned to whole vectors in a function"
    input Real x "The fill value";
    input Integer n "The vectors' size";
    output Real y[n] "x + 1 first, then x";
    output Real s "The sum of y and of the zeros and ones: n x + 1 + n";
  protected
    Real z[n] "zeros(n)";
    Real o[n] "ones(n)";
  algorithm
    y := fill(x, n);
    y[1] := y[1] + 1;
    z := zeros(n);
    o := ones(n);
    s := 0;
    for i in 1:n loop
      s := s + y[i] + z[i] + o[i];
    end for;
    annotation(Documentation(info = "<html><p>Each whole-vector assignment is a loop over its
elements.</p></html>"));
  end filled;

  function misfilled "fill() of three elements assigned to a vector of two"
    input Real x "The fill value";
    input Integer n "The fill's size";
    output Real y[2] "The sizes differ where n is not 2";
  algorithm
    y := fill(x, n);
    annotation(Documentation(info = "<html><p>Called with n = 3: not a valid model.</p></html>"));
  end misfilled;

  function sliced "Slices of a vector assigned in a function"
    input Real x "A number";
    input Integer n(min = 4) "The vector's size";
    output Real y[n] "(x, 2 x, -x, -2 x, 10, 10, ...)";
  protected
    Real pair[2] "(x, 2 x)";
  algorithm
    y := fill(10, n);
    pair := {x, 2 * x};
    y[1:2] := pair;
    y[3:4] := {-pair[1], -pair[2]};
    annotation(Documentation(info = "<html><p>A slice from a whole vector and from an array
constructor.</p></html>"));
  end sliced;

  model Sliced "y = sliced(t, 5): slices assigned in a function"
    Real y[5] "(t, 2 t, -t, -2 t, 10)";
  equation
    y = sliced(time, 5);
    annotation(Documentation(info = "<html><p>Closed forms.</p></html>"));
  end Sliced;

  model Filled "(y, s) = filled(t, 3): fill, zeros and ones in a function"
    Real y[3] "(t + 1, t, t)";
    Real s "3 t + 4";
  equation
    (y, s) = filled(time, 3);
    annotation(Documentation(info = "<html><p>Closed forms.</p></html>"));
  end Filled;

  model Misfilled "A fill() whose size differs from the vector it is assigned to"
    parameter Integer n = 3 "The fill's size";
    Real y[2] "misfilled(t, n)";
  equation
    y = misfilled(time, n);
    annotation(Documentation(info = "<html><p>Refused at translation (rumoca proves the sizes
of every specialisation of the function).</p></html>"));
  end Misfilled;
  annotation(Documentation(info = "<html><p>Test models of functions with several outputs.</p></html>"));
end FunctionOutputTests;
