within HMMWV.Components.Mechanics;
partial model PartialGear "Massless gear with ratio w_a/w_b and an efficiency"
  extends HMMWV.Interfaces.PartialTwoFlanges;
  parameter Real eta(unit="1", min=0.1, max=1) = 1 "Mesh efficiency (the paper models none)"
    annotation(Dialog(group="Losses"));
  parameter Real w_loss_reg(unit="rad/s") = 1e-3 "Speed of flange_a below which the direction of the loss is regularised (stiction of the mesh friction)"
    annotation(Dialog(group="Numerics"));
  Real ratio(unit="1") "Transmission ratio w_a/w_b";
  Real efficiency(unit="1") "Efficiency of the power transfer (eta, or a law of the extending model)";
  Real power_a(unit="W") "Power flowing in at flange_a";
  Real direction(unit="1") "Direction of the power flow, sign(flange_a.w flange_a.tau) regularised in the speed";
  Real P_loss(unit="W") "Power dissipated in the gear, flange_a.w flange_a.tau + flange_b.w flange_b.tau";
equation
  flange_a.w = ratio*flange_b.w;
  power_a = flange_a.w*flange_a.tau;
  direction = tanh(flange_a.w/w_loss_reg)*noEvent(if flange_a.tau >= 0 then 1 else -1);
  flange_b.tau = -ratio*flange_a.tau*(1 - direction*noEvent(if direction >= 0 then 1 - efficiency else 1/efficiency - 1));
  P_loss = flange_a.w*flange_a.tau + flange_b.w*flange_b.tau;
  annotation(Documentation(info="<html>
<p>Kinematics <code>w_a = ratio w_b</code>; torques <code>tau_b = -efficiency ratio tau_a</code> when
power flows from a to b and <code>tau_b = -ratio tau_a / efficiency</code> in overrun, so the loss
<code>P_loss = (1 - efficiency) |power|</code> is never negative. <code>efficiency</code> is the
parameter <code>eta</code> for the fixed and shift-ramped gears and a ratio-dependent law for the
CVT variator (<code>Components.CVT.Variator</code>). With the default <code>eta = 1</code> (the paper
has no gear losses) the gear is ideal.</p>
<p>The mesh loss is friction in the tooth contacts and acts against their sliding, so which of
the two laws holds follows the direction of the power flow, <code>sign(w_a tau_a)</code>. That
sign is continuous through <code>tau_a = 0</code> (the torque is then zero on both sides), but
not through <code>w_a = 0</code> under load: there the output torque would jump by
<code>ratio tau_a (1/efficiency - efficiency)</code>. A shaft held near standstill by a brake
(a vehicle held on a grade, its transmission pushing) can then find its equilibrium at that
jump: the shaft chatters across <code>w = 0</code> and an error-controlled integrator resolves
every crossing (the hmmwv Vehicle on 3 % with 500 kg took about 11 700 steps per 10 ms, its
front axle at <code>w = 0 &plusmn; 1e-6</code> rad/s). A real gear at standstill sticks: its
friction takes whatever value within the loss that holds it, as a Coulomb friction does. The
direction is therefore regularised like the friction of <code>Brake</code>,
<code>direction = tanh(w_a/w_loss_reg) sign(tau_a)</code>, and
<code>tau_b = -ratio tau_a (1 - direction (1 - efficiency))</code> for <code>direction &gt;= 0</code>,
<code>-ratio tau_a (1 - direction (1/efficiency - 1))</code> otherwise: continuous in speed and
torque, equal to the two laws to rounding above <code>|w_a| = 19 w_loss_reg</code> (0.02 rad/s with
the default 1 mrad/s), and the loss <code>P_loss = |w_a tau_a| |direction| (1 - efficiency or
1/efficiency - 1)</code> is still never negative.</p>
<p><code>P_loss</code> is computed from the gear's own flange powers, so an energy audit sums each
gear's loss instead of inferring it from the rest of the driveline.</p>
</html>"));
end PartialGear;
