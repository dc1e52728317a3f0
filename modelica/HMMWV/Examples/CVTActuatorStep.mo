within HMMWV.Examples;
model CVTActuatorStep "Step responses of the two pulley actuators (settling time of the cascade)"
  parameter Real s0(unit="1") = 1 "Initial stroke (ratio 3.10)";
  parameter Real s1(unit="1") = 0.5 "Stroke after the first (large) step";
  parameter Real s2(unit="1") = 0.48 "Stroke after the second (small) step";
  parameter Real t1(unit="s") = 0.2 "Time of the large step";
  parameter Real t2(unit="s") = 2.5 "Time of the small step";
  Real s_ref(unit="1") "Stroke reference";
  Real ratio(unit="1") "Actual ratio";
  Real ratio_ref(unit="1") "Wanted ratio";
  HMMWV.Components.CVT.PulleyActuator driver(R_min=0.025, R_max=0.072, R_start=0.072 - 0.047*s0,
    M={0.40, 0.05, 0.62, 0.11, 0.13}, I1=7.51e-4, I2=9.10e-6, I4=3.06e-5,
    l1=0.07, l2=0.03, l4=0.07, l6=0.02) "Driver pulley (Table 4)";
  HMMWV.Components.CVT.PulleyActuator driven(R_min=0.044, R_max=0.0775, R_start=0.044 + 0.0335*s0,
    M={0.40, 0.05, 0.82, 0.10, 0.13}, I1=7.51e-4, I2=9.10e-6, I4=2.86e-5,
    l1=0.07, l2=0.03, l4=0.06, l6=0.04) "Driven pulley (Table 5)";
equation
  s_ref = if time < t1 then s0 else if time < t2 then s1 else s2;
  driver.R_ref = 0.072 - 0.047*s_ref;
  driven.R_ref = 0.044 + 0.0335*s_ref;
  ratio_ref = driven.R_ref/driver.R_ref;
  ratio = driven.R/driver.R;
  annotation(Documentation(info="<html><p>Stroke steps 1 -> 0.5 (ratio 3.10 -> 1.25) at 0.2 s and
0.5 -> 0.48 at 2.5 s. Used to state the settling time of the Table 6 cascade with the gain units
chosen in <code>Components.CVT.RadiusController</code>/<code>MotorController</code>.</p></html>"));
end CVTActuatorStep;
