within HMMWV.Components.Transmission;
block ShiftSchedule "6-speed shift schedule with hysteresis (Figure 7) and a 0.4 s continuous shift ramp"
  parameter Real ratios[6](each unit="1") = {3.10, 1.81, 1.41, 1.00, 0.71, 0.61} "Gear ratios, Table 3"
    annotation(Dialog(group="Gears"));
  parameter Integer gear_start = 1 "Initial gear" annotation(Dialog(group="Gears"));
  parameter Real N_up_low(unit="rev/min") = 1700 "Upshift turbine speed at and below u_low"
    annotation(Dialog(group="Shift thresholds (turbine speed in the engaged gear)"));
  parameter Real N_up_high(unit="rev/min") = 3000 "Upshift turbine speed at and above u_high"
    annotation(Dialog(group="Shift thresholds (turbine speed in the engaged gear)"));
  parameter Real N_dn_low(unit="rev/min") = 850 "Downshift turbine speed at and below u_low"
    annotation(Dialog(group="Shift thresholds (turbine speed in the engaged gear)"));
  parameter Real N_dn_high(unit="rev/min") = 1500 "Downshift turbine speed at and above u_high"
    annotation(Dialog(group="Shift thresholds (turbine speed in the engaged gear)"));
  parameter Real u_low(unit="1") = 0.2 "Lower corner point of the shift lines (20 %)"
    annotation(Dialog(group="Shift thresholds (turbine speed in the engaged gear)"));
  parameter Real u_high(unit="1") = 0.8 "Upper corner point of the shift lines (80 %)"
    annotation(Dialog(group="Shift thresholds (turbine speed in the engaged gear)"));
  parameter Real T_shift(unit="s") = 0.4 "Duration of the ratio change of a shift"
    annotation(Dialog(group="Shift transition"));
  final parameter Real rpm(unit="rad/s") = 2*3.141592653589793/60 "One rpm in rad/s";
  HMMWV.Interfaces.RealInput throttle(unit="1") "Throttle 0..1";
  HMMWV.Interfaces.RealInput w_out(unit="rad/s") "Transmission output shaft speed";
  HMMWV.Interfaces.IntegerOutput gear(start=gear_start, fixed=true) "Engaged (target) gear 1..6";
  HMMWV.Interfaces.RealOutput ratio(unit="1") "Transmission ratio w_in/w_out, ramped during shifts";
  Real u(unit="1") "Throttle saturated to 0..1";
  Real w_up(unit="rad/s") "Upshift threshold on the turbine speed of the engaged gear";
  Real w_dn(unit="rad/s") "Downshift threshold on the turbine speed of the engaged gear";
  discrete Real r_from(unit="1", start=ratios[gear_start], fixed=true) "Ratio when the last shift began";
  discrete Real t_shift(unit="s", start=-10*T_shift, fixed=true) "Time the last shift began";
  Real r_before(unit="1") "Ratio the gearbox had just before the current instant (from pre values)";
equation
  u = noEvent(min(max(throttle, 0), 1));
  w_up = HMMWV.Functions.shiftThreshold(u, u_low, u_high, N_up_low*rpm, N_up_high*rpm);
  w_dn = HMMWV.Functions.shiftThreshold(u, u_low, u_high, N_dn_low*rpm, N_dn_high*rpm);
  r_before = HMMWV.Functions.shiftRatio(pre(r_from), HMMWV.Functions.gearRatio(pre(gear), ratios),
    time - pre(t_shift), T_shift);
  ratio = HMMWV.Functions.shiftRatio(r_from, HMMWV.Functions.gearRatio(gear, ratios), time - t_shift, T_shift);
  when w_out*ratios[1] > w_up and pre(gear) == 1 then
    gear = 2; r_from = r_before; t_shift = time;
  elsewhen w_out*ratios[2] > w_up and pre(gear) == 2 then
    gear = 3; r_from = r_before; t_shift = time;
  elsewhen w_out*ratios[3] > w_up and pre(gear) == 3 then
    gear = 4; r_from = r_before; t_shift = time;
  elsewhen w_out*ratios[4] > w_up and pre(gear) == 4 then
    gear = 5; r_from = r_before; t_shift = time;
  elsewhen w_out*ratios[5] > w_up and pre(gear) == 5 then
    gear = 6; r_from = r_before; t_shift = time;
  elsewhen w_out*ratios[2] < w_dn and pre(gear) == 2 then
    gear = 1; r_from = r_before; t_shift = time;
  elsewhen w_out*ratios[3] < w_dn and pre(gear) == 3 then
    gear = 2; r_from = r_before; t_shift = time;
  elsewhen w_out*ratios[4] < w_dn and pre(gear) == 4 then
    gear = 3; r_from = r_before; t_shift = time;
  elsewhen w_out*ratios[5] < w_dn and pre(gear) == 5 then
    gear = 4; r_from = r_before; t_shift = time;
  elsewhen w_out*ratios[6] < w_dn and pre(gear) == 6 then
    gear = 5; r_from = r_before; t_shift = time;
  end when;
  annotation(Documentation(info="<html>
<p><b>Shift lines</b> (Figure 7 is not in the text; design default): thresholds on the turbine
speed in the engaged gear, flat below 20 % throttle, linear up to 80 %, flat above:
upshift at 1700 ... 3000 rpm, downshift at 850 ... 1500 rpm. Since the check uses the nominal
ratio of the engaged gear, <code>w_out ratios[g]</code>, the thresholds are vehicle-speed
thresholds per gear, unaffected by converter slip or by a shift in progress.</p>
<p><b>Hysteresis</b>: after an upshift at the upshift speed the turbine speed falls by the ratio
step (largest step 1.81/3.10 = 0.584), to at least 993 rpm at low throttle and 1752 rpm at high
throttle, above the downshift speeds 850/1500 rpm (linear in between, so for every throttle);
after a downshift it rises by at most 1/0.584, to at most 1456/2569 rpm, below the upshift speeds.
A throttle change can still move the lines across the operating point (kick-down, lift-off
upshift), as in a real gearbox.</p>
<p><b>Events</b>: one <code>when</code>/<code>elsewhen</code> branch per gear change, each guarded by
<code>pre(gear) == k</code>. Because each branch has its own condition, an event iteration can pass
through several gears at once (e.g. a kick-down by two gears, or a lift-off upshift by two):
after the first change the next branch's condition becomes true and fires in the next
iteration. Only these ten relations generate state events. As in any Modelica tool, a
condition that is already true at the start is no rising edge: started at a speed above a shift
line, the gearbox stays in <code>gear_start</code> until a line is crossed, so set
<code>gear_start</code> to the gear for that speed.</p>
<p><b>Shift transition</b>: the ratio moves from its value at the start of the shift
(<code>r_from</code>, from <code>pre()</code> values, so a shift that interrupts a shift starts from
where the ratio was) to the new gear's ratio along a C1 cubic ramp over <code>T_shift</code> = 0.4 s
(<code>Functions.shiftRatio</code>). Continuous, no event when a shift ends. Nothing about the
vehicle response is scripted: at full throttle the acceleration first rises for about 0.2 s (the
engine inertia unloads through the converter as the ratio falls) and then drops to the new gear's
lower level. A torque-phase dip (off-going clutch releasing before the on-coming one holds) is not
modelled; it would need clutch models and a turbine inertia.</p>
<p>The number of gears is fixed at six by the when-branches.</p>
</html>"));
end ShiftSchedule;
