within HMMWV.Examples;
partial model SpeedControl "Speed-control test of Figure 15 with a continuous PID driver (Table 7)"
  parameter Real v1(unit="km/h") = 90 "Target speed until t1";
  parameter Real v2(unit="km/h") = 60 "Target speed after t1";
  parameter Real t1(unit="s") = 60 "Time of the target change";
  parameter Real Kp(unit="1") = 25 "Proportional gain, Table 7 (% throttle per km/h)";
  parameter Real Ki(unit="1/s") = 0.5 "Integral gain, Table 7 (% throttle per km/h and s)";
  Real v_ref(unit="km/h") "Target speed";
  Real e(unit="km/h") "Speed error";
  Real u_pid(unit="1") "Unlimited controller output in %";
  Real I(unit="1", start=0, fixed=true) "Integral part in %";
  Real throttle(unit="1") "Throttle 0..1";
  Real v_kmh(unit="km/h") "Vehicle speed";
equation
  v_ref = if time < t1 then v1 else v2;
  e = v_ref - v_kmh;
  u_pid = Kp*e + I;
  der(I) = noEvent(if (u_pid >= 100 and e > 0) or (u_pid <= 0 and e < 0) then 0 else Ki*e);
  throttle = noEvent(min(max(u_pid, 0), 100))/100;
  annotation(Documentation(info="<html><p>Target 90 km/h until 60 s, then 60 km/h (the design
note's default profile). PID of Table 7 (Kp 25, Ki 0.5, Kd 0) on the speed error in km/h, output in
% saturated to 0..100 with conditional-integration anti-windup. Continuous here; in the
co-simulation the same controller runs in the master once per macro step. The extending models
connect it to a vehicle.</p></html>"));
end SpeedControl;
