within HMMWV.Components.CVT;
model DCMotor "Permanent-magnet DC motor, armature inductance neglected, massless rotor"
  HMMWV.Interfaces.Flange_b flange "Motor shaft";
  HMMWV.Interfaces.RealInput V(unit="V") "Armature voltage";
  HMMWV.Interfaces.RealOutput i(unit="A") "Armature current";
  parameter Real R_a(unit="Ohm") = 0.5 "Armature resistance" annotation(Dialog(group="Electrical"));
  parameter Real K_t(unit="N.m/A") = 0.05 "Torque constant" annotation(Dialog(group="Electrical"));
  parameter Real K_e(unit="V.s/rad") = 0.05 "Back-EMF constant" annotation(Dialog(group="Electrical"));
  parameter Real b_m(unit="N.m.s/rad") = 1e-5 "Viscous friction of the rotor" annotation(Dialog(group="Mechanical"));
  Real w(unit="rad/s") "Motor speed";
  Real tau_m(unit="N.m") "Torque delivered at the shaft";
equation
  w = flange.w;
  R_a*i = V - K_e*w;
  tau_m = K_t*i - b_m*w;
  flange.tau = -tau_m;
  annotation(Documentation(info="<html>
<p>Motor data are not in the paper; design defaults for a 24 V actuator: R_a = 0.5 Ohm,
K_t = K_e = 0.05 N.m/A, b_m = 1e-5 N.m.s/rad, rotor inertia 2e-5 kg.m2.</p>
<p><b>Inductance neglected</b>: the design's L_a = 0.5 mH gives an electrical time constant of
1 ms, four times faster than the motor's mechanical time constant (about 4 ms with the
reflected linkage inertia) and ten times shorter than the 10 ms communication step. Keeping it
would add the stiffest mode of the whole model for no visible effect on the ratio, so the
current is algebraic: <code>R_a i = V - K_e w</code>.</p>
<p><b>Massless rotor</b>: the rotor is rigidly geared to the linkage through the screw, so its
inertia is reflected onto the linkage (<code>SliderCrankLinkage.J_add</code>, set by
<code>PulleyActuator</code>) to keep one inertia state per rigid body chain (index-1).</p>
</html>"));
end DCMotor;
