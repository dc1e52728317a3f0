within;
package InitialisationTests "Fixed start values of variables that are not states, and what the initialization makes of them (MLS 8.6)"
  model FixedAlgebraic "The fixed start of an alias of a state is an initial equation"
    Real x "The state";
    Real y(start = 2, fixed = true) "An alias of x: x(0) = 2";
  equation
    y = x;
    der(x) = -x;
    annotation(Documentation(info = "<html><p>x = y = 2 exp(-t).  Without the initial equation
y = 2, x would start at its default 0.</p></html>"));
  end FixedAlgebraic;

  model SteadyStateOfInput "A lag started at its steady state by the initial equation der(x) = 0, beside a state with a given start"
    parameter Real k = 3 "Gain";
    input Real u(start = 2) "Input";
    Real x "The lag's state: x(0) = u(0)";
    Real w(start = 1, fixed = true) "A state with a given start";
    output Real y "k x w";
  equation
    der(x) = u - x;
    der(w) = -w;
    y = k*x*w;
  initial equation
    der(x) = 0;
    annotation(Documentation(info = "<html><p>At the initialization x = u: dx/du = 1, d der(x)/du = 0, dy/du = k w = 3, dy/dw = k x = 6 (u = 2, w = 1); after it, x is a state and dy/du = 0.</p></html>"));
  end SteadyStateOfInput;

  model StartOfParameters "A state whose start is computed from a parameter, beside an initial equation"
    parameter Real p = 1.5 "Half the start of x";
    Real x(start = 2*p, fixed = true) "x(0) = 2 p";
    Real z "Started at its steady state z = x";
  equation
    der(x) = -x;
    der(z) = x - z;
  initial equation
    der(z) = 0;
    annotation(Documentation(info = "<html><p>x = 3 exp(-t); z(0) = 3.</p></html>"));
  end StartOfParameters;

  model FixedAlgebraicWithInitialEquation "FixedAlgebraic with an initial equation of another state"
    Real x "The state";
    Real y(start = 2, fixed = true) "An alias of x: x(0) = 2";
    Real z "Given by the initial equation";
  equation
    y = x;
    der(x) = -x;
    der(z) = 1;
  initial equation
    z = 1;
    annotation(Documentation(info = "<html><p>x = 2 exp(-t), z = 1 + t.  Without the
initial equation y = 2 the initialization problem has one equation too few.</p></html>"));
  end FixedAlgebraicWithInitialEquation;

  model Flange "A connector-like pair of an angle and a speed"
    Real phi "Angle";
    Real w "Speed";
  end Flange;

  model Oscillator "A spring-mass whose fixed starts are on the flange, through aliases (as the Modelica book's Inertia: phi = flange.phi)"
    parameter Real k = 4 "Stiffness over inertia";
    Flange flange(phi(start = 1, fixed = true), w(start = 0.5, fixed = true));
    Real phi "Angle of the inertia";
    Real w "Speed of the inertia";
    Real a "Acceleration";
  equation
    phi = flange.phi;
    w = flange.w;
    der(phi) = w;
    der(w) = a;
    a = -k * phi;
    annotation(Documentation(info = "<html><p>phi = cos(2 t) + 0.25 sin(2 t).</p></html>"));
  end Oscillator;

  model RigidDummies "Two inertias joined rigidly; the fixed starts are on the one index reduction does not keep as states"
    parameter Real J1 = 1 "Inertia 1";
    parameter Real J2 = 3 "Inertia 2";
    parameter Real tau = 2 "Torque on inertia 1";
    Real phi1(stateSelect = StateSelect.prefer) "Angle 1 (the state)";
    Real w1(stateSelect = StateSelect.prefer) "Speed 1 (the state)";
    Real phi2(start = 0.5, fixed = true) "Angle 2";
    Real w2(start = 1, fixed = true) "Speed 2";
    Real f "Torque between them";
  equation
    der(phi1) = w1;
    der(phi2) = w2;
    J1 * der(w1) = tau - f;
    J2 * der(w2) = f;
    phi1 = phi2;
    annotation(Documentation(info = "<html><p>phi = 0.5 + t + tau t^2 / (2 (J1 + J2)).  phi1
and w1 are the states (stateSelect = prefer); the fixed starts of phi2, w2 are their initial
equations.</p></html>"));
  end RigidDummies;

  model Redundant "A fixed start of an algebraic variable that the states' fixed starts already determine"
    parameter Real y0 = 2 "Start value of y (consistent: 2 x(0))";
    Real x(start = 1, fixed = true) "The state";
    Real y(start = y0, fixed = true) "Twice x";
  equation
    y = 2 * x;
    der(x) = -x;
    annotation(Documentation(info = "<html><p>x = exp(-t); y0 other than 2 contradicts x(0) = 1:
the initialization fails naming y.</p></html>"));
  end Redundant;

  model AlgorithmBoolean "Discrete variables that only an algorithm's when-statement assigns, given by initial equations"
    Boolean b "Toggled at x = 0.5";
    Integer n "Counts the toggles from 3";
    Real x(start = 0, fixed = true) "Equals time";
  equation
    der(x) = 1;
  algorithm
    when x > 0.5 then
      b := not pre(b);
      n := pre(n) + 1;
    end when;
  initial equation
    b = true;
    pre(n) = 3;
    annotation(Documentation(info = "<html><p>b true until 0.5, then false; n 3, then 4.</p></html>"));
  end AlgorithmBoolean;

  model FinalTemperature "A parameter with fixed = false computed by the initialization (as MSL's Thermal.HeatTransfer.Examples.TwoMasses)"
    parameter Real C1 = 15 "Heat capacity 1";
    parameter Real C2 = 5 "Heat capacity 2";
    parameter Real G = 10 "Conductance";
    parameter Real T_final(fixed = false, start = 1) "Projected final temperature";
    parameter Real T_final_half(fixed = false) = T_final / 2 "Half of it, from its binding";
    parameter Real T_final_twice = 2 * T_final "Twice it, bound to it";
    Real T1(start = 373.15, fixed = true) "Temperature 1";
    Real T2(start = 273.15, fixed = true) "Temperature 2";
    Real Q "Heat flow from 1 to 2";
  equation
    Q = G * (T1 - T2);
    C1 * der(T1) = -Q;
    C2 * der(T2) = Q;
  initial equation
    T_final = (C1 * T1 + C2 * T2) / (C1 + C2);
    annotation(Documentation(info = "<html><p>T_final = 348.15; T1 = T_final + 25 exp(-t
G (C1 + C2) / (C1 C2)), T2 = T_final - 75 exp(...).</p></html>"));
  end FinalTemperature;
  function ramps "Elements i u, filled in a loop (a function the exporter does not differentiate)"
    input Real u "Slope";
    output Real y[2] "i u";
  algorithm
    for i in 1:2 loop
      y[i] := i * u;
    end for;
  end ramps;

  model StartFromRamps "States whose starts an initial equation takes from ramps(u)"
    input Real u(start = 1) "Input";
    Real x[2](each start = 0) "States, x(0) = {u, 2 u}";
  initial equation
    x = ramps(u);
  equation
    der(x) = -x;
    annotation(Documentation(info = "<html><p>x = {u, 2 u} exp(-t) for a constant u; the
initialisation's derivatives are refused in Initialization Mode, naming ramps.</p></html>"));
  end StartFromRamps;
  model PerElementFixed "fixed given per element of an array"
    Real x[2](start = {1, 2}, fixed = {true, false}) "x[1] fixed, x[2] from the initial equation";
  equation
    der(x) = -x;
  initial equation
    x[2] = 5;
    annotation(Documentation(info = "<html><p>x = {exp(-t), 5 exp(-t)}.</p></html>"));
  end PerElementFixed;
  model AssertAtInitial "Translational.Components.MassWithStopAndFriction's check of its start: an assert() in a when-clause on initial()"
    parameter Real x0 = 1 "Start value";
    Real x(start = x0, fixed = true) "exp(-t) x0: below 0.5 from t = ln(2 x0)";
  equation
    der(x) = -x;
    when initial() then
      assert(x > 0.5, "x must start above 0.5");
    end when;
    annotation(Documentation(info = "<html><p>The when-clause fires once, at the initialization: the assertion holds there for x0 = 1 and is not checked again, when x has decayed below 0.5.</p></html>"));
  end AssertAtInitial;
  annotation(Documentation(info = "<html><p>Test models of the initialization problem.</p></html>"));
end InitialisationTests;
