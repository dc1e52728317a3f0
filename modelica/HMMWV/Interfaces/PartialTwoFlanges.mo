within HMMWV.Interfaces;
partial model PartialTwoFlanges "Component with a driving flange_a and a driven flange_b"
  Flange_a flange_a "Driving (input) flange";
  Flange_b flange_b "Driven (output) flange";
  annotation(Documentation(info="<html><p>Base class of massless two-flange elements
(gears, torque converter, variator).</p></html>"));
end PartialTwoFlanges;
