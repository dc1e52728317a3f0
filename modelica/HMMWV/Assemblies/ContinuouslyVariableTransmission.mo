within HMMWV.Assemblies;
model ContinuouslyVariableTransmission "Electro-mechanical CVT: OOL ratio logic, two pulley actuators, ideal belt"
  parameter Real ratio_start(unit="1") = 3.10 "Initial ratio" annotation(Dialog(group="Initialization"));
  parameter Real eta(unit="1") = 1 "Belt efficiency (the paper models none)" annotation(Dialog(group="Variator"));
  parameter Real R_driver_min(unit="m") = 0.025 "Smallest driver radius" annotation(Dialog(group="Pulley radii"));
  parameter Real R_driver_max(unit="m") = 0.072 "Largest driver radius" annotation(Dialog(group="Pulley radii"));
  parameter Real R_driven_min(unit="m") = 0.044 "Smallest driven radius" annotation(Dialog(group="Pulley radii"));
  parameter Real R_driven_max(unit="m") = 0.0775 "Largest driven radius" annotation(Dialog(group="Pulley radii"));
  final parameter Real s_start(unit="1") = min(max((R_driver_max*ratio_start - R_driven_min)/((R_driven_max
     - R_driven_min) + (R_driver_max - R_driver_min)*ratio_start), 0), 1) "Initial stroke";
  HMMWV.Interfaces.Flange_a flange_a "Input shaft (turbine)";
  HMMWV.Interfaces.Flange_b flange_b "Output shaft (propeller shaft)";
  HMMWV.Interfaces.RealInput throttle(unit="1") "Throttle 0..1 (for the ratio logic)";
  HMMWV.Interfaces.RealOutput ratio(unit="1") "Actual ratio R_driven/R_driver";
  HMMWV.Interfaces.RealOutput ratio_ref(unit="1") "Wanted ratio from the OOL logic";
  HMMWV.Interfaces.RealOutput r_driver(unit="m") "Driver pulley belt radius";
  HMMWV.Interfaces.RealOutput r_driven(unit="m") "Driven pulley belt radius";
  HMMWV.Components.CVT.RatioLogic ratioLogic(R_driver_min=R_driver_min, R_driver_max=R_driver_max,
    R_driven_min=R_driven_min, R_driven_max=R_driven_max) "OOL ratio logic";
  HMMWV.Components.CVT.PulleyActuator driver(R_min=R_driver_min, R_max=R_driver_max,
    R_start=R_driver_max - (R_driver_max - R_driver_min)*s_start,
    M={0.40, 0.05, 0.62, 0.11, 0.13}, I1=7.51e-4, I2=9.10e-6, I4=3.06e-5,
    l1=0.07, l2=0.03, l4=0.07, l6=0.02) "Driver pulley actuator (Table 4)";
  HMMWV.Components.CVT.PulleyActuator driven(R_min=R_driven_min, R_max=R_driven_max,
    R_start=R_driven_min + (R_driven_max - R_driven_min)*s_start,
    M={0.40, 0.05, 0.82, 0.10, 0.13}, I1=7.51e-4, I2=9.10e-6, I4=2.86e-5,
    l1=0.07, l2=0.03, l4=0.06, l6=0.04) "Driven pulley actuator (Table 5)";
  HMMWV.Components.Mechanics.VariableGear variator(eta=eta) "Belt and pulleys as an ideal variable ratio";
  HMMWV.Sensors.SpeedSensor outputSpeed "CVT output speed for the ratio logic";
equation
  connect(flange_a, variator.flange_a);
  connect(variator.flange_b, flange_b);
  connect(outputSpeed.flange, flange_b);
  connect(throttle, ratioLogic.throttle);
  connect(outputSpeed.w, ratioLogic.w_out);
  connect(ratioLogic.R_driver_ref, driver.R_ref);
  connect(ratioLogic.R_driven_ref, driven.R_ref);
  connect(ratioLogic.ratio_ref, ratio_ref);
  ratio = driven.R/driver.R;
  variator.ratio_in = ratio;
  r_driver = driver.R;
  r_driven = driven.R;
  annotation(Documentation(info="<html>
<p>The CVT of Figures 8-11: the OOL logic (<code>Components.CVT.RatioLogic</code>) turns throttle
and output speed into a wanted ratio and wanted radii; each pulley follows its radius with its
own cascade (<code>Components.CVT.PulleyActuator</code>, Tables 4-6); the actual ratio is
<code>R_driven/R_driver</code> of the two actual radii. Belt slip, clamping forces and the belt
length constraint are not modelled (the design note: torque through the current ratio,
<code>tau_out = ratio tau_in eta</code>, <code>w_in = ratio w_out</code>); the two radii are positioned
independently on the same stroke reference, so they stay consistent with the belt only to the
accuracy of the two position loops.</p>
<p>The variator is massless; the actuator states are link angles, link speeds and controller
integrators, none of them coupled rigidly to the driveline (index-1).</p>
</html>"));
end ContinuouslyVariableTransmission;
