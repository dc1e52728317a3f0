within HMMWV.Components.CVT;
model PowerScrew "Ideal power screw: motor rotation -> nut translation"
  HMMWV.Interfaces.Flange_a flange_a "Screw shaft (motor side)";
  HMMWV.Interfaces.TranslationalFlange flange_b "Nut (drives the fork arm tip)";
  parameter Real lead(unit="m") = 0.002 "Screw lead (nut travel per revolution)"
    annotation(Dialog(group="Screw"));
equation
  flange_b.v = lead/(2*3.141592653589793)*flange_a.w;
  flange_a.tau = -lead/(2*3.141592653589793)*flange_b.f;
  annotation(Documentation(info="<html>
<p>Massless, lossless screw: <code>v = lead/(2 pi) w</code>, power-conserving force/torque
relation. Lead 2 mm/rev (design default; not in the paper). Friction and self-locking are not
modelled.</p>
</html>"));
end PowerScrew;
