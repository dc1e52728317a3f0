within HMMWV.Components.Mechanics;
model OpenDifferential "Massless open differential: equal torque split, mean speed (transfer case)"
  HMMWV.Interfaces.Flange_a flange_a "Input (propeller shaft from the transmission)";
  HMMWV.Interfaces.Flange_b flange_b "Output 1 (front propeller shaft)";
  HMMWV.Interfaces.Flange_b flange_c "Output 2 (rear propeller shaft)";
  parameter Real i(unit="1") = 1 "Ratio input speed / mean output speed (transfer case high range)"
    annotation(Dialog(group="Gear"));
equation
  flange_a.w = i*(flange_b.w + flange_c.w)/2;
  flange_b.tau = flange_c.tau;
  flange_b.tau = -i*flange_a.tau/2;
  annotation(Documentation(info="<html>
<p>Open centre differential of the 4WD transfer case (Figure 6): the input speed is the mean of
the two output speeds, the input torque is split equally (power-conserving). Massless, so the
front and rear axle inertias stay independent states. The design note's propeller-shaft speed
<code>4.10 (w_front + w_rear)/2</code> follows with the two final drives behind it.</p>
</html>"));
end OpenDifferential;
