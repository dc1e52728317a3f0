within HMMWV.Components.CVT;
block MotorController "Motor controller (Table 6): PI with back-emf feedforward, radius-rate error [m/s] -> armature voltage [V]"
  HMMWV.Interfaces.RealInput v_ref(unit="m/s") "Radius-rate demand";
  HMMWV.Interfaces.RealInput v(unit="m/s") "Measured radius rate";
  HMMWV.Interfaces.RealOutput V(unit="V") "Armature voltage (limited)";
  parameter Real Kp(unit="V.s/m") = 50 "Proportional gain, Table 6 (V per m/s)"
    annotation(Dialog(group="Gains (Table 6)"));
  parameter Real Ki(unit="V/m") = 175 "Integral gain, Table 6 (V per m)"
    annotation(Dialog(group="Gains (Table 6)"));
  parameter Real K_ff(unit="V.s/m") = 0 "Back-EMF feedforward: voltage per m/s of rate demand (0: pure PI)"
    annotation(Dialog(group="Feedforward"));
  parameter Real V_max(unit="V") = 24 "Supply voltage limit"
    annotation(Dialog(group="Limits"));
  parameter Real T_aw(unit="s") = 0.05 "Anti-windup (back-calculation) time constant"
    annotation(Dialog(group="Limits"));
  parameter Real sign_plant(unit="1") = -1 "Sign of d(radius)/d(motor angle) (+1 or -1)"
    annotation(Dialog(group="Plant"));
  parameter Real x_start(unit="V") = 0 "Initial integrator value"
    annotation(Dialog(group="Initialization"));
  Real e(unit="m/s") "Rate error";
  Real u(unit="V") "Unlimited controller output (in the plant's positive direction)";
  Real x(unit="V", start=x_start, fixed=true) "Integrator state";
equation
  e = v_ref - v;
  u = Kp*e + x + K_ff*v_ref;
  V = noEvent(min(max(sign_plant*u, -V_max), V_max));
  der(x) = Ki*e + (sign_plant*V - u)/T_aw;
  annotation(Documentation(info="<html>
<p>Inner loop of Figure 11 (\"position tracking control for DC motor\"). Table 6 gives Kp = 50,
Ki = 175, Kd = 0 without units; here the input is the error of the radius <i>rate</i> in m/s
(the demand of <code>RadiusController</code> minus the measured rate, which is the motor speed
scaled by the screw and linkage kinematics) and the output is the armature voltage, so
<code>Kp</code> is in V.s/m and <code>Ki</code> in V/m. Because it integrates a rate error, the
integrator carries the voltage that holds the linkage against gravity and gives the cascade zero
steady-state radius error.</p>
<p><b>Back-emf feedforward</b> (not in Table 6; <code>K_ff</code>, set by
<code>PulleyActuator</code> to <code>K_e n/c_R</code>, 142.5 V.s/m on the driver and 106.9 V.s/m
on the driven pulley): the voltage that turns the unloaded motor at the demanded rate is added
to the PI output, <code>u = Kp e + x + K_ff v_ref</code>. Without it the integrator has to carry
the back-emf of every slew (up to about 21 V at the 0.15 m/s rate limit); when the demand drops
that stored voltage can only be removed by running past the target, so the radius overshot
(4.3 % of a step) and, with a target on an end stop (the ratio limits 0.61 and 3.10 put both
radii on their stops), the linkage hit the stop and the motor stalled against it at up to 11 V
(22 A) for several seconds, the stop holding the integrator wound up (release time constant
about 2 s), with the radius 0.15 mm beyond its range. With the feedforward the integrator only
carries the gravity-holding voltage, a step is followed without overshoot (below 0.01 %) and the
end stops are not touched (found by <code>tests/test_vehicle_components.py</code>).</p>
<p>The voltage is limited to +-24 V; back-calculation anti-windup with <code>T_aw</code> = 50 ms.
The limit is reached for a few milliseconds at the start of a large step (the rate demand jumps
to its 0.15 m/s limit). <code>sign_plant</code> = -1 because the radius decreases when the motor
turns positive.</p>
<p>Closed-loop poles of the cascade (linear, driver pulley): about -0.91, -86 and -588 rad/s
(driven: -1.1, -85, -647). The slow pole is almost cancelled by a zero of the loop and leaves
no visible tail; the fastest is the motor's mechanical mode (4 ms open loop) stiffened by the
feedback. An explicit fixed-step solver needs steps below about 4 ms for it (the Rosenbrock
default is not limited by it).</p>
</html>"));
end MotorController;
