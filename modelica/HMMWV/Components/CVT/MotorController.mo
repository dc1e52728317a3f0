within HMMWV.Components.CVT;
block MotorController "Motor controller (Table 6): PI, radius-rate error [m/s] -> armature voltage [V]"
  HMMWV.Interfaces.RealInput v_ref(unit="m/s") "Radius-rate demand";
  HMMWV.Interfaces.RealInput v(unit="m/s") "Measured radius rate";
  HMMWV.Interfaces.RealOutput V(unit="V") "Armature voltage (limited)";
  parameter Real Kp(unit="V.s/m") = 50 "Proportional gain, Table 6 (V per m/s)"
    annotation(Dialog(group="Gains (Table 6)"));
  parameter Real Ki(unit="V/m") = 175 "Integral gain, Table 6 (V per m)"
    annotation(Dialog(group="Gains (Table 6)"));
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
  u = Kp*e + x;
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
<p>The voltage is limited to +-24 V; back-calculation anti-windup with <code>T_aw</code> = 50 ms.
<code>sign_plant</code> = -1 because the radius decreases when the motor turns positive.</p>
<p>Closed-loop poles of the cascade (linear, driver pulley): about -3.8, -31 and -390 rad/s (the
slow pole nearly cancels the PI zero at -Ki/Kp = -3.5 rad/s and leaves a small tail). The
fastest pole is set by the motor's own mechanical time constant (4 ms), not by the controller.</p>
</html>"));
end MotorController;
