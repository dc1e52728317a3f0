within;
package EventTests "Events: time events, sample, reinit, edge and change, initial and terminal, terminate, delay"
  model BouncingBall "A ball dropped from h0, bouncing with the coefficient of restitution e"
    parameter Real h0(unit = "m") = 1 "Height it is dropped from";
    parameter Real e(unit = "1") = 0.8 "Coefficient of restitution";
    parameter Real g(unit = "m/s2") = 9.81 "Gravity";
    Real h(unit = "m", start = h0, fixed = true) "Height";
    Real v(unit = "m/s", start = 0, fixed = true) "Velocity, upwards";
    Integer impacts(start = 0, fixed = true) "Impacts so far";
    discrete Real lastImpact(unit = "s", start = -1, fixed = true) "Time of the last impact";
    discrete Real peak(unit = "m", start = h0, fixed = true) "Height of the last peak";
  equation
    der(h) = v;
    der(v) = -g;
    when h < 0 then
      reinit(v, -e * pre(v));
      impacts = pre(impacts) + 1;
      lastImpact = time;
    end when;
    when v < 0 then
      peak = h;
    end when;
    annotation(Documentation(info = "<html><p>Impact k (k = 1, 2, ...) at
t<sub>1</sub> = sqrt(2 h0/g), t<sub>k+1</sub> = t<sub>k</sub> + 2 e<sup>k</sup> v<sub>0</sub>/g
with v<sub>0</sub> = sqrt(2 g h0); the peak after impact k is h0 e<sup>2k</sup>.</p></html>"));
  end BouncingBall;

  model SampledCounter "A counter of sample(start, interval) and the time of its last instant"
    parameter Real start(unit = "s") = 0.0005 "First instant";
    parameter Real interval(unit = "s") = 0.001 "Sample interval";
    Integer n(start = 0, fixed = true) "Instants so far";
    discrete Real tk(unit = "s", start = -1, fixed = true) "Time of the last instant";
  equation
    when sample(start, interval) then
      n = pre(n) + 1;
      tk = time;
    end when;
    annotation(Documentation(info = "<html><p>The k-th instant (k = 0, 1, ...) is at
start + k interval, computed from k: after 10<sup>5</sup> instants tk is still that number
rounded once.</p></html>"));
  end SampledCounter;

  model StepInput "A time-event step input and its integral"
    parameter Real T1(unit = "s") = 0.25 "Rise";
    parameter Real T2(unit = "s") = 0.65 "Fall";
    parameter Real a = 2 "Height of the step";
    Real u "Input: a between T1 and T2, else 0";
    Real x(start = 0, fixed = true) "Integral of u";
  equation
    u = if time >= T1 and time < T2 then a else 0;
    der(x) = u;
    annotation(Documentation(info = "<html><p>x = a (min(t, T2) - T1) after T1. No event
indicator: the runtime steps to T1 and T2 (Co-Simulation) or reports them as the next event
time (Model Exchange).</p></html>"));
  end StepInput;

  model TimeRelations "Every form of a relation of time with a parameter, and when-clauses on them"
    parameter Real T(unit = "s") = 0.5 "Threshold";
    Boolean ge "time >= T";
    Boolean gt "time > T";
    Boolean le "time <= T";
    Boolean lt "time < T";
    Boolean leftGe "T >= time";
    Boolean leftLt "T < time";
    discrete Real tGe(unit = "s", start = -1, fixed = true) "When time >= T became true";
    discrete Real tGt(unit = "s", start = -1, fixed = true) "When time > T became true";
    discrete Real tLeft(unit = "s", start = -1, fixed = true) "When T <= time became true";
  equation
    ge = time >= T;
    gt = time > T;
    le = time <= T;
    lt = time < T;
    leftGe = T >= time;
    leftLt = T < time;
    when time >= T then
      tGe = time;
    end when;
    when time > T then
      tGt = time;
    end when;
    when T <= time then
      tLeft = time;
    end when;
    annotation(Documentation(info = "<html><p>All change at T, which each when-clause
records exactly: at the event the relations take the values they have just after T, so
time &gt; T fires at T as time &gt;= T does.</p></html>"));
  end TimeRelations;

  model DiscreteThreshold "A time event at a threshold that the model moves at each event"
    parameter Real period(unit = "s") = 0.1 "Time between events";
    discrete Real next(unit = "s", start = 0.05, fixed = true) "Time of the next event";
    Integer n(start = 0, fixed = true) "Events so far";
    discrete Real tk(unit = "s", start = -1, fixed = true) "Time of the last event";
  equation
    when time >= pre(next) then
      next = pre(next) + period;
      n = pre(n) + 1;
      tk = time;
    end when;
    annotation(Documentation(info = "<html><p>Event k at next<sub>k</sub>, the threshold
accumulated by the model (0.05 + period + period + ...).</p></html>"));
  end DiscreteThreshold;

  model TimeEventInAlgorithm "A relation of time in an algorithm section is a time event too"
    parameter Real T(unit = "s") = 0.4 "Switch";
    Real y "1 from T on";
    Real x(start = 0, fixed = true) "Integral of y";
  algorithm
    if time >= T then
      y := 1;
    else
      y := 0;
    end if;
  equation
    der(x) = y;
    annotation(Documentation(info = "<html><p>x = max(0, t - T).</p></html>"));
  end TimeEventInAlgorithm;

  model SampleAndHold "sin(w t) held from one sample to the next"
    parameter Real w(unit = "rad/s") = 3 "Angular frequency";
    parameter Real interval(unit = "s") = 0.25 "Sample interval";
    Boolean tick "sample(0, interval)";
    discrete Real y(start = 0, fixed = true) "Held value";
  equation
    tick = sample(0, interval);
    when tick then
      y = sin(w * time);
    end when;
    annotation(Documentation(info = "<html><p>y = sin(w interval floor(t/interval)); the
sample at t = 0 comes at the event after the initialisation.</p></html>"));
  end SampleAndHold;

  model CoincidingSamples "Two samples whose instants coincide at multiples of 0.6 s"
    Boolean fifths "sample(0, 0.2)";
    Boolean thirds "sample(0, 0.3)";
    Integer n1(start = 0, fixed = true) "Instants of sample(0, 0.2)";
    Integer n2(start = 0, fixed = true) "Instants of sample(0, 0.3)";
    Boolean any "fifths or thirds";
    Integer either(start = 0, fixed = true) "Instants of either";
  equation
    fifths = sample(0, 0.2);
    thirds = sample(0, 0.3);
    any = fifths or thirds;
    when fifths then
      n1 = pre(n1) + 1;
    end when;
    when thirds then
      n2 = pre(n2) + 1;
    end when;
    when any then
      either = pre(either) + 1;
    end when;
    annotation(Documentation(info = "<html><p>3 x 0.2 and 2 x 0.3 differ in the last bit,
but are one instant: either counts one event there.</p></html>"));
  end CoincidingSamples;

  model EdgeAndChange "edge() and change() of a Boolean that follows sin(2 pi t) > 0.5"
    constant Real pi = 3.141592653589793 "The circle constant";
    Real s "sin(2 pi t)";
    Boolean high "s > 0.5";
    Integer rises(start = 0, fixed = true) "Rising edges of high";
    Integer changes(start = 0, fixed = true) "Changes of high";
    Integer changesOfRises(start = 0, fixed = true) "Changes of the Integer rises";
  equation
    s = sin(2 * pi * time);
    high = s > 0.5;
    when edge(high) then
      rises = pre(rises) + 1;
    end when;
    when change(high) then
      changes = pre(changes) + 1;
    end when;
    when change(rises) then
      changesOfRises = pre(changesOfRises) + 1;
    end when;
    annotation(Documentation(info = "<html><p>high rises at 1/12 + k and falls at 5/12 + k.</p></html>"));
  end EdgeAndChange;

  model InitialAndSamples "when initial() and a sample in one condition; initial() as a value"
    parameter Real x0 = 3 "Initial value of the held variable";
    Integer n(start = 0, fixed = true) "The initialisation and every sample(0.5, 0.5)";
    discrete Real held(start = 0, fixed = true) "Set by when initial()";
    Boolean first "initial()";
  equation
    first = initial();
    when {initial(), sample(0.5, 0.5)} then
      n = pre(n) + 1;
    end when;
    when initial() then
      held = x0;
    end when;
    annotation(Documentation(info = "<html><p>n = 1 after the initialisation, then
1 + floor(t/0.5); held = x0 from the start; first is false after the
initialisation.</p></html>"));
  end InitialAndSamples;

  model TerminalValue "when terminal(): the value at the end"
    Real x(start = 1, fixed = true) "Decays";
    discrete Real atEnd(start = -1, fixed = true) "x at the end";
    Boolean last "terminal()";
  equation
    der(x) = -x;
    last = terminal();
    when terminal() then
      atEnd = x;
    end when;
    annotation(Documentation(info = "<html><p>atEnd = exp(-t<sub>end</sub>) after
fmi2Terminate, -1 before.</p></html>"));
  end TerminalValue;

  model TerminateAtThreshold "terminate() when a state reaches a threshold"
    parameter Real xMax = 0.7 "Threshold";
    Real x(start = 0, fixed = true) "Equals time";
  equation
    der(x) = 1;
    when x >= xMax then
      terminate("x reached xMax");
    end when;
    annotation(Documentation(info = "<html><p>The simulation ends at t = xMax: fmi2DoStep
returns fmi2Discard and fmi2Terminated; in Model Exchange the event info says
terminateSimulation.</p></html>"));
  end TerminateAtThreshold;

  model DelayedSine "delay() of a sine, with a fixed and a varying delay time"
    parameter Real w(unit = "rad/s") = 2 "Angular frequency";
    parameter Real d(unit = "s") = 0.305 "Fixed delay";
    parameter Real dMax(unit = "s") = 0.5 "Largest varying delay";
    Real u "sin(w t)";
    Real dv(unit = "s") "Varying delay 0.2 + 0.1 sin(t)";
    Real y "u delayed by d";
    Real z "u delayed by dv";
    Real x(start = 0, fixed = true) "Integral of y";
  equation
    u = sin(w * time);
    dv = 0.2 + 0.1 * sin(time);
    y = delay(u, d);
    z = delay(u, dv, dMax);
    der(x) = y;
    annotation(Documentation(info = "<html><p>y = sin(w (t - d)) for t &gt; d, else u(0) = 0;
z = sin(w (t - dv)) for t &gt; dv; x = (1 - cos(w (t - d)))/w after d.</p></html>"));
  end DelayedSine;

  model DelayedDecay "A delay differential equation: der(x) = -x(t - 1)"
    Real x(start = 1, fixed = true) "Solution";
  equation
    der(x) = -delay(x, 1.0);
    annotation(Documentation(info = "<html><p>With x = 1 before the start: x = 1 - t on
[0, 1], x = (t - 1)<sup>2</sup>/2 - (t - 1) on [1, 2], x = -(t - 2)<sup>3</sup>/6 +
(t - 2)<sup>2</sup>/2 - 1/2 on [2, 3] (the method of steps).</p></html>"));
  end DelayedDecay;

  model DelayedFeedback "Delays with their directional derivatives: a short one in a feedback loop, a long one of the time"
    parameter Real w(unit = "rad/s") = 2 "Angular frequency";
    parameter Real d(unit = "s") = 0.305 "Delay of the sine";
    parameter Real tau(unit = "s") = 0.004 "Delay of the feedback, shorter than a step";
    input Real u(start = 1) "Input";
    Real x(start = 0, fixed = true) "State";
    output Real y "sin(w time) delayed by d";
    output Real z "x delayed by tau";
  equation
    y = delay(sin(w * time), d);
    z = delay(x, tau);
    der(x) = u - x + 0.5 * z;
    annotation(Documentation(info = "<html><p>y = sin(w (t - d)) for t &gt; d, dy/dt = w cos(w (t -
d)); z depends on the current x where tau reaches into the last step.</p></html>"));
  end DelayedFeedback;

  model ResetInIf "reinit() and an assignment inside an if-equation in a when-clause"
    Real x(start = 0, fixed = true) "Ramps at 1/s, reset at 1";
    Integer resets(start = 0, fixed = true) "Resets so far";
    Integer mode(start = 0, fixed = true) "1 after a reset to 0, 2 after one to 0.5";
  equation
    der(x) = 1;
    when x >= 1 then
      if pre(resets) < 2 then
        reinit(x, 0);
        mode = 1;
      else
        reinit(x, 0.5);
        mode = 2;
      end if;
      resets = pre(resets) + 1;
    end when;
    annotation(Documentation(info = "<html><p>Resets to 0 at t = 1 and 2, then to 0.5 at
t = 3, 3.5, 4, ...</p></html>"));
  end ResetInIf;

  model ElsewhenReinit "A state event and a time event in one when-clause, both with reinit"
    parameter Real T(unit = "s") = 3 "Time of the jump to 2";
    Real x(start = 1, fixed = true) "Decays, reset to 1 at 0.5 and to 2 at T";
    Integer resets(start = 0, fixed = true) "Resets to 1 so far";
  equation
    der(x) = -x;
    when x < 0.5 then
      reinit(x, 1);
      resets = pre(resets) + 1;
    elsewhen time > T then
      reinit(x, 2);
      resets = pre(resets);
    end when;
    annotation(Documentation(info = "<html><p>x = exp(-(t - k ln 2)) until T; at T x jumps
to 2 and reaches 0.5 again ln 4 later.</p></html>"));
  end ElsewhenReinit;
  model WhenStatements "when-statements in algorithm sections: a state event with an elsewhen time event, a sample"
    parameter Real T(unit = "s") = 0.8 "Time of the elsewhen";
    Real x(start = 0, fixed = true) "Equals time";
    Integer n(start = 0, fixed = true) "1 after x > 0.5, 11 after T";
    discrete Real held(start = -1, fixed = true) "sin(time) at the samples of 0.25 s";
  algorithm
    when x > 0.5 then
      n := pre(n) + 1;
    elsewhen time >= T then
      n := pre(n) + 10;
    end when;
  algorithm
    when sample(0, 0.25) then
      held := sin(time);
    end when;
  equation
    der(x) = 1;
    annotation(Documentation(info = "<html><p>n = 0 until 0.5, 1 until T, then 11; held =
sin(0.25 floor(t/0.25)) from the sample at t = 0 on.</p></html>"));
  end WhenStatements;
  model InitialWhenStatement "a when-statement on {initial(), time >= T}: it fires once at the initialization and once at T"
    parameter Real k = 3 "Scale of a";
    parameter Real T(unit = "s") = 0.5 "Time of the second firing";
    Integer count(start = 0, fixed = true) "Firings so far";
    discrete Real a(start = 0, fixed = true) "2 k times the firings so far";
  algorithm
    when {initial(), time >= T} then
      count := pre(count) + 1;
      a := 2*k*count;
    end when;
    annotation(Documentation(info = "<html><p>count = 1 and a = 2 k from the initialization
(Blocks.Sources.TimeTable's when {time >= pre(nextEvent), initial()}), count = 2 and a = 4 k from T on:
the statement fires once at the initialization, not twice.</p></html>"));
  end InitialWhenStatement;
  model Assertions "assert() with the levels warning and error"
    parameter Real limit = 0.5 "Above it, a warning; above twice it, an error";
    Real x(start = 0, fixed = true) "Equals time";
  equation
    der(x) = 1;
    assert(x < limit, "x is above the limit", AssertionLevel.warning);
    assert(x < 2 * limit, "x is above twice the limit");
    annotation(Documentation(info = "<html><p>A warning once x passes limit, and the
simulation cannot pass t = 2 limit.</p></html>"));
  end Assertions;
  model RigidPairStep "Two inertias joined rigidly (index reduction), driven by a time-event torque step"
    parameter Real J1(unit = "kg.m2") = 1 "First inertia";
    parameter Real J2(unit = "kg.m2") = 3 "Second inertia";
    parameter Real T(unit = "s") = 0.3 "Time of the torque step";
    parameter Real tau0(unit = "N.m") = 2 "Torque from T on";
    Real phi1(unit = "rad", start = 0, fixed = true) "Angle of the first";
    Real phi2(unit = "rad") "Angle of the second";
    Real w1(unit = "rad/s", start = 0, fixed = true) "Speed of the first";
    Real w2(unit = "rad/s") "Speed of the second";
    Real f(unit = "N.m") "Torque through the joint";
    Real tau(unit = "N.m") "Driving torque";
  equation
    tau = if time >= T then tau0 else 0;
    der(phi1) = w1;
    der(phi2) = w2;
    J1 * der(w1) = tau - f;
    J2 * der(w2) = f;
    phi1 = phi2;
    annotation(Documentation(info = "<html><p>w = tau0 (t - T)/(J1 + J2) after T, the joint
torque f = J2 tau0/(J1 + J2); the step stays a time event through the index
reduction.</p></html>"));
  end RigidPairStep;
  model RelationFirstEvaluatedLater "Translational.Components.MassWithStopAndFriction's mode in small: a relation behind a condition (C evaluates it only once the condition holds), first evaluated at an event where it is false at equality"
    Real v(start = 0, fixed = true) "Velocity: 0 until t = 0.5, then t - 0.5";
    Boolean started = time > 0.5 "The force acts";
    Boolean moving = started and v > 0 "v > 0 once started: true right after t = 0.5";
  equation
    der(v) = if started then 1 else 0;
    annotation(Documentation(info = "<html><p>Before its first evaluation an event indicator must not be exactly 0: CVode deactivates a root function that is 0 where it starts, and misses the crossing it makes later (moving stayed false).</p></html>"));
  end RelationFirstEvaluatedLater;
  annotation(Documentation(info = "<html><p>Test models of events: each checked in
Co-Simulation and Model Exchange against its closed form (tests/test_events.py).</p></html>"));
end EventTests;
