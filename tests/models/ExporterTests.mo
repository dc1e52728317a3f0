within;
package ExporterTests "Small models with closed-form solutions, for testing the exporter"
  connector VelocityFlange "Translational flange: velocity and force"
    Real v(unit = "m/s") "Absolute velocity";
    flow Real f(unit = "N") "Force into the component";
    annotation(Documentation(info = "<html><p>Acausal connector with velocity as potential: an
    index-1 formulation (compliant elements own their elongation as state).</p></html>"));
  end VelocityFlange;

  model Ground "Flange at rest"
    VelocityFlange flange;
  equation
    flange.v = 0;
    annotation(Documentation(info = "<html><p>Zero velocity.</p></html>"));
  end Ground;

  model Mass "Sliding mass"
    parameter Real m(unit = "kg") = 1 "Mass";
    VelocityFlange flange;
    Real s(unit = "m", start = 1, fixed = true) "Position";
    Real v(unit = "m/s", start = 0, fixed = true) "Velocity";
  equation
    flange.v = v;
    der(s) = v;
    m * der(v) = flange.f;
    annotation(Documentation(info = "<html><p>Point mass with one flange.</p></html>"));
  end Mass;

  partial model Compliant "Two flanges with a force between them"
    VelocityFlange flange_a;
    VelocityFlange flange_b;
    Real v_rel(unit = "m/s") "Elongation rate";
    Real f(unit = "N") "Force on flange_b";
  equation
    v_rel = flange_b.v - flange_a.v;
    flange_b.f = f;
    flange_a.f = -f;
    annotation(Documentation(info = "<html><p>Base class of spring and damper.</p></html>"));
  end Compliant;

  model Spring "Linear spring; its elongation is its state"
    extends Compliant;
    parameter Real c(unit = "N/m") = 4 "Stiffness";
    parameter Real s_rel0(unit = "m") = 1 "Initial elongation";
    Real s_rel(unit = "m", start = s_rel0, fixed = true) "Elongation";
  equation
    der(s_rel) = v_rel;
    f = c * s_rel;
    annotation(Documentation(info = "<html><p>f = c s_rel, pulling flange_b back (sign convention of Modelica.Mechanics.Translational).</p></html>"));
  end Spring;

  model Damper "Linear damper"
    extends Compliant;
    parameter Real d(unit = "N.s/m") = 0.4 "Damping";
  equation
    f = d * v_rel;
    annotation(Documentation(info = "<html><p>f = d v_rel (sign convention of Modelica.Mechanics.Translational).</p></html>"));
  end Damper;

  model Unbalanced "One equation too few"
    Real x(start = 0, fixed = true) "State";
    Real y "Determined by nothing";
  equation
    der(x) = y;
    annotation(Documentation(info = "<html><p>For the balance-error test.</p></html>"));
  end Unbalanced;

  model Clocked "A construct the exporter does not take: a synchronous clock"
    Real x(start = 1, fixed = true) "Decaying state";
    Clock c = Clock(0.1) "Periodic clock";
    Real y "x sampled by the clock";
  equation
    der(x) = -x;
    y = sample(x, c);
    annotation(Documentation(info = "<html><p>For the unsupported-construct test.</p></html>"));
  end Clocked;

  model Decay "Exponential decay: x = x0 exp(-k t)"
    parameter Real k(unit = "1/s") = 2 "Rate";
    parameter Real x0 = 3 "Initial value";
    parameter Real twice_k(unit = "1/s") = 2 * k "A dependent parameter";
    Real x(start = x0, fixed = true) "Decaying quantity";
    output Real y "x, as an output";
  equation
    der(x) = -k * x;
    y = x;
    annotation(Documentation(info = "<html><p>Closed form x0 exp(-k t).</p></html>"));
  end Decay;

  model MassSpringDamper "Mass between a spring and a damper to ground, from connectors"
    Ground ground;
    Mass mass(m = 1);
    Spring spring(c = 4, s_rel0 = 1);
    Damper damper(d = 0.4);
    output Real position(unit = "m") "Mass position";
  equation
    connect(ground.flange, spring.flange_a);
    connect(spring.flange_b, mass.flange);
    connect(ground.flange, damper.flange_a);
    connect(damper.flange_b, mass.flange);
    position = mass.s;
    annotation(Documentation(info = "<html><p>m s'' + d s' + c s = 0 with s(0) = 1, s'(0) = 0.</p></html>"));
  end MassSpringDamper;

  model LinearLoop "Load transfer: acceleration depends on the normal load, which depends on it"
    parameter Real m(unit = "kg") = 2000 "Mass";
    parameter Real g(unit = "m/s2") = 9.81 "Gravity";
    parameter Real F(unit = "N") = 4000 "Drive force";
    parameter Real mu(unit = "1") = 0.05 "Load-dependent loss coefficient";
    parameter Real h(unit = "1") = 0.2 "Load transfer per unit of acceleration";
    Real v(unit = "m/s", start = 0, fixed = true) "Speed";
    Real a(unit = "m/s2") "Acceleration";
    Real Fz(unit = "N") "Normal load";
    Real loss(unit = "N") "Loss force";
  equation
    der(v) = a;
    m * a = F - loss;
    loss = mu * Fz;
    Fz = m * g + h * m * a;
    annotation(Documentation(info = "<html><p>a = (F - mu m g)/(m (1 + mu h)).</p></html>"));
  end LinearLoop;

  model LinearSingular "A linear loop whose matrix becomes singular at a time event"
    parameter Real T(unit = "s") = 10 "Time from which the loop is singular";
    Real k(unit = "1") "Coefficient of the loop, 1 + time before T, 0 after";
    Real x(unit = "1") "Equals 1/(1 + time) before T";
    Real y(unit = "1") "Equals x";
    Real s(unit = "s", start = 0, fixed = true) "Integral of x: log(1 + time) before T";
  equation
    k = if time < T then 1 + time else 0;
    x = y;
    (k + 1) * x - y = 1;
    der(s) = x;
    annotation(Documentation(info = "<html><p>The loop's matrix [1, -1; k + 1, -1] has the
determinant k: x = y = 1/k, and no solution from T on, where the FMU must stop with an error
that names the loop's unknowns and the time.</p></html>"));
  end LinearSingular;

  model LinearSwitched "A linear loop whose coefficient is constant between time events"
    parameter Real T1(unit = "s") = 0.3 "Time of the first switch";
    parameter Real T2(unit = "s") = 0.7 "Time of the second switch";
    Real k(unit = "1") "Coefficient of the loop: 2 before T1, 4 from T1 to T2, 8 after";
    Real x(unit = "1") "Equals 1/k";
    Real y(unit = "1") "Equals x";
    Real s(unit = "s", start = 0, fixed = true) "Integral of x";
  equation
    k = if time < T1 then 2 else if time < T2 then 4 else 8;
    x = y;
    (k + 1) * x - y = 1;
    der(s) = x;
    annotation(Documentation(info = "<html><p>The loop's matrix [1, -1; k + 1, -1] changes only
at the two time events: x = y = 1/k, and s = min(t, T1)/2 + (min(t, T2) - T1)/4 + (t - T2)/8
past each switch.</p></html>"));
  end LinearSwitched;

  model LinearPair "A linear loop of two tearing variables whose coefficients change with time"
    Real c(unit = "1") "Coefficient 2 + time";
    Real x(unit = "1") "Equals 1 + time";
    Real y(unit = "1") "Equals 2 - time";
    Real w(unit = "1") "Equals x + y = 3";
  equation
    c = 2 + time;
    w = x + y;
    c * x + time * w = c * (1 + time) + 3 * time;
    2 * time * x + c * y = 2 * time * (1 + time) + c * (2 - time);
    annotation(Documentation(info = "<html><p>No equation can be solved for x or y through a
constant coefficient, so two unknowns are torn; the matrix [c + time, time; 2 time, c] (with w
substituted) is regular for time &gt;= 0: its determinant is 4 + 6 time.</p></html>"));
  end LinearPair;

  model KinkedLoop "A loop linear on either side of a kink, which Newton's method solves"
    Real x(start = 0) "Equals 1 + time/2";
    Real y "Equals abs(x)";
  equation
    x + y = 2 + time;
    y = abs(x);
    annotation(Documentation(info = "<html><p>Piecewise linear, so not linear: the exporter
keeps Newton's method for it.</p></html>"));
  end KinkedLoop;

  model NonlinearLoop "Two algebraic unknowns in a nonlinear loop with a known solution"
    Real p "Equals 1 + t";
    Real q "Equals 2 + t";
    Real x(start = 0, fixed = true) "Integral of p: t + t^2/2";
  equation
    // Both equations are monotone in their unknowns: the solution is unique.
    p + exp(p) + 0.1 * q = (1 + time) + exp(1 + time) + 0.1 * (2 + time);
    q ^ 3 + q + p = (2 + time) ^ 3 + (2 + time) + (1 + time);
    der(x) = p;
    annotation(Documentation(info = "<html><p>Newton from the start values 0.</p></html>"));
  end NonlinearLoop;

  model Faults "Run-time faults selected by a parameter: 1 NaN derivative, 2 no real root"
    parameter Integer fault = 0 "0 none, 1 sqrt of a negative number after t = 0.5, 2 z^2 = -1 after t = 0.5";
    Real x(start = 0, fixed = true) "Integral of z";
    Real z(start = 1) "Solves z^2 = 1 (or -1)";
  equation
    der(x) = if fault == 1 then sqrt(0.5 - time) else z;
    z ^ 2 = if fault == 2 and time > 0.5 then -1 else 1;
    annotation(Documentation(info = "<html><p>For the run-time error tests.</p></html>"));
  end Faults;

  function interpolate "Linear interpolation in a table, clamped at its ends"
    input Real x "Abscissa";
    input Real xs[:] "Table abscissae, increasing";
    input Real ys[size(xs, 1)] "Table ordinates";
    output Real y "Interpolated ordinate";
  protected
    Integer i "Segment";
  algorithm
    // rumoca 0.10.2 rejects a while-loop and an if-statement nested in each other ("statement
    // without a checked DAE owner"), so the segment search is a for-loop.
    i := 1;
    for k in 1:size(xs, 1) - 1 loop
      if x > xs[k] then
        i := k;
      end if;
    end for;
    if x <= xs[1] then
      y := ys[1];
    elseif x >= xs[size(xs, 1)] then
      y := ys[size(xs, 1)];
    else
      y := ys[i] + (ys[i + 1] - ys[i]) * (x - xs[i]) / (xs[i + 1] - xs[i]);
    end if;
    annotation(Documentation(info = "<html><p>Piecewise linear.</p></html>"));
  end interpolate;

  function newtonRoot "Square root by Newton's iteration: a while-loop"
    input Real a "Radicand, > 0";
    output Real r "sqrt(a) to 1e-14 relative";
  protected
    Integer n "Iterations";
  algorithm
    r := max(a, 1);
    n := 0;
    while abs(r * r - a) > 1e-14 * a and n < 100 loop
      r := 0.5 * (r + a / r);
      n := n + 1;
    end while;
    annotation(Documentation(info = "<html><p>Newton on r^2 = a from r = max(a, 1), which
converges monotonically from above.</p></html>"));
  end newtonRoot;

  model WhileLoop "A function with a while-loop, against sqrt"
    output Real y "sqrt(1 + 3 t) by Newton's iteration";
    output Real exact "sqrt(1 + 3 t)";
  equation
    y = newtonRoot(1 + 3 * time);
    exact = sqrt(1 + 3 * time);
    annotation(Documentation(info = "<html><p>y = exact to 1e-12.</p></html>"));
  end WhileLoop;

  model NoEventSmooth "Relations inside noEvent and smooth generate no events; one outside does"
    Real x(start = -0.98, fixed = true) "t - 0.98";
    output Real a "|x|, through noEvent";
    output Real b "max(x, 0)^2, through smooth";
    output Real c "1 once x > 0, with an event";
  equation
    der(x) = 1;
    a = noEvent(if x > 0 then x else -x);
    b = smooth(1, if x > 0 then x ^ 2 else 0);
    c = if x > 0 then 1 else 0;
    annotation(Documentation(info = "<html><p>One event indicator (for c).</p></html>"));
  end NoEventSmooth;

  model Table "A table function and a 2-D parameter table sliced by an Integer parameter"
    parameter Real xs[4] = {0, 1, 2, 3} "Abscissae";
    parameter Real ys[2, 4] = {{0, 10, 5, 5}, {1, 2, 3, 4}} "Two rows of ordinates";
    parameter Integer row = 1 "Row of ys to use";
    output Real y "ys[row, :] interpolated at time";
  equation
    y = interpolate(time, xs, ys[row, :]);
    annotation(Documentation(info = "<html><p>Piecewise linear in time.</p></html>"));
  end Table;

  model Counter "Events at known times: x = t crosses 0.35, 0.7, 1.05, ..."
    parameter Real period(unit = "s") = 0.35 "Time between events";
    Real x(start = 0, fixed = true) "Equals time";
    discrete Integer count(start = 0) "Number of events";
    discrete Real next(start = 0.35, unit = "s") "Time of the next event";
    discrete Real last_event(start = 0, unit = "s") "Value of x at the last event";
  equation
    der(x) = 1;
    when x > pre(next) then
      count = pre(count) + 1;
      next = pre(next) + period;
      last_event = x;
    end when;
    annotation(Documentation(info = "<html><p>count = floor(t/period).</p></html>"));
  end Counter;

  model Driven "A first-order lag driven by an input"
    input Real u "Input";
    parameter Real T(unit = "s") = 0.5 "Time constant";
    Real x(start = 0, fixed = true) "Lagged input";
    output Real y "x";
  equation
    T * der(x) = u - x;
    y = x;
    annotation(Documentation(info = "<html><p>x = u (1 - exp(-t/T)) for a constant u.</p></html>"));
  end Driven;

  model Quadrature "A stiff decay and integrals of it that no derivative depends on"
    parameter Real k = 50 "Decay rate (stiff against the 0.1 s communication step)";
    Real x(start = 1, fixed = true) "Decaying state";
    Real E(start = 0, fixed = true) "Integral of x^2";
    Real X(start = 0, fixed = true) "Integral of x";
  equation
    der(x) = -k * x;
    der(E) = x ^ 2;
    der(X) = x;
    annotation(Documentation(info = "<html><p>x = exp(-k t), X = (1 - exp(-k t))/k,
E = (1 - exp(-2 k t))/(2 k). E and X are quadratures: their Jacobian columns are zero, and
the Rosenbrock solver solves for them by substitution.</p></html>"));
  end Quadrature;

  model ForcedStiff "A stiff state that follows a time-varying target (Prothero and Robinson)"
    parameter Real lambda(unit = "1/s") = 1e4 "Rate at which x approaches the target";
    parameter Real w(unit = "rad/s") = 2 "Angular frequency of the target";
    Real x(start = 0, fixed = true) "Follows the target";
    Real target "sin(w t)";
    Real slope "Time derivative of the target";
  equation
    target = sin(w * time);
    slope = w * cos(w * time);
    der(x) = -lambda * (x - target) + slope;
    annotation(Documentation(info = "<html><p>x = sin(w t) whatever lambda; the partial
derivative of der(x) in time (through target and slope), lambda w cos(w t) - w^2 sin(w t),
changes with the time and is large where lambda is.</p></html>"));
  end ForcedStiff;

  model QuadratureDense "Quadrature with its integrals fed back through a zero gain"
    parameter Real k = 50 "Decay rate";
    parameter Real coupling = 0 "Gain of the feedback of E and X (0: the same solution)";
    Real x(start = 1, fixed = true) "Decaying state";
    Real E(start = 0, fixed = true) "Integral of x^2";
    Real X(start = 0, fixed = true) "Integral of x";
  equation
    der(x) = -k * x + coupling * (E + X);
    der(E) = x ^ 2;
    der(X) = x;
    annotation(Documentation(info = "<html><p>The same solution as Quadrature, but E and X
are structurally in der(x): no Jacobian column is known to be zero, and the Rosenbrock solver
takes the dense path.</p></html>"));
  end QuadratureDense;

  model WhenAtStart "A when-condition already true at the start; a start value from a parameter"
    parameter Integer n_start = 3 "Start value of n";
    input Real u "Input";
    Integer n(start = n_start, fixed = true) "Counts the rises of u above 0.5 after the start";
  equation
    when u > 0.5 and pre(n) >= n_start then
      n = pre(n) + 1;
    end when;
    annotation(Documentation(info = "<html><p>With u = 1 from the start, n stays n_start (a
when-clause is not activated by a condition that is true at the start: pre(n) = n_start there,
so the condition is true from the start), until u falls and rises again.</p></html>"));
  end WhenAtStart;

  model InitialDependencies "ModelStructure: initial unknowns and the Knowns they depend on"
    parameter Real k = 2 "Rate";
    parameter Real gain = 3 "Output gain";
    parameter Real k2 = 2 * k "Calculated parameter";
    parameter Real unused = 1 "Read by nothing";
    input Real u "Input";
    Real x(start = 1, fixed = true) "State with a fixed start value";
    Real z(start = 0.5) "State in steady state at the start (initial equation)";
    Real w(start = gain, fixed = true) "State whose start value is a parameter";
    output Real y "gain x + z + w";
  equation
    der(x) = -k * x + u;
    der(z) = k2 * (x - z);
    der(w) = 0;
    y = gain * x + z + w;
  initial equation
    der(z) = 0;
    annotation(Documentation(info = "<html><p>At the start z = x (= 1), w = gain, y = gain x +
x + gain. Initial unknowns: k2 (on k), z (on k and x), der(z) (on none), w (on gain), der(x) (on
k, x, u), der(w) (on none), y (on gain, k, x).</p></html>"));
  end InitialDependencies;

  function pick "Element i of a vector"
    input Real xs[:] "Vector";
    input Integer i "Index, 1 ... size(xs, 1)";
    output Real y "xs[i]";
  algorithm
    y := xs[i];
    annotation(Documentation(info = "<html><p>No check of i: a subscript out of range is the
runtime's error.</p></html>"));
  end pick;

  model FunctionSubscript "A function indexing a vector with a parameter; an input with a range"
    parameter Real xs[3] = {10, 20, 30} "Vector";
    parameter Integer i = 2 "Index into xs; 4 is out of range";
    input Real u(min = 0, max = 1) "Input with a range";
    output Real y "xs[i] + u";
  equation
    y = pick(xs, i) + u;
    annotation(Documentation(info = "<html><p>y = xs[i] + u.</p></html>"));
  end FunctionSubscript;
  annotation(Documentation(info = "<html><p>Test models of the exporter.</p></html>"));
end ExporterTests;
