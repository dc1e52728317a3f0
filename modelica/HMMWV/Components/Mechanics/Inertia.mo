within HMMWV.Components.Mechanics;
model Inertia "Rigid rotating inertia (one speed state)"
  extends HMMWV.Interfaces.PartialTwoFlanges;
  parameter Real J(unit="kg.m2", min=0) = 1 "Moment of inertia"
    annotation(Dialog(group="Inertia"));
  parameter Real w_start(unit="rad/s") = 0 "Initial speed"
    annotation(Dialog(group="Initialization"));
  Real w(unit="rad/s", start=w_start, fixed=true) "Angular speed";
  Real a(unit="rad/s2") "Angular acceleration";
equation
  flange_a.w = w;
  flange_b.w = w;
  a = der(w);
  J*a = flange_a.tau + flange_b.tau;
  annotation(Documentation(info="<html>
<p><code>J der(w) = flange_a.tau + flange_b.tau</code>. Used for the lumped crankshaft + converter
pump inertia of eq. (12), <code>J = Ie + Ip</code>.</p>
</html>"));
end Inertia;
