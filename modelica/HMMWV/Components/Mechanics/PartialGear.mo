within HMMWV.Components.Mechanics;
partial model PartialGear "Massless gear with ratio w_a/w_b and a mesh efficiency"
  extends HMMWV.Interfaces.PartialTwoFlanges;
  parameter Real eta(unit="1", min=0.1, max=1) = 1 "Mesh efficiency (the paper models none)"
    annotation(Dialog(group="Losses"));
  Real ratio(unit="1") "Transmission ratio w_a/w_b";
  Real power_a(unit="W") "Power flowing in at flange_a";
equation
  flange_a.w = ratio*flange_b.w;
  power_a = flange_a.w*flange_a.tau;
  flange_b.tau = -ratio*flange_a.tau*(if noEvent(power_a >= 0) then eta else 1/eta);
  annotation(Documentation(info="<html>
<p>Kinematics <code>w_a = ratio w_b</code>; torques <code>tau_b = -eta ratio tau_a</code> when power
flows from a to b and <code>tau_b = -ratio tau_a / eta</code> in overrun. With the default
<code>eta = 1</code> (the paper has no gear losses) the gear is ideal. The efficiency switch is
wrapped in <code>noEvent</code>: it is a change of loss direction, not a discontinuity that an
integrator must locate (with <code>eta = 1</code> it is no switch at all).</p>
</html>"));
end PartialGear;
