within HMMWV.Components.Chassis;
model Axle "Lumped axle (two wheels): inertia, viscous friction, Pacejka tyre (6)-(8)"
  parameter Real R(unit="m") = 0.465 "Wheel radius, Table 3" annotation(Dialog(group="Wheel"));
  parameter Real J(unit="kg.m2") = 2*4.5 "Inertia of the two wheels, Table 3 (4.5 per wheel)"
    annotation(Dialog(group="Wheel"));
  parameter Real c_f(unit="N.m.s/rad") = 2*0.10 "Viscous friction of the two wheels, Table 3"
    annotation(Dialog(group="Wheel"));
  parameter Integer surface(min=1, max=4) = 1 "Road surface: 1 dry tarmac, 2 wet tarmac, 3 snow, 4 ice"
    annotation(Dialog(group="Tyre"));
  parameter Real k[4, 4](each unit="1") = [10, 1.9, 1.0, 0.97; 12, 2.3, 0.82, 1.0; 5, 2.0, 0.3, 1.0; 4, 2.0, 0.1, 1.0]
    "Pacejka k0..k3 (columns) per surface (rows), Table 1" annotation(Dialog(group="Tyre"));
  parameter Real v_eps(unit="m/s") = 0.1 "Slip regularisation speed" annotation(Dialog(group="Tyre"));
  parameter Real w_start(unit="rad/s") = 0 "Initial wheel speed" annotation(Dialog(group="Initialization"));
  HMMWV.Interfaces.Flange_a flange "Axle shaft from the final drive";
  HMMWV.Interfaces.TranslationalFlange hub "Wheel hub, connected to the body";
  HMMWV.Interfaces.RealInput Fz(unit="N") "Normal load of the axle (both wheels)";
  HMMWV.Interfaces.RealOutput slip(unit="1") "Longitudinal slip, eq. (6)";
  HMMWV.Interfaces.RealOutput w(unit="rad/s", start=w_start, fixed=true) "Wheel speed";
  Real mu(unit="1") "Friction coefficient, eq. (7)";
  Real Fx(unit="N") "Longitudinal tyre force on the vehicle (positive = propulsive)";
  Real P_slip(unit="W") "Power lost in the tyre contact by slip, Fx (w R - v) (>= 0)";
  Real P_friction(unit="W") "Power lost in the viscous wheel friction, c_f w^2";
equation
  flange.w = w;
  slip = HMMWV.Functions.wheelSlip(hub.v, w*R, v_eps);
  mu = HMMWV.Functions.pacejka(slip, k[surface, :]);
  Fx = -mu*Fz;
  J*der(w) = flange.tau - R*Fx - c_f*w;
  hub.f = -Fx;
  P_slip = Fx*(w*R - hub.v);
  P_friction = c_f*w^2;
  annotation(Documentation(info="<html>
<p>Wheel dynamics (8): <code>J der(w) = tau - R Fx - c_f w</code>, slip (6) regularised
(<code>Functions.wheelSlip</code>, <code>v_eps</code> = 0.1 m/s), friction (7)
(<code>Functions.pacejka</code>) with the coefficients of row <code>surface</code> of Table 1. With the slip sign of (6) the force on the vehicle is
<code>Fx = -mu Fz</code>; (1) and (8) in the paper carry the opposite sign of <code>F_X</code>, the
physics is the same.</p>
<p>Departure: (2) writes <code>2 mu F_Z</code> with axle loads, which doubles the traction. Here the
two wheels of an axle are one lumped wheel (inertia 2 x 4.5 kg.m2, friction 2 x 0.10) carrying
the whole axle load: <code>Fx = -mu Fz_axle</code>.</p>
<p>Energy: the power into the axle, <code>flange.tau w</code>, goes into the wheel's kinetic
energy, the viscous loss <code>P_friction = c_f w^2</code>, the slip loss
<code>P_slip = Fx (w R - v)</code> (the rim moves faster than the hub while driving, slower while
braking: with the slip of (6) and an odd mu it is never negative) and the tractive power
<code>Fx v</code> delivered to the body.</p>
<p>Near standstill the slip stiffness <code>dFx/dw</code> grows like <code>1/max(|v|, v_eps)</code>;
the wheel mode is then fast (stiff, handled by the implicit solver), which is the price of a
slip model without relaxation length.</p>
</html>"));
end Axle;
