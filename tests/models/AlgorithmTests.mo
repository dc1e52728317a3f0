within;
package AlgorithmTests "Algorithm sections in models (one assigned variable each: rumoca 0.10.2)"
  model Saturation "A limiter written as an algorithm: the relations generate events"
    parameter Real limit = 1 "Saturation limit";
    Real u "Input signal 2 sin(2 pi t)";
    Real y "u limited to [-limit, limit]";
  equation
    u = 2 * sin(2 * 3.141592653589793 * time);
  algorithm
    if u > limit then
      y := limit;
    elseif u < -limit then
      y := -limit;
    else
      y := u;
    end if;
    annotation(Documentation(info = "<html><p>y = max(-1, min(1, 2 sin(2 pi t))).  (rumoca
0.10.2 rejects a relation on y after y := u in the same algorithm.)</p></html>"));
  end Saturation;

  model Feedback "A state's derivative computed by an algorithm that reads the state"
    parameter Real k(unit = "1/s") = 3 "Rate";
    Real x(start = 2, fixed = true) "x = 2 exp(-k t)";
    Real v "Rate of change";
  equation
    der(x) = v;
  algorithm
    v := -k * x;
    annotation(Documentation(info = "<html><p>x = 2 exp(-k t).</p></html>"));
  end Feedback;

  model Chained "Two algorithm sections, the second reading the first"
    Real a "1 + 3 t";
    Real b "a squared, or 0 while a < 1.5";
  algorithm
    a := 1 + 3 * time;
  algorithm
    b := 0;
    if a >= 1.5 then
      b := a ^ 2;
    end if;
    annotation(Documentation(info = "<html><p>b = a^2 once a passes 1.5 (t = 1/6).  (rumoca
0.10.2 rejects an algorithm that reads a variable it assigns before assigning it.)</p></html>"));
  end Chained;

  model Counter "An Integer assigned in an algorithm from a state"
    Real x(start = 0, fixed = true) "Equals time";
    Integer n "Number of thresholds 0.25, 0.5, 0.75 below x";
  equation
    der(x) = 1;
  algorithm
    n := 0;
    if x > 0.25 then
      n := n + 1;
    end if;
    if x > 0.5 then
      n := n + 1;
    end if;
    if x > 0.75 then
      n := n + 1;
    end if;
    annotation(Documentation(info = "<html><p>n = number of thresholds passed.</p></html>"));
  end Counter;
  function sumAndProduct "a + b and a b"
    input Real a "First";
    input Real b "Second";
    output Real s "Sum";
    output Real p "Product";
  algorithm
    s := a + b;
    p := a*b;
    annotation(Documentation(info = "<html><p>Two outputs.</p></html>"));
  end sumAndProduct;

  model CallOfTwoOutputs "A when-statement assigning both outputs of a function call to model variables, as Blocks.Sources.TimeTable's (a, b, nextEventScaled, last) := ..."
    discrete Real s(start = 0, fixed = true) "10 t + 3 at the samples";
    discrete Real p(start = 0, fixed = true) "30 t at the samples";
  algorithm
    when sample(0, 0.25) then
      (s, p) := sumAndProduct(10*time, 3);
    end when;
    annotation(Documentation(info = "<html><p>s = 10 t + 3 and p = 30 t, t = 0.25 floor(t/0.25): the samples of 0.25 s from t = 0 on.</p></html>"));
  end CallOfTwoOutputs;
  model WholeArray "An algorithm assigning a whole Boolean array, and a when-statement on the vector (Blocks.Sources.RadioButtonSource's pre_reset := pre(reset); when pre_reset then ...)"
    Boolean above[2] = {time > 0.3, time > 0.6} "time > 0.3, time > 0.6";
    Boolean seen[2] "above, assigned whole in the algorithm";
    Integer n(start = 0, fixed = true) "Rises of an element of seen";
  algorithm
    seen := above;
    when seen then
      n := pre(n) + 1;
    end when;
    annotation(Documentation(info = "<html><p>n = 0 until 0.3, 1 until 0.6, then 2.</p></html>"));
  end WholeArray;
  annotation(Documentation(info = "<html><p>Test models of algorithm sections.</p></html>"));
end AlgorithmTests;
