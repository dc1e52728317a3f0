within HMMWV.Components.CVT;
block RadiusController "Pulley radius controller (Table 6): PD, radius error [m] -> radius-rate demand [m/s]"
  HMMWV.Interfaces.RealInput R_ref(unit="m") "Wanted radius";
  HMMWV.Interfaces.RealInput R(unit="m") "Measured radius";
  HMMWV.Interfaces.RealInput R_rate(unit="m/s") "Measured radius rate";
  HMMWV.Interfaces.RealOutput v_ref(unit="m/s") "Radius-rate demand to the motor controller";
  parameter Real Kp(unit="1/s") = 150 "Proportional gain, Table 6 (per second: m/s of rate per m of error)"
    annotation(Dialog(group="Gains (Table 6)"));
  parameter Real Kd(unit="1") = 1 "Derivative gain, Table 6, on the measured radius rate"
    annotation(Dialog(group="Gains (Table 6)"));
  parameter Real v_max(unit="m/s") = 0.15 "Limit of the radius-rate demand (motor speed limit)"
    annotation(Dialog(group="Limits"));
  Real e(unit="m") "Radius error";
equation
  e = R_ref - R;
  v_ref = noEvent(min(max(Kp*e - Kd*R_rate, -v_max), v_max));
  annotation(Documentation(info="<html>
<p>Outer loop of Figure 11. Table 6 gives Kp = 150, Ki = 0, Kd = 1 without units; here they act
in SI units: the error is the radius error in m and the output is a radius-<i>rate</i> demand in
m/s, so <code>Kp</code> is in 1/s and <code>Kd</code> is dimensionless. The derivative acts on the
measured radius rate (derivative on measurement), because the reference is computed from FMU
inputs that cannot be differentiated. <code>Ki = 0</code>, so no integrator state. The demand is
limited to <code>v_max</code> = 0.15 m/s, below what the motor reaches at 24 V (0.17 m/s on the
driver, 0.22 m/s on the driven pulley), so large ratio changes slew at a constant rate instead
of winding up the motor controller.</p>
<p>With an ideal rate loop this gives the radius bandwidth <code>Kp/(1 + Kd)</code> = 75 rad/s. The
integral action comes from the motor controller. Settling (2 %) of the whole cascade,
simulated in <code>Examples.CVTActuatorStep</code>: 0.05 s for a small step of the stroke
(0.5 -> 0.48), 0.12-0.17 s for the radii and 0.15 s for the ratio in the step 3.10 -> 1.25,
no overshoot (below 0.01 %); the armature voltage reaches the 24 V limit for about 4 ms at the
start of the large step (back-emf feedforward in <code>MotorController</code>).</p>
</html>"));
end RadiusController;
