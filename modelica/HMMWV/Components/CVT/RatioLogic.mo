within HMMWV.Components.CVT;
block RatioLogic "Optimal-operating-line ratio logic (Table 2, eq. (16)) and ratio-to-radii map"
  HMMWV.Interfaces.RealInput throttle(unit="1") "Throttle 0..1";
  HMMWV.Interfaces.RealInput w_out(unit="rad/s") "CVT output shaft speed";
  HMMWV.Interfaces.RealOutput ratio_ref(unit="1") "Wanted ratio R_driven/R_driver";
  HMMWV.Interfaces.RealOutput R_driver_ref(unit="m") "Wanted driver pulley radius";
  HMMWV.Interfaces.RealOutput R_driven_ref(unit="m") "Wanted driven pulley radius";
  parameter Real u_tab[:](each unit="1") = {0, 10, 15, 20, 35, 50, 70, 85, 95, 100}
    "Throttle settings of Table 2 in %" annotation(Dialog(group="Optimal operating line"));
  parameter Real N_opt_tab[size(u_tab, 1)](each unit="rev/min") = {78, 580, 1244, 1556, 1838, 2113, 2339, 2394, 2418, 2426}
    "Optimal engine speed of Table 2" annotation(Dialog(group="Optimal operating line"));
  parameter Real N_opt_min(unit="rev/min") = 1000 "Lower bound of the target speed (above idle)"
    annotation(Dialog(group="Optimal operating line"));
  parameter Real ratio_min(unit="1") = 0.61 "Smallest ratio" annotation(Dialog(group="Ratio range"));
  parameter Real ratio_max(unit="1") = 3.10 "Largest ratio" annotation(Dialog(group="Ratio range"));
  parameter Real R_driver_min(unit="m") = 0.025 "Smallest driver radius" annotation(Dialog(group="Pulley radii"));
  parameter Real R_driver_max(unit="m") = 0.072 "Largest driver radius" annotation(Dialog(group="Pulley radii"));
  parameter Real R_driven_min(unit="m") = 0.044 "Smallest driven radius" annotation(Dialog(group="Pulley radii"));
  parameter Real R_driven_max(unit="m") = 0.0775 "Largest driven radius" annotation(Dialog(group="Pulley radii"));
  parameter Real w_eps(unit="rad/s") = 0.1 "Floor of the output speed in the ratio division"
    annotation(Dialog(group="Numerics"));
  Real N_opt(unit="rev/min") "Target CVT input (turbine) speed";
  Real s_ref(unit="1") "Wanted stroke 0..1";
equation
  N_opt = noEvent(max(HMMWV.Functions.interp1(100*throttle, u_tab, N_opt_tab), N_opt_min));
  ratio_ref = noEvent(min(max(N_opt*(2*3.141592653589793/60)/max(w_out, w_eps), ratio_min), ratio_max));
  s_ref = HMMWV.Functions.cvtStroke(ratio_ref, R_driver_min, R_driver_max, R_driven_min, R_driven_max);
  R_driver_ref = R_driver_max - (R_driver_max - R_driver_min)*s_ref;
  R_driven_ref = R_driven_min + (R_driven_max - R_driven_min)*s_ref;
  annotation(Documentation(info="<html>
<p>Ratio shift logic of Figure 8: the throttle gives the optimal engine speed <code>N_o</code> of
Table 2 (the points the paper derived from the OOL line (16),
<code>N/N_r = 0.86 T/T_r - 0.06</code> with 320 N.m at 3033 rpm), bounded below by
<code>N_opt_min</code> = 1000 rpm (Table 2 goes down to 78 rpm at zero throttle, below idle).
The wanted ratio is <code>r* = clamp(N_o/w_out, 0.61, 3.10)</code> with <code>w_out</code> the CVT
output speed (floored at <code>w_eps</code>, so a vehicle at rest asks for 3.10). The target is
applied to the CVT input speed, i.e. the turbine speed; the engine runs faster by the converter
slip.</p>
<p>Ratio-to-radii map (Figure 12 is not in the text; design default): one stroke
<code>s</code> in [0, 1] with <code>R_driver = 72 - 47 s</code>, <code>R_driven = 44 + 33.5 s</code> mm
(<code>Functions.cvtStroke</code>). The smallest ratio of this map is 44/72 = 0.611.</p>
</html>"));
end RatioLogic;
