within;
package MslNeedsTests "Constructs that examples of the Modelica Standard Library 4.1.0 need, each reduced to its minimal case (tests/test_msl.py)"

  model PeriodCountStartedBefore
    "Modelica.Blocks.Sources.Trapezoid's period count: an initial algorithm gives the discrete count and the period's start (their when-clause does not fire at initialization); the first period began before time 0"
    parameter Real startTime = -0.2;
    parameter Real period = 0.5;
    parameter Real rising = 0.1;
    parameter Real width = 0.2;
    parameter Real falling = 0.1;
    Integer count "Period count";
    Real T_start "Start time of the current period";
    Real y "Trapezoid of amplitude 1";
    Real x(start = 0, fixed = true) "Integral of y";
  initial algorithm
    count := integer((time - startTime)/period);
    T_start := startTime + count*period;
  equation
    when time >= (pre(count) + 1)*period + startTime then
      count = pre(count) + 1;
      T_start = time;
    end when;
    y = if time < startTime then 0 else if time < T_start + rising then (time - T_start)/rising
      else if time < T_start + rising + width then 1
      else if time < T_start + rising + width + falling then (T_start + rising + width + falling - time)/falling
      else 0;
    der(x) = y;
  end PeriodCountStartedBefore;

  function state1 "Blocks.Interfaces.Adaptors.Functions.state1: a signal and its derivative as a state"
    input Real u[2] "The value and its derivative";
    input Real dummy "An input to differentiate (unused)";
    output Real s;
  algorithm
    s := u[1];
    annotation(derivative(noDerivative = u) = state1der1);
  end state1;

  function state1der1 "Blocks.Interfaces.Adaptors.Functions.state1der1: no derivative annotation, an array input"
    input Real u[2];
    input Real dummy;
    input Real dummy_der;
    output Real sder1;
  algorithm
    sder1 := u[2];
  end state1der1;

  model PositionFromSignals
    "A mass whose position is given as the adaptors of the MSL give it (GenerationOfFMUs, ResonanceCircuits): s = state1({sin(time), cos(time)}, time); index reduction differentiates the equation twice, the second time by inlining state1der1, whose input is an array"
    parameter Real m = 2;
    Real s;
    Real v;
    Real f "The force the position needs";
    Real x(start = 0, fixed = true) "Integral of f";
  equation
    s = state1({sin(time), cos(time)}, time);
    der(s) = v;
    m*der(v) = f;
    der(x) = f;
  end PositionFromSignals;

  function scaledRoots "Blocks.Continuous.Internal.Filter.roots.lowPass: outputs sized by size() of the inputs"
    input Real cr_in[:] "Real poles";
    input Real c0_in[:] "s^0 terms";
    input Real c1_in[size(c0_in, 1)] "s^1 terms";
    input Real f_cut "Scale";
    output Real cr[size(cr_in, 1)];
    output Real c0[size(c0_in, 1)];
    output Real c1[size(c0_in, 1)];
    output Real all[size(cr_in, 1) + 2*size(c0_in, 1)] "All of them";
  algorithm
    assert(f_cut > 0, "Cut-off frequency f_cut must be positive");
    cr := f_cut*cr_in;
    c1 := f_cut*c1_in;
    c0 := f_cut^2*c0_in;
    for i in 1:size(cr_in, 1) loop
      all[i] := cr[i];
    end for;
    for i in 1:size(c0_in, 1) loop
      all[size(cr_in, 1) + i] := c0[i];
      all[size(cr_in, 1) + size(c0_in, 1) + i] := c1[i];
    end for;
  end scaledRoots;

  model RootsOfTheInputsSize
    "The filter's coefficients as Blocks.Continuous.Filter takes them: array outputs whose sizes are those of the arguments"
    parameter Real cr_base[1] = {1.5};
    parameter Real c0_base[2] = {2, 3};
    parameter Real c1_base[2] = {4, 5};
    parameter Real f = 2;
    Real cr[1];
    Real c0[2];
    Real c1[2];
    Real all[5];
  equation
    (cr, c0, c1, all) = scaledRoots(cr_base, c0_base, c1_base, f*(1 + time));
  end RootsOfTheInputsSize;

  model RootsPastTheirAssert "The same call with a scale that reaches 0 at t = 1: the assert fails there"
    parameter Real cr_base[1] = {1.5};
    parameter Real c0_base[2] = {2, 3};
    Real cr[1];
    Real c0[2];
    Real c1[2];
    Real all[5];
  equation
    (cr, c0, c1, all) = scaledRoots(cr_base, c0_base, c0_base, 1 - time);
  end RootsPastTheirAssert;

  function sizedByValue "Blocks.Continuous.Internal.Filter.base.CriticalDamping: an output sized by an Integer input"
    input Integer n;
    input Real scale;
    output Real y[n];
  algorithm
    for i in 1:n loop
      y[i] := scale*i;
    end for;
  end sizedByValue;

  model OutputSizedByAParameter
    "CriticalDamping(order) as the filter block calls it: the order a parameter, which the size makes structural"
    parameter Integer order = 3;
    Real y[order];
  equation
    y = sizedByValue(order, 1 + time);
  end OutputSizedByAParameter;

  model LimitedAmplifier
    "Electrical.Analog.Examples.OpAmps.NonInvertingAmplifier in its equations: IdealizedOpAmpLimited (gain V0, limits Vns..Vps, noEvent) with the feedback divider R1, R2; its algebraic loop's linear region is 2 mV wide"
    constant Real pi = 3.14159265358979323846;
    parameter Real V0 = 15000 "No-load amplification";
    parameter Real Vps = 15 "Positive supply voltage";
    parameter Real Vns = -15 "Negative supply voltage";
    parameter Real R1 = 1000 "From the inverting input to ground";
    parameter Real R2 = 1000 "From the output to the inverting input";
    Real v_p "Input voltage";
    Real v_n "Inverting input";
    Real i "Current through the divider";
    Real v_in "Input voltage difference";
    Real v_out "Output voltage";
  equation
    v_p = 5*cos(2*pi*time);
    v_in = v_p - v_n;
    v_out = smooth(0, noEvent(if V0*v_in > Vps then Vps else if V0*v_in < Vns then Vns else V0*v_in));
    v_n = R1*i;
    v_out - v_n = R2*i;
  end LimitedAmplifier;

  model RelaxationOscillator
    "Electrical.Analog.Examples.OpAmps.Multivibrator in its equations: IdealizedOpAmpLimited with positive feedback through R1, R2 (a Schmitt trigger) charging a capacitor through R at its inverting input; where the capacitor reaches the trigger's threshold, the output's branch of the algebraic loop ends and the only solution left is on the other limit"
    parameter Real V0 = 15000 "No-load amplification";
    parameter Real Vps = 15 "Positive supply voltage";
    parameter Real Vns = -15 "Negative supply voltage";
    parameter Real R1 = 1000 "From the non-inverting input to ground";
    parameter Real R2 = 1000 "From the output to the non-inverting input";
    parameter Real R = 1000 "From the output to the capacitor";
    parameter Real C = 1e-5 "Capacitance";
    Real v_c(start = -10, fixed = true) "Capacitor voltage at the inverting input";
    Real v_p "Non-inverting input";
    Real i "Current through the divider";
    Real v_in "Input voltage difference";
    Real v_out "Output voltage";
  equation
    v_in = v_p - v_c;
    v_out = smooth(0, noEvent(if V0*v_in > Vps then Vps else if V0*v_in < Vns then Vns else V0*v_in));
    v_p = R1*i;
    v_out - v_p = R2*i;
    C*der(v_c) = (v_out - v_c)/R;
    annotation(Documentation(info = "<html><p>At v_c = -10 V only the upper limit solves the loop. v_c charges towards it with RC = 10 ms until the upper limit's branch ends at v_c = 7.5 V - Vps/V0 (v_in = Vps/V0), then towards the lower limit until v_c = -(7.5 V - Vps/V0), and so on: each switch at a time of closed form.</p></html>"));
  end RelaxationOscillator;

  model NoPieceSolves
    "A loop that no piece of its relations solves: each piece's root lies on the other piece, so Newton fails, and so does every piece"
    Real x(start = 0.5) "No solution";
  equation
    0 = noEvent(if x > 0 then x + 1 + time else x - 1 - time);
    annotation(Documentation(info = "<html><p>For x &gt; 0 the residual x + 1 + t is positive, for x &lt;= 0 x - 1 - t is negative: the FMU must fail, naming the block.</p></html>"));
  end NoPieceSolves;

  model IdealDiodeHalfWave
    "Electrical.Analog.Ideal.IdealDiode's equations feeding a resistor from a sine: the Boolean off = s < 0 is in the algebraic loop of s (a mixed block)"
    constant Real pi = 3.14159265358979323846;
    parameter Real Ron = 1e-5 "Forward resistance";
    parameter Real Goff = 1e-5 "Backward conductance";
    parameter Real R = 10 "Load";
    Boolean off(start = true) "Switching state";
    Real s(start = 0) "Position on the characteristic";
    Real v "Diode voltage";
    Real i "Current";
    Real u "Source voltage";
  equation
    u = 10*sin(2*pi*time);
    off = s < 0;
    v = s*(if off then 1 else Ron);
    i = s*(if off then Goff else 1);
    u = v + R*i;
  end IdealDiodeHalfWave;

  model MixedBlockWithoutAFixedPoint "off = s < 0 with s = 1 where off and -1 where not: no consistent state"
    Boolean off(start = true);
    Real s;
  equation
    off = s < 0;
    s = if off then 1 + time else -1 - time;
  end MixedBlockWithoutAFixedPoint;

  model TwoSwitchesAndAFollower
    "Rotational.Interfaces.PartialFriction's mode logic in small: two Booleans of the Real (startForward, startBackward) and one of them alone (locked = not (startForward or startBackward)); the only consistent state is both off, the follower on, x = 0"
    Boolean forward(start = false) "x > 1/2";
    Boolean backward(start = false) "x < -1/2";
    Boolean locked(start = false) "neither";
    Real x "-1 forward, 1 backward, 0 locked, else 1";
  equation
    x = if forward then -1 elseif backward then 1 elseif locked then 0 else 1;
    forward = x > 0.5;
    backward = x < -0.5;
    locked = not (forward or backward);
  end TwoSwitchesAndAFollower;

  model TwoFrictionsOnOneShaft
    "LossyGearDemo2's situation in small: two stick-slip elements on one shaft, each stuck (a = 0, its torque tau = sa free) or sliding forward (tau its limit, a = sa - limit); both stuck is singular (a given twice, the split of the load open), so the sweep from the start fails; the only consistent state is both sliding, a = (L - T1 - T2)/J"
    parameter Real J(unit = "kg.m2") = 2 "Inertia of the shaft";
    parameter Real T1(unit = "N.m") = 0.5 "Friction torque of element 1";
    parameter Real T2(unit = "N.m") = 4 "Friction torque of element 2";
    parameter Real L0(unit = "N.m") = 10 "Load torque at t = 0 (rising by 1 N.m/s)";
    Real L(unit = "N.m") "Load torque";
    Real a(unit = "rad/s2") "Acceleration of the shaft";
    Real tau1(unit = "N.m"), tau2(unit = "N.m") "Friction torques";
    Real sa1(unit = "N.m"), sa2(unit = "N.m") "Path parameters of the elements' characteristics";
    Boolean start1(start = false), start2(start = false) "Element k slides forward";
    Boolean locked1(start = true), locked2(start = true) "Element k is stuck (both are, as they start)";
  equation
    L = L0 + time;
    J*a = L - tau1 - tau2;
    a = if locked1 then 0 else sa1 - T1;
    tau1 = if locked1 then sa1 else T1;
    a = if locked2 then 0 else sa2 - T2;
    tau2 = if locked2 then sa2 else T2;
    start1 = sa1 > T1;
    start2 = sa2 > T2;
    locked1 = not start1;
    locked2 = not start2;
  end TwoFrictionsOnOneShaft;

  model OnOffFromItsPre
    "Blocks.Logical.OnOffController: y = pre(y) and (u < r + b/2) or (u < r - b/2), a Boolean no when-clause assigns, with the initial equation pre(y) = pre_y_start"
    parameter Boolean pre_y_start = true "Value of pre(y) at initial time";
    parameter Real reference = 1 "Reference";
    parameter Real bandwidth = 0.2 "Bandwidth around the reference";
    Real u "Measurement";
    Boolean y "On";
  initial equation
    pre(y) = pre_y_start;
  equation
    u = 0.95 + 0.3*time;
    y = pre(y) and (u < reference + bandwidth/2) or (u < reference - bandwidth/2);
  end OnOffFromItsPre;

  model ElementOfTheOrder
    "Blocks.Continuous.CriticalDamping in Examples.InverseModel: y = x[n] with n the order that sizes x; the inverse model differentiates that equation"
    parameter Integer n = 2 "Order: the size of x";
    Real x[n](start = {0, 0}, fixed = {true, false}) "Chain of integrators";
    Real y "Input that makes the last element follow sin(time)";
  equation
    der(x[1]) = x[2];
    der(x[2]) = y;
    x[n] = sin(time);
  end ElementOfTheOrder;

  pure function reportError "Modelica.Utilities.Streams.error: no outputs, a body that fails"
    input String string "The message";
  algorithm
    assert(false, string);
  end reportError;

  function besselCoefficients "Blocks.Continuous.Internal.Filter.Utilities.BesselBaseCoefficients: the coefficients of the orders it knows, the error function for any other"
    input Integer order "Order of the filter: the size of the output";
    output Real c[order] "Coefficients";
  algorithm
    if order <= 2 then
      for i in 1:order loop
        c[i] := 1.3617*i;
      end for;
    else
      reportError("Input argument order (= " + String(order) + ") of the filter is not in the range 1..2");
    end if;
  end besselCoefficients;

  model CoefficientsOfTheOrder
    "Blocks.Examples.FilterWithDifferentiation: coefficients from a function that calls the error function in a branch the order does not take"
    parameter Integer order = 2 "Order of the filter";
    parameter Real c[order](each fixed = false) "Coefficients";
    Real x(start = 1, fixed = true);
  initial equation
    c = besselCoefficients(order);
  equation
    der(x) = -c[2]*x;
  end CoefficientsOfTheOrder;

  function checkedScale "Blocks.Continuous.Internal.Filter.Utilities.solveOneNonlinearEquation: a message that shows the values that broke the assert"
    input Real scale "Must be positive";
    input Integer call "Shown in the message";
    output Real y = scale;
  algorithm
    assert(scale > 0, "scale (= " + String(scale, significantDigits = 3) + ") is not positive in call " + String(call, minimumLength = 4) + ": " + String(scale > 0) + ", 100% sure");
  end checkedScale;

  model ScaleThatReachesZero "The scale 1 - time: the assert fails at t = 1"
    Real y;
  equation
    y = checkedScale(1 - time, 7);
  end ScaleThatReachesZero;

  connector RealOutput = output Real "A signal put on the bus";

  expandable connector Bus
    "Modelica.Blocks.Examples.BusUsage_Utilities.Interfaces.ControlBus's kind: an expandable connector that declares signals, of which a model may put only some on it"
    Real speed "Put on the bus by Sender";
    Real torque "Put on the bus by Sender";
    Real unused "Declared, put on the bus by no one: only potentially present (MLS 9.1.3)";
  end Bus;

  block Sender "Puts speed = 2 t and torque = 3 on its bus"
    RealOutput speed;
    RealOutput torque;
    Bus bus;
  equation
    speed = 2*time;
    torque = 3;
    connect(speed, bus.speed);
    connect(torque, bus.torque);
  end Sender;

  model BusSignals
    "Modelica.Blocks.Examples.BusUsage's case: the bus of Sender connected to a bus of the model, whose declared signal unused is put on it by no one"
    Sender sender;
    Bus bus;
    Real x(start = 0, fixed = true) "Integral of bus.speed: t^2";
    Real y "bus.torque times 2: 6";
  equation
    connect(sender.bus, bus);
    der(x) = bus.speed;
    y = 2*bus.torque;
  end BusSignals;

  model BusSignalUsedButNotPut
    "As BusSignals, but the equation reads bus.unused, which no one puts on the bus: not present, so the model is refused"
    Sender sender;
    Bus bus;
    Real x(start = 0, fixed = true);
  equation
    connect(sender.bus, bus);
    der(x) = bus.unused;
  end BusSignalUsedButNotPut;

  model BusSignalNotDeclared
    "Puts power on a Bus, which does not declare it: MLS 9.1.3 adds it to the bus, rumoca 0.10.2 refuses it"
    RealOutput power;
    Bus bus;
  equation
    power = 1;
    connect(power, bus.power);
  end BusSignalNotDeclared;

  model ChargingRC "A resistor charging a capacitance through an effective capacitance (as the MSL's transistors' cbc)"
    parameter Real C(unit = "F") "Capacitance";
    parameter Real R(unit = "Ohm") = 1 "Resistance";
    Real u(unit = "V") "Source voltage";
    Real v(unit = "V", start = 0) "Capacitor voltage";
    Real i(unit = "A") "Current";
    Real c(unit = "F") "Effective capacitance, 2 C";
  equation
    c = 2 * C;
    i = c * der(v);
    u - v = R * i;
  end ChargingRC;

  model EvaluatedZeroCapacitance
    "An Evaluate = true capacitance of 0 (the MSL's HeatingNPN_NORGate): the capacitor is an open circuit, v = u"
    parameter Real CapVal(unit = "F") = 0 "Value of the capacitances" annotation(Evaluate = true);
    final parameter Real k = 3 "A final parameter: stays a parameter";
    ChargingRC rc(final C = CapVal, u = k * sin(time));
  end EvaluatedZeroCapacitance;

  model TunableZeroCapacitance "The same with a tunable capacitance of 0: der(v) undetermined"
    parameter Real CapVal(unit = "F") = 0 "Value of the capacitances";
    ChargingRC rc(final C = CapVal, u = sin(time));
  end TunableZeroCapacitance;

end MslNeedsTests;
