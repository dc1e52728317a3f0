within HMMWV.Components.CVT;
model SliderCrankLinkage "Slider-crank linkage of a variable pulley, eqs. (17)-(20) reduced to one DOF"
  HMMWV.Interfaces.TranslationalFlange flange "Fork arm tip, driven by the screw nut (x = l1 theta)";
  HMMWV.Interfaces.RealOutput y(unit="m") "Axial position of the sectional (movable) sheave, eq. (20)";
  HMMWV.Interfaces.RealOutput y_rate(unit="m/s") "Axial speed of the sheave";
  parameter Real M[5](each unit="kg") = {0.40, 0.05, 0.62, 0.11, 0.13}
    "Masses M1..M5: fork arm, fork bracket, slider 3, slider arm, slider 5 (Table 4)"
    annotation(Dialog(group="Linkage (Tables 4/5)"));
  parameter Real I1(unit="kg.m2") = 7.51e-4 "Inertia of arm 1" annotation(Dialog(group="Linkage (Tables 4/5)"));
  parameter Real I2(unit="kg.m2") = 9.10e-6 "Inertia of arm 2" annotation(Dialog(group="Linkage (Tables 4/5)"));
  parameter Real I4(unit="kg.m2") = 3.06e-5 "Inertia of arm 4" annotation(Dialog(group="Linkage (Tables 4/5)"));
  parameter Real l1(unit="m") = 0.07 "Length of arm 1" annotation(Dialog(group="Linkage (Tables 4/5)"));
  parameter Real l2(unit="m") = 0.03 "Length of arm 2" annotation(Dialog(group="Linkage (Tables 4/5)"));
  parameter Real l4(unit="m") = 0.07 "Length of arm 4" annotation(Dialog(group="Linkage (Tables 4/5)"));
  parameter Real l6(unit="m") = 0.02 "Height of slider 3" annotation(Dialog(group="Linkage (Tables 4/5)"));
  parameter Real g(unit="m/s2") = 9.81 "Gravitational acceleration" annotation(Dialog(group="Linkage (Tables 4/5)"));
  parameter Real J_add(unit="kg.m2") = 0 "Additional inertia referred to theta (DC motor rotor through the screw)"
    annotation(Dialog(group="Drive"));
  parameter Real theta_min(unit="rad") = 0 "Lower end stop" annotation(Dialog(group="End stops"));
  parameter Real theta_max(unit="rad") = 0.6 "Upper end stop" annotation(Dialog(group="End stops"));
  parameter Real k_stop(unit="N.m/rad") = 1e5 "End-stop stiffness" annotation(Dialog(group="End stops"));
  parameter Real d_stop(unit="N.m.s/rad") = 400 "End-stop damping" annotation(Dialog(group="End stops"));
  parameter Real theta_start(unit="rad") = 0 "Initial angle" annotation(Dialog(group="Initialization"));
  final parameter Real a11(unit="kg.m2") = I1 + (M[2] + M[4] + M[5])*l1^2 "Mass-matrix entry (17)";
  final parameter Real a12(unit="kg.m2") = (M[2]/4 + M[4] + M[5])*l1*l2 "Mass-matrix entry (17)/(18)";
  final parameter Real a13(unit="kg.m2") = -(M[4]/2 + M[5])*l1*l4 "Mass-matrix entry (17)/(19)";
  final parameter Real a22(unit="kg.m2") = I2 + (M[2]/4 + M[4] + M[5])*l2^2 "Mass-matrix entry (18)";
  final parameter Real a23(unit="kg.m2") = -(M[4]/2 + M[5])*l2*l4 "Mass-matrix entry (18)/(19), l2 l4 restored in (18)";
  final parameter Real a33(unit="kg.m2") = I4 + (M[4]/4 + M[5])*l4^2 "Mass-matrix entry (19)";
  final parameter Real J_link(unit="kg.m2") = a11 + a22 + a33 + 2*(a12 + a13 + a23)
    "Inertia of the linkage referred to theta (sum of all mass-matrix entries)";
  final parameter Real G_link(unit="N.m") = g*((M[1]/2 + M[2] + M[3] + M[4] + M[5])*l1
    + (M[2]/2 + M[3] + M[4] - M[5])*l2 - (M[4]/2 + M[5])*l4) "Sum of the gravity terms of (17)-(19)";
  final parameter Real l_y(unit="m") = l1 + l2 - l4 "Sheave travel per radian, from (20)";
  Real theta(unit="rad", start=theta_start, fixed=true) "Common link angle theta1 = theta2 = theta3";
  Real omega(unit="rad/s", start=0, fixed=true) "Link angular speed";
  Real T_in(unit="N.m") "Torque of the nut force on arm 1 (the T of (17))";
  Real T_stop(unit="N.m") "End-stop torque";
equation
  der(theta) = omega;
  (J_link + J_add)*der(omega) = T_in - G_link - T_stop;
  flange.v = l1*omega;
  T_in = l1*flange.f;
  T_stop = noEvent(if theta > theta_max then k_stop*(theta - theta_max) + d_stop*omega
    else if theta < theta_min then k_stop*(theta - theta_min) + d_stop*omega else 0);
  y = l_y*theta - l6/2;
  y_rate = l_y*omega;
  annotation(Documentation(info="<html>
<p>Eqs. (17)-(19) as printed treat the three link angles as free coordinates with constant
gravity terms and no closure constraint, so two of them drift without bound. This model uses the
design note's one-degree-of-freedom reduction: the links rotate together,
<code>theta1 = theta2 = theta3 = theta</code>. Substituting this constraint in the Lagrangian
(virtual work with the direction (1, 1, 1)) gives the sum of (17)-(19):
<code>J_link der(omega) = T - G_link</code>, with <code>J_link</code> the sum of all entries of the
mass matrix of (17)-(19) and <code>G_link</code> the sum of their gravity terms. The input torque
<code>T</code> of (17) is the nut force on the fork arm tip, <code>T = l1 f</code> (<code>x = l1 theta</code>).
In (18) the coupling term with <code>theta3</code> is printed without the factor <code>l2 l4</code>
(dimensionally wrong); the symmetric form <code>(M4/2 + M5) l2 l4</code> of (19) is used.
Driver pulley: J_link = 1.68e-3 kg.m2, G_link = 0.82 N.m; driven: 1.80e-3 kg.m2, 1.03 N.m.</p>
<p>Eq. (20) with equal angles: <code>y = (l1 + l2 - l4) theta - l6/2</code>.</p>
<p>End stops at <code>theta_min</code>/<code>theta_max</code> (the radius limits): a stiff
spring-damper that acts only past the stop (wrapped in <code>noEvent</code>: a kink, not a jump).
<code>J_add</code> carries the motor rotor inertia reflected through screw and arm
(<code>J_m (2 pi l1/lead)^2</code> = 0.97 kg.m2, which dominates J_link).</p>
</html>"));
end SliderCrankLinkage;
