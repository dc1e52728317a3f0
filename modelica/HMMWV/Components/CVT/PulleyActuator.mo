within HMMWV.Components.CVT;
model PulleyActuator "One variable pulley: radius controller, motor controller, DC motor, screw, linkage, sheave"
  HMMWV.Interfaces.RealInput R_ref(unit="m") "Wanted belt radius";
  HMMWV.Interfaces.RealOutput R(unit="m") "Actual belt radius";
  HMMWV.Interfaces.RealOutput R_rate(unit="m/s") "Rate of change of the belt radius";
  parameter Real R_min(unit="m") = 0.025 "Smallest belt radius" annotation(Dialog(group="Pulley"));
  parameter Real R_max(unit="m") = 0.072 "Largest belt radius" annotation(Dialog(group="Pulley"));
  parameter Real alpha(unit="rad") = 11*3.141592653589793/180 "Half angle of the V-groove"
    annotation(Dialog(group="Pulley"));
  parameter Real R_start(unit="m") = R_min "Initial radius" annotation(Dialog(group="Initialization"));
  parameter Real M[5](each unit="kg") = {0.40, 0.05, 0.62, 0.11, 0.13} "Link masses M1..M5"
    annotation(Dialog(group="Linkage (Tables 4/5)"));
  parameter Real I1(unit="kg.m2") = 7.51e-4 "Inertia of arm 1" annotation(Dialog(group="Linkage (Tables 4/5)"));
  parameter Real I2(unit="kg.m2") = 9.10e-6 "Inertia of arm 2" annotation(Dialog(group="Linkage (Tables 4/5)"));
  parameter Real I4(unit="kg.m2") = 3.06e-5 "Inertia of arm 4" annotation(Dialog(group="Linkage (Tables 4/5)"));
  parameter Real l1(unit="m") = 0.07 "Length of arm 1" annotation(Dialog(group="Linkage (Tables 4/5)"));
  parameter Real l2(unit="m") = 0.03 "Length of arm 2" annotation(Dialog(group="Linkage (Tables 4/5)"));
  parameter Real l4(unit="m") = 0.07 "Length of arm 4" annotation(Dialog(group="Linkage (Tables 4/5)"));
  parameter Real l6(unit="m") = 0.02 "Height of slider 3" annotation(Dialog(group="Linkage (Tables 4/5)"));
  parameter Real lead(unit="m") = 0.002 "Screw lead" annotation(Dialog(group="Drive"));
  parameter Real J_m(unit="kg.m2") = 2e-5 "Motor rotor inertia" annotation(Dialog(group="Drive"));
  parameter Real R_a(unit="Ohm") = 0.5 "Armature resistance" annotation(Dialog(group="Drive"));
  parameter Real K_t(unit="N.m/A") = 0.05 "Torque constant" annotation(Dialog(group="Drive"));
  parameter Real K_e(unit="V.s/rad") = 0.05 "Back-EMF constant" annotation(Dialog(group="Drive"));
  parameter Real b_m(unit="N.m.s/rad") = 1e-5 "Rotor viscous friction" annotation(Dialog(group="Drive"));
  parameter Real Kp_R(unit="1/s") = 150 "Radius controller Kp (Table 6)" annotation(Dialog(group="Controllers (Table 6)"));
  parameter Real Kd_R(unit="1") = 1 "Radius controller Kd (Table 6)" annotation(Dialog(group="Controllers (Table 6)"));
  parameter Real Kp_M(unit="V.s/m") = 50 "Motor controller Kp (Table 6)" annotation(Dialog(group="Controllers (Table 6)"));
  parameter Real Ki_M(unit="V/m") = 175 "Motor controller Ki (Table 6)" annotation(Dialog(group="Controllers (Table 6)"));
  parameter Real v_max(unit="m/s") = 0.15 "Radius-rate demand limit" annotation(Dialog(group="Controllers (Table 6)"));
  parameter Real V_max(unit="V") = 24 "Voltage limit" annotation(Dialog(group="Controllers (Table 6)"));
  final parameter Real c_R(unit="m") = (l1 + l2 - l4)/(2*tan(alpha)) "Belt radius change per radian of link angle";
  final parameter Real n(unit="1") = 2*3.141592653589793*l1/lead "Motor angle per link angle";

  HMMWV.Components.CVT.RadiusController radiusController(Kp=Kp_R, Kd=Kd_R, v_max=v_max) "Outer loop";
  HMMWV.Components.CVT.DCMotor motor(R_a=R_a, K_t=K_t, K_e=K_e, b_m=b_m) "DC motor";
  HMMWV.Components.CVT.PowerScrew screw(lead=lead) "Power screw";
  HMMWV.Components.CVT.SliderCrankLinkage linkage(M=M, I1=I1, I2=I2, I4=I4, l1=l1, l2=l2, l4=l4, l6=l6,
    J_add=J_m*n^2, theta_min=0, theta_max=(R_max - R_min)/c_R, theta_start=(R_max - R_start)/c_R)
    "Slider-crank linkage (17)-(20)";
  final parameter Real V_hold(unit="V") = R_a*linkage.G_link/(n*K_t) "Voltage holding the linkage against gravity";
  final parameter Real K_ff(unit="V.s/m") = K_e*n/c_R "Back-EMF feedforward: motor voltage per m/s of radius rate";
  HMMWV.Components.CVT.MotorController motorController(Kp=Kp_M, Ki=Ki_M, V_max=V_max, sign_plant=-1,
    x_start=-V_hold, K_ff=K_ff) "Inner loop";
equation
  R = R_max - (linkage.y + l6/2)/(2*tan(alpha));
  R_rate = -linkage.y_rate/(2*tan(alpha));
  connect(R_ref, radiusController.R_ref);
  radiusController.R = R;
  radiusController.R_rate = R_rate;
  connect(radiusController.v_ref, motorController.v_ref);
  motorController.v = R_rate;
  connect(motorController.V, motor.V);
  connect(motor.flange, screw.flange_a);
  connect(screw.flange_b, linkage.flange);
  annotation(Documentation(info="<html>
<p>Figure 11 for one pulley. The sheave moves axially by <code>y</code> (eq. (20)); with a
V-groove of half angle 11 deg and one movable sheave the belt radius changes by
<code>dR = -dy/(2 tan 11 deg)</code>. The linkage angle <code>theta = 0</code> is the largest radius
<code>R_max</code>, <code>theta_max</code> the smallest (end stops there).</p>
<p>States: link angle and speed (the motor rotor is lumped into the linkage through
<code>J_add</code>) and the motor-controller integrator, which starts at the gravity-holding
voltage so a pulley at rest stays at rest.</p>
<p>Gain units (Table 6 gives none): radius controller in 1/s (m/s of radius-rate demand per m
of radius error) and dimensionless on the measured rate; motor controller in V.s/m and V/m on
the radius-rate error, plus a back-emf feedforward <code>K_ff = K_e n/c_R</code> (V per m/s of
radius rate) on the rate demand. Settling (2 %) 0.05 s for a small step, 0.12-0.17 s for the
radii and 0.15 s for the ratio in the step 3.10 -> 1.25, no overshoot, so the end stops are not
reached when the wanted radius is at the end of its range (simulated,
<code>Examples.CVTActuatorStep</code>). See <code>RadiusController</code> and <code>MotorController</code>.</p>
</html>"));
end PulleyActuator;
