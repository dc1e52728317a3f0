within;
package IndexReductionTests "Models of index > 1 for the exporter's index reduction, each with a closed-form or an independent solution"
  model RigidInertias "Two inertias joined rigidly (index 2): one speed state, J = J1 + J2"
    parameter Real J1(unit = "kg.m2") = 2 "Inertia 1";
    parameter Real J2(unit = "kg.m2") = 3 "Inertia 2";
    parameter Real tau_drive(unit = "N.m") = 1 "Torque driving inertia 1";
    Real w1(unit = "rad/s", start = 0, fixed = true) "Speed of inertia 1";
    Real w2(unit = "rad/s", start = 0, fixed = true) "Speed of inertia 2";
    Real tau(unit = "N.m") "Torque in the joint";
  equation
    J1 * der(w1) = tau_drive - tau;
    J2 * der(w2) = tau;
    w1 = w2;
    annotation(Documentation(info = "<html><p>w1 = w2 = tau_drive t / (J1 + J2); the joint
    carries tau = J2 tau_drive / (J1 + J2).  Both speeds have fixed start values, which agree.</p></html>"));
  end RigidInertias;

  model RigidInertiasAngles "Two inertias joined rigidly by their angles (index 3)"
    parameter Real J1(unit = "kg.m2") = 2 "Inertia 1";
    parameter Real J2(unit = "kg.m2") = 3 "Inertia 2";
    parameter Real tau_drive(unit = "N.m") = 1 "Torque driving inertia 1";
    Real phi1(unit = "rad", start = 0, fixed = true) "Angle of inertia 1";
    Real phi2(unit = "rad", start = 0, fixed = true) "Angle of inertia 2";
    Real w1(unit = "rad/s", start = 0, fixed = true) "Speed of inertia 1";
    Real w2(unit = "rad/s", start = 0, fixed = true) "Speed of inertia 2";
    Real tau(unit = "N.m") "Torque in the joint";
  equation
    der(phi1) = w1;
    der(phi2) = w2;
    J1 * der(w1) = tau_drive - tau;
    J2 * der(w2) = tau;
    phi1 = phi2;
    annotation(Documentation(info = "<html><p>The joint on the angles (the MSL formulation)
    is differentiated twice: phi = tau_drive t^2 / (2 (J1 + J2)).</p></html>"));
  end RigidInertiasAngles;

  model GearedInertias "An inertia drives another through a gear of this project's library: reflected inertia J1 + J2 / i^2"
    parameter Real tau_drive(unit = "N.m") = 10 "Torque driving inertia 1";
    HMMWV.Sources.Torque source "Drives inertia 1";
    HMMWV.Components.Mechanics.Inertia inertia1(J = 0.5) "Input inertia";
    HMMWV.Components.Mechanics.IdealGear gear(i = 4.1) "Reduction w1/w2 = i";
    HMMWV.Components.Mechanics.Inertia inertia2(J = 3) "Output inertia";
  equation
    source.tau = tau_drive;
    connect(source.flange, inertia1.flange_a);
    connect(inertia1.flange_b, gear.flange_a);
    connect(gear.flange_b, inertia2.flange_a);
    annotation(Documentation(info = "<html><p>Inertia - IdealGear - Inertia of
    HMMWV.Components.Mechanics, connected rigidly, without a compliance:
    w1 = tau_drive t / (J1 + J2 / i^2), w2 = w1 / i.</p></html>"));
  end GearedInertias;

  model GearedInertiasOutputState "GearedInertias with the output speed preferred as the state"
    extends GearedInertias(inertia2(w(stateSelect = StateSelect.prefer)));
    annotation(Documentation(info = "<html><p>Same solution; stateSelect makes inertia2.w the
    state instead of inertia1.w.</p></html>"));
  end GearedInertiasOutputState;

  model GearTrain "Three inertias rigidly coupled by two gears: J1 + J2 / i1^2 + J3 / (i1 i2)^2"
    parameter Real tau_drive(unit = "N.m") = 10 "Torque driving inertia 1";
    HMMWV.Sources.Torque source "Drives inertia 1";
    HMMWV.Components.Mechanics.Inertia inertia1(J = 0.2) "Input inertia";
    HMMWV.Components.Mechanics.IdealGear gear1(i = 3) "First reduction";
    HMMWV.Components.Mechanics.Inertia inertia2(J = 0.5) "Intermediate inertia";
    HMMWV.Components.Mechanics.IdealGear gear2(i = 2) "Second reduction";
    HMMWV.Components.Mechanics.Inertia inertia3(J = 4) "Output inertia";
  equation
    source.tau = tau_drive;
    connect(source.flange, inertia1.flange_a);
    connect(inertia1.flange_b, gear1.flange_a);
    connect(gear1.flange_b, inertia2.flange_a);
    connect(inertia2.flange_b, gear2.flange_a);
    connect(gear2.flange_b, inertia3.flange_a);
    annotation(Documentation(info = "<html><p>w1 = tau_drive t / (J1 + J2 / i1^2 + J3 / (i1 i2)^2),
    w2 = w1 / i1, w3 = w2 / i2.</p></html>"));
  end GearTrain;

  model VariableRatio "Two inertias coupled by a gear whose ratio changes with time: kinetic energy is conserved"
    parameter Real r0(unit = "1") = 2 "Ratio at t = 0";
    parameter Real dr(unit = "1") = 1 "Amplitude of the ratio's variation";
    HMMWV.Components.Mechanics.Inertia inertia1(J = 0.5, w_start = 2) "Input inertia, w1 = r w2";
    HMMWV.Components.Mechanics.VariableGear gear "Ratio r(t) = r0 + dr sin(t)";
    HMMWV.Components.Mechanics.Inertia inertia2(J = 3, w_start = 1) "Output inertia";
  equation
    gear.ratio_in = r0 + dr * sin(time);
    connect(inertia1.flange_b, gear.flange_a);
    connect(gear.flange_b, inertia2.flange_a);
    annotation(Documentation(info = "<html><p>The ideal gear does no work, so
    (J2 + r^2 J1) w2^2 / 2 is constant: w2 = w2(0) sqrt((J2 + r0^2 J1) / (J2 + r^2 J1)).  The
    derivative of the constraint w1 = r w2 holds der(r) = dr cos(t).</p></html>"));
  end VariableRatio;

  model ShiftedGear "Two inertias joined by a gear whose ratio a when-clause switches at t = 1"
    parameter Real J1(unit = "kg.m2") = 1 "Input inertia";
    parameter Real J2(unit = "kg.m2") = 3 "Output inertia";
    parameter Real tau_drive(unit = "N.m") = 1 "Torque driving inertia 1";
    parameter Real ratios[2](each unit = "1") = {2, 4} "Ratio w1/w2 of each gear";
    Integer gear(start = 1, fixed = true) "Gear engaged";
    Real w1(unit = "rad/s", start = 0, fixed = true) "Speed of inertia 1";
    Real w2(unit = "rad/s", start = 0, fixed = true) "Speed of inertia 2";
    Real tau(unit = "N.m") "Torque on the gear's input";
  equation
    when time > 1 then
      gear = 2;
    end when;
    J1 * der(w1) = tau_drive - tau;
    J2 * der(w2) = ratios[gear] * tau;
    w1 = ratios[gear] * w2;
    annotation(Documentation(info = "<html><p>The ratio is constant between events, so its
    derivative is 0.  At the shift the state w1 keeps its value and w2 jumps to w1 / 4 (the
    exporter re-initialises no state): w1 = tau_drive t / (J1 + J2 / 4) before, and grows by
    tau_drive / (J1 + J2 / 16) per second after.</p></html>"));
  end ShiftedGear;

  model RollingWheel "A wheel rolling without slip drives a mass: v = r w (index 2)"
    parameter Real m(unit = "kg") = 100 "Mass";
    parameter Real J(unit = "kg.m2") = 2 "Wheel inertia";
    parameter Real r(unit = "m") = 0.5 "Wheel radius";
    parameter Real tau_drive(unit = "N.m") = 50 "Torque on the wheel";
    Real v(unit = "m/s", start = 0) "Speed of the mass";
    Real w(unit = "rad/s", start = 0, fixed = true) "Speed of the wheel";
    Real F(unit = "N") "Traction force";
  equation
    m * der(v) = F;
    J * der(w) = tau_drive - r * F;
    v = r * w;
    annotation(Documentation(info = "<html><p>v = tau_drive r t / (m r^2 + J).  The wheel's
    speed has the fixed start value, so it is the state, though v is declared first.</p></html>"));
  end RollingWheel;

  model RigidInertiasNever "RigidInertias with stateSelect = never on the speed of inertia 1"
    extends RigidInertias(w1(stateSelect = StateSelect.never));
    annotation(Documentation(info = "<html><p>The same solution, with w2 as the state.</p></html>"));
  end RigidInertiasNever;

  model RelativeSpringDamper "Two free inertias and a spring-damper written with relative angles (the MSL style), relative states preferred"
    parameter Real J1(unit = "kg.m2") = 1 "Inertia 1";
    parameter Real J2(unit = "kg.m2") = 2 "Inertia 2";
    parameter Real c(unit = "N.m/rad") = 100 "Stiffness";
    parameter Real d(unit = "N.m.s/rad") = 2 "Damping";
    parameter Real phi_rel0(unit = "rad") = 0.1 "Initial twist";
    Real phi1(unit = "rad", start = 0, fixed = true) "Angle of inertia 1";
    Real w1(unit = "rad/s", start = 0, fixed = true) "Speed of inertia 1";
    Real phi2(unit = "rad", start = phi_rel0, fixed = true) "Angle of inertia 2";
    Real w2(unit = "rad/s", start = 0, fixed = true) "Speed of inertia 2";
    Real phi_rel(unit = "rad", start = phi_rel0, stateSelect = StateSelect.prefer) "Twist phi2 - phi1";
    Real w_rel(unit = "rad/s", start = 0, stateSelect = StateSelect.prefer) "Twist rate";
    Real a_rel(unit = "rad/s2") "Twist acceleration";
    Real tau(unit = "N.m") "Torque of the spring-damper on inertia 1";
  equation
    der(phi1) = w1;
    der(phi2) = w2;
    J1 * der(w1) = tau;
    J2 * der(w2) = -tau;
    phi_rel = phi2 - phi1;
    w_rel = der(phi_rel);
    a_rel = der(w_rel);
    tau = c * phi_rel + d * w_rel;
    annotation(Documentation(info = "<html><p>Index 3: the relative and the absolute angles
    are all written as states.  The twist obeys J_r phi_rel'' + d phi_rel' + c phi_rel = 0
    with J_r = J1 J2 / (J1 + J2); the angular momentum J1 w1 + J2 w2 stays 0.  With
    stateSelect = prefer the states are phi_rel, w_rel and one inertia's angle and speed.</p></html>"));
  end RelativeSpringDamper;

  model RelativeSpringDamperDefault "RelativeSpringDamper without stateSelect: the absolute angles and speeds are the states"
    parameter Real J1(unit = "kg.m2") = 1 "Inertia 1";
    parameter Real J2(unit = "kg.m2") = 2 "Inertia 2";
    parameter Real c(unit = "N.m/rad") = 100 "Stiffness";
    parameter Real d(unit = "N.m.s/rad") = 2 "Damping";
    parameter Real phi_rel0(unit = "rad") = 0.1 "Initial twist";
    Real phi1(unit = "rad", start = 0, fixed = true) "Angle of inertia 1";
    Real w1(unit = "rad/s", start = 0, fixed = true) "Speed of inertia 1";
    Real phi2(unit = "rad", start = phi_rel0, fixed = true) "Angle of inertia 2";
    Real w2(unit = "rad/s", start = 0, fixed = true) "Speed of inertia 2";
    Real phi_rel(unit = "rad", start = phi_rel0) "Twist phi2 - phi1";
    Real w_rel(unit = "rad/s", start = 0) "Twist rate";
    Real a_rel(unit = "rad/s2") "Twist acceleration";
    Real tau(unit = "N.m") "Torque of the spring-damper on inertia 1";
  equation
    der(phi1) = w1;
    der(phi2) = w2;
    J1 * der(w1) = tau;
    J2 * der(w2) = -tau;
    phi_rel = phi2 - phi1;
    w_rel = der(phi_rel);
    a_rel = der(w_rel);
    tau = c * phi_rel + d * w_rel;
    annotation(Documentation(info = "<html><p>The same solution as RelativeSpringDamper; by the
    default rule (fixed start values, then declaration order) the states are phi1, w1, phi2,
    w2.</p></html>"));
  end RelativeSpringDamperDefault;

  model Pendulum "Planar pendulum in Cartesian coordinates (index 3)"
    parameter Real L(unit = "m") = 1 "Length of the rod";
    parameter Real m(unit = "kg") = 1 "Mass";
    parameter Real g(unit = "m/s2") = 9.81 "Gravity";
    parameter Real phi0(unit = "rad") = 1 "Angle from the vertical at release, at rest";
    Real x(unit = "m", start = L * sin(phi0), fixed = true) "Horizontal position";
    Real y(unit = "m", start = -L * cos(phi0), fixed = true) "Vertical position (up)";
    Real vx(unit = "m/s", start = 0, fixed = true) "Horizontal velocity";
    Real vy(unit = "m/s", start = 0, fixed = true) "Vertical velocity";
    Real F(unit = "N") "Tension of the rod";
    Real energy(unit = "J") "Kinetic plus potential energy";
  equation
    der(x) = vx;
    der(y) = vy;
    m * der(vx) = -F * x / L;
    m * der(vy) = -F * y / L - m * g;
    x ^ 2 + y ^ 2 = L ^ 2;
    energy = m * g * y + m * (vx ^ 2 + vy ^ 2) / 2;
    annotation(Documentation(info = "<html><p>Index 3: the length constraint is differentiated
    twice.  The states are x and vx (singular where the rod is horizontal, never reached from
    phi0 = 1 rad); energy is conserved.</p></html>"));
  end Pendulum;

  model PendulumAngle "The pendulum reduced by hand: the angle as the state"
    parameter Real L(unit = "m") = 1 "Length of the rod";
    parameter Real m(unit = "kg") = 1 "Mass";
    parameter Real g(unit = "m/s2") = 9.81 "Gravity";
    parameter Real phi0(unit = "rad") = 1 "Angle from the vertical at release, at rest";
    Real phi(unit = "rad", start = phi0, fixed = true) "Angle from the vertical";
    Real w(unit = "rad/s", start = 0, fixed = true) "Angular speed";
    Real x(unit = "m") "Horizontal position";
    Real y(unit = "m") "Vertical position (up)";
    Real F(unit = "N") "Tension of the rod";
  equation
    der(phi) = w;
    L * der(w) = -g * sin(phi);
    x = L * sin(phi);
    y = -L * cos(phi);
    F = m * (g * cos(phi) + L * w ^ 2);
    annotation(Documentation(info = "<html><p>The reference for Pendulum (index 1).</p></html>"));
  end PendulumAngle;

  model PendulumVerticalStates "The pendulum with y and vy preferred as states: singular at the bottom"
    extends Pendulum(y(stateSelect = StateSelect.prefer), vy(stateSelect = StateSelect.prefer));
    annotation(Documentation(info = "<html><p>With the states y, vy the position x is the
    solution of x^2 = L^2 - y^2, which loses its sign at the bottom (x = 0): a static choice
    cannot pass it, and the FMU stops with an error as the pendulum gets there.</p></html>"));
  end PendulumVerticalStates;

  model PendulumInitialEquations "The pendulum initialised by equations on a variable that is not a state"
    parameter Real L(unit = "m") = 1 "Length of the rod";
    parameter Real m(unit = "kg") = 1 "Mass";
    parameter Real g(unit = "m/s2") = 9.81 "Gravity";
    parameter Real phi0(unit = "rad") = 1 "Angle from the vertical at release, at rest";
    Real x(unit = "m", start = 0.5) "Horizontal position (the start value picks the branch x > 0)";
    Real y(unit = "m") "Vertical position (up)";
    Real vx(unit = "m/s") "Horizontal velocity";
    Real vy(unit = "m/s") "Vertical velocity";
    Real F(unit = "N") "Tension of the rod";
  initial equation
    y = -L * cos(phi0);
    vy = 0;
  equation
    der(x) = vx;
    der(y) = vy;
    m * der(vx) = -F * x / L;
    m * der(vy) = -F * y / L - m * g;
    x ^ 2 + y ^ 2 = L ^ 2;
    annotation(Documentation(info = "<html><p>The initial equations fix y and vy, which index
    reduction makes dummy states; the initialization solves the constraints for the states x,
    vx: x = L sin(phi0), vx = 0, as in Pendulum.</p></html>"));
  end PendulumInitialEquations;

  function lift "Cam profile: the follower's height over the cam's position"
    input Real x "Cam position";
    output Real y "Follower height";
  algorithm
    y := 0.5 * x ^ 2 + 0.2 * x ^ 3;
    annotation(derivative = liftDer, Documentation(info = "<html><p>A polynomial profile with a
    derivative annotation.</p></html>"));
  end lift;

  function liftDer "Derivative of the cam profile (inlined when differentiated: no annotation)"
    input Real x "Cam position";
    input Real dx "Derivative of the cam position";
    output Real dy "Derivative of the follower height";
  protected
    Real slope "dy/dx";
  algorithm
    slope := x + 0.6 * x ^ 2;
    dy := slope * dx;
    annotation(Documentation(info = "<html><p>dy = (x + 0.6 x^2) dx.</p></html>"));
  end liftDer;

  model Cam "A cam on a spring lifts a follower against gravity: a constraint through a function (index 3)"
    parameter Real m1(unit = "kg") = 1 "Mass of the cam";
    parameter Real m2(unit = "kg") = 0.5 "Mass of the follower";
    parameter Real k(unit = "N/m") = 20 "Spring on the cam";
    parameter Real g(unit = "m/s2") = 9.81 "Gravity";
    Real x1(unit = "m", start = 0.6, fixed = true) "Cam position";
    Real v1(unit = "m/s", start = 0, fixed = true) "Cam velocity";
    Real x2(unit = "m", start = lift(0.6)) "Follower height";
    Real v2(unit = "m/s", start = 0) "Follower velocity";
    Real lambda(unit = "N") "Contact force";
    Real energy(unit = "J") "Kinetic plus potential energy";
  equation
    der(x1) = v1;
    der(x2) = v2;
    m1 * der(v1) = -k * x1 - lambda * liftDer(x1, 1.0);
    m2 * der(v2) = lambda - m2 * g;
    x2 = lift(x1);
    energy = m1 * v1 ^ 2 / 2 + m2 * v2 ^ 2 / 2 + k * x1 ^ 2 / 2 + m2 * g * x2;
    annotation(Documentation(info = "<html><p>The constraint x2 = lift(x1) is differentiated
    twice: through lift's derivative annotation, then by inlining liftDer.  Energy is
    conserved; CamReduced is the same system by hand.</p></html>"));
  end Cam;

  model CamReduced "The cam reduced by hand to its one coordinate x1 (Lagrange)"
    parameter Real m1(unit = "kg") = 1 "Mass of the cam";
    parameter Real m2(unit = "kg") = 0.5 "Mass of the follower";
    parameter Real k(unit = "N/m") = 20 "Spring on the cam";
    parameter Real g(unit = "m/s2") = 9.81 "Gravity";
    Real x1(unit = "m", start = 0.6, fixed = true) "Cam position";
    Real v1(unit = "m/s", start = 0, fixed = true) "Cam velocity";
    Real x2(unit = "m") "Follower height";
    Real slope(unit = "1") "lift'(x1)";
    Real curvature(unit = "1/m") "lift''(x1)";
  equation
    slope = x1 + 0.6 * x1 ^ 2;
    curvature = 1 + 1.2 * x1;
    x2 = 0.5 * x1 ^ 2 + 0.2 * x1 ^ 3;
    der(x1) = v1;
    (m1 + m2 * slope ^ 2) * der(v1) = -k * x1 - m2 * slope * (curvature * v1 ^ 2 + g);
    annotation(Documentation(info = "<html><p>(m1 + m2 h'^2) x1'' + m2 h' h'' x1'^2 = -k x1 -
    m2 g h' for the follower height h(x1).</p></html>"));
  end CamReduced;

  function profile "Cam profile with two outputs: the slope first, the height second"
    input Real x "Cam position";
    output Real slope "dy/dx";
    output Real y "Follower height";
  algorithm
    slope := x + 0.6 * x ^ 2;
    y := 0.5 * x ^ 2 + 0.2 * x ^ 3;
    annotation(derivative = profileDer, Documentation(info = "<html><p>lift and its slope in
    one function; the derivative function has an output for each.</p></html>"));
  end profile;

  function profileDer "Derivative of profile (inlined when differentiated: no annotation)"
    input Real x "Cam position";
    input Real dx "Derivative of the cam position";
    output Real dslope "Derivative of the slope";
    output Real dy "Derivative of the follower height";
  algorithm
    dslope := (1 + 1.2 * x) * dx;
    dy := (x + 0.6 * x ^ 2) * dx;
    annotation(Documentation(info = "<html><p>The outputs in the order of profile's.</p></html>"));
  end profileDer;

  model CamTwoOutputs "Cam with its constraint on the second output of a function"
    parameter Real m1(unit = "kg") = 1 "Mass of the cam";
    parameter Real m2(unit = "kg") = 0.5 "Mass of the follower";
    parameter Real k(unit = "N/m") = 20 "Spring on the cam";
    parameter Real g(unit = "m/s2") = 9.81 "Gravity";
    Real x1(unit = "m", start = 0.6, fixed = true) "Cam position";
    Real v1(unit = "m/s", start = 0, fixed = true) "Cam velocity";
    Real x2(unit = "m", start = lift(0.6)) "Follower height";
    Real v2(unit = "m/s", start = 0) "Follower velocity";
    Real slope(unit = "1") "lift'(x1)";
    Real lambda(unit = "N") "Contact force";
  equation
    der(x1) = v1;
    der(x2) = v2;
    m1 * der(v1) = -k * x1 - lambda * slope;
    m2 * der(v2) = lambda - m2 * g;
    (slope, x2) = profile(x1);
    annotation(Documentation(info = "<html><p>Cam, with x2 the second output of profile: the
    constraint is differentiated through the second output of profileDer (the annotation),
    then by inlining profileDer's second output.  The same motion as CamReduced.</p></html>"));
  end CamTwoOutputs;

  model InconsistentStart "Two inertias joined rigidly, with fixed start speeds that disagree"
    extends RigidInertias(w2(start = 1));
    annotation(Documentation(info = "<html><p>w2 is no state after index reduction, and its fixed
    start value 1 contradicts w1 = w2 = 0: initialization fails with a message.</p></html>"));
  end InconsistentStart;

  model GearedStartSpeeds "GearedInertias started at speeds that agree with the gear"
    extends GearedInertias(inertia1(w_start = 41), inertia2(w_start = 10));
    annotation(Documentation(info = "<html><p>w1(0) = 41 = i w2(0): consistent.</p></html>"));
  end GearedStartSpeeds;

  model AlwaysConflict "Two inertias joined rigidly, both with stateSelect = always"
    extends RigidInertias(w1(stateSelect = StateSelect.always), w2(stateSelect = StateSelect.always));
    annotation(Documentation(info = "<html><p>Only one can be a state: the exporter warns about
    the other.</p></html>"));
  end AlwaysConflict;

  function loopedLift "A profile computed by a loop, without a derivative annotation"
    input Real x "Position";
    output Real y "Height";
  protected
    Real term "x^k";
  algorithm
    y := 0;
    term := x;
    for k in 2:3 loop
      term := term * x;
      y := y + term / k;
    end for;
    annotation(Documentation(info = "<html><p>x^2/2 + x^3/3, by a loop: the exporter cannot
    differentiate it.</p></html>"));
  end loopedLift;

  model UndifferentiableConstraint "A constraint through a function the exporter cannot differentiate"
    Real x1(start = 0.5, fixed = true) "Position 1";
    Real x2(start = 0) "Position 2";
    Real f "Force";
  equation
    der(x1) = -f;
    der(x2) = f;
    x2 = loopedLift(x1);
    annotation(Documentation(info = "<html><p>For the error test.</p></html>"));
  end UndifferentiableConstraint;

  model InputConstraint "A state constrained to an input: its derivative would be needed"
    input Real u "Prescribed position";
    Real x(start = 0, fixed = true) "Position";
    Real v(start = 0, fixed = true) "Velocity";
    Real f "Force";
  equation
    der(x) = v;
    der(v) = f;
    x = u;
    annotation(Documentation(info = "<html><p>For the error test.</p></html>"));
  end InputConstraint;

  model OverAndUnderDetermined "Balanced, but y is given twice and z not at all"
    Real x(start = 1, fixed = true) "State";
    Real y "Given twice";
    Real z "Given by nothing";
  equation
    der(x) = -x;
    y = 1;
    y = 2 * x;
    annotation(Documentation(info = "<html><p>For the error test: no differentiation can make it
    regular.</p></html>"));
  end OverAndUnderDetermined;
  model IndependentPartsOfALevel
    "Two parts of one level of the dummy derivative selection: one whose Jacobian depends on the solution, and aliases of different nominal values (the MSL's Thermal GenerationOfFMUs)"
    parameter Real C = 2 "Heat capacity";
    Real x1(start = 1, fixed = true) "x1 (1 + x1) = 2 exp(-t)";
    Real x2 "x1^2";
    Real T(start = 300, fixed = true, nominal = 300) "290 + 10 exp(-t/C)";
    Real y "T as a signal, of nominal value 1";
    Real dy "der(y), as the MSL's signal adaptors ask for it";
  equation
    der(x1) + der(x2) = -x1 - x2;
    x2 = x1^2;
    C * der(T) = 290 - T;
    y = T;
    dy = der(y);
  end IndependentPartsOfALevel;

  annotation(Documentation(info = "<html><p>Built by tests/test_index_reduction.py with
  modelica/ on MODELICAPATH (some models use the HMMWV library).</p></html>"));
end IndexReductionTests;
