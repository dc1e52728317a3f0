within;
package SpeedControl "The driver of the HMMWV speed-control test as a sampled PID controller, for export as an FMU"
  function profileAt "Value of a piecewise-constant or piecewise-linear profile at a time"
    input Real t "Time";
    input Real times[:] "Times of the profile's points, strictly increasing from 0";
    input Real values[size(times, 1)] "Values at the points";
    input Integer n "Number of points used (the first n)";
    input Integer interpolation "1: each value held until the next point, 2: linear between points";
    output Real y "The profile's value at t";
  algorithm
    y := values[1];
    for k in 1:size(times, 1) loop
      if k <= n and times[k] <= t then
        y := values[k];
        if interpolation == 2 and k < n then
          y := values[k] + ((t - times[k]) / (times[k + 1] - times[k])) * (values[k + 1] - values[k]);
        end if;
      end if;
    end for;
    annotation(Documentation(info="<html>
<p>The value of the last point at or before <code>t</code> (the first value before the first
point), or the straight line to the next point with <code>interpolation = 2</code>: the same
arithmetic, operation for operation, as <code>cosim/scenario.py</code>
(<code>Scenario.target_kmh</code>, <code>Scenario.throttle_percent</code>), so that the FMU
and the co-simulation master's own controller compute the same numbers. Points beyond
<code>n</code> are not read.</p>
</html>"));
  end profileAt;

  model SpeedController "PID vehicle-speed controller of Table 7, sampled once per macro step, with the target-speed (or open-loop throttle) profile of a scenario"
    parameter Integer mode = 1 "1: follow the target speed with the PID, 2: open loop, throttle profile";
    parameter Real samplePeriod(unit = "s") = 0.01 "Sample period: the co-simulation's macro step";
    parameter Integer points = 2 "Number of profile points used (at most 16)";
    parameter Real profileTimes[16](each unit = "s") = {0, 60, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0} "Times of the profile points";
    parameter Real profileValues[16] = {90, 60, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0} "Target speed [km/h] (mode 1) or throttle [%] (mode 2) at the profile points";
    parameter Integer interpolation = 1 "Target speed between points: 1 held (step), 2 linear";
    parameter Real kp(unit = "%/(km/h)") = 25 "Proportional gain, throttle % per km/h of speed error (Table 7)";
    parameter Real ki(unit = "%/(km.s/h)") = 0.5 "Integral gain, throttle % per km/h s (Table 7)";
    parameter Real kd(unit = "%.s/(km/h)") = 0 "Derivative gain, throttle % per km/h/s (Table 7)";
    parameter Real throttleMin(unit = "%") = 0 "Lower throttle limit [%]";
    parameter Real throttleMax(unit = "%") = 100 "Upper throttle limit [%]";
    input Real v(unit = "m/s") "Vehicle speed";
    output Real throttle(unit = "1") "Throttle 0..1, to the engine and the transmission";
    output Real v_ref(unit = "m/s") "Target speed of the sample (mode 1; 0 in open loop)";
    discrete Integer samples(start = 0, fixed = true) "Samples taken";
    discrete Real error(start = 0, fixed = true, unit = "km/h") "Speed error of the last sample [km/h]";
    discrete Real integral(start = 0, fixed = true, unit = "km.s/h") "Integral of the speed error [km/h s]";
    discrete Real percent(start = 0, fixed = true, unit = "%") "Throttle of the last sample [%]";
    discrete Real target(start = 0, fixed = true, unit = "1") "Target speed of the last sample [km/h]";
    discrete Real base(start = 0, fixed = true, unit = "%") "Proportional and derivative terms of the last sample [%]";
    discrete Real candidate(start = 0, fixed = true, unit = "km.s/h") "Integral if the last sample integrates [km/h s]";
    Real initialPercent(unit = "%") "Throttle before the first sample [%]";
  equation
    // Sample k is taken half a period after its nominal time k*samplePeriod, inside the macro
    // step that starts there, with the speed the master set at its start (held): the throttle
    // the engine needs for that step is this FMU's output at the step's end.  Computing the
    // event time from the counter keeps it off the step boundaries, where rounding would decide.
    when time >= (pre(samples) + 0.5) * samplePeriod then
      samples = pre(samples) + 1;
      target = profileAt(pre(samples) * samplePeriod, profileTimes, profileValues, points, interpolation);
      error = target - 3.6 * v;
      base = kp * error + kd * (if pre(samples) == 0 then 0.0 else (error - pre(error)) / samplePeriod);
      candidate = pre(integral) + error * samplePeriod;
      integral = if mode == 1 and not (base + ki * candidate > throttleMax and error > 0 or base + ki * candidate < throttleMin and error < 0) then candidate else pre(integral);
      percent = if mode == 1 then min(max(base + ki * integral, throttleMin), throttleMax) else target;
    end when;
    initialPercent = if mode == 1 then min(max(kp * (profileAt(0.0, profileTimes, profileValues, points, interpolation) - 3.6 * v) + ki * 0.0, throttleMin), throttleMax) else profileAt(0.0, profileTimes, profileValues, points, 1);
    throttle = 0.01 * (if samples == 0 then initialPercent else percent);
    v_ref = if mode == 1 then (if samples == 0 then profileAt(0.0, profileTimes, profileValues, points, interpolation) else target) / 3.6 else 0;
    annotation(Documentation(info = "<html>
<p>The speed controller of <code>cosim/controller.py</code> (Table 7: PID on the speed error in
km/h to the throttle in %, Kp 25, Ki 0.5, Kd 0, saturated to 0...100 %, anti-windup by
conditional integration: the integral does not grow while the output is saturated and the error
drives it further into saturation) as a sampled model, so that an exported system
(<code>python -m cosim.ssp export</code>) closes its loop in any co-simulation tool. The target
speed follows the scenario's profile (<code>profileTimes</code>, <code>profileValues</code>,
<code>points</code>, <code>interpolation</code>); with <code>mode = 2</code> the throttle
follows the profile in open loop instead.</p>
<p>One sample per <code>samplePeriod</code>, which must be the macro step: the sample for the
step from <i>t<sub>k</sub> = k h</i> is taken at <i>t<sub>k</sub> + h/2</i> (a time event
inside that step) from the speed held since <i>t<sub>k</sub></i> and the profile at
<i>t<sub>k</sub></i>. A master that steps this FMU before the engine in Gauss-Seidel order
gives the engine, for the step from <i>t<sub>k</sub></i>, the throttle the master's own
controller computes from the speed at <i>t<sub>k</sub></i>: the same operations in the same
order, so the same numbers. In Jacobi order (libcosim, fmpy) the engine gets it one step later.
Before the first sample (initialization) the output is the controller's output for the current
speed without integrating, as the master's controller gives it for the initial exchange.</p>
</html>"));
  end SpeedController;
  annotation(Documentation(info = "<html>
<p>The driver of the paper's speed-control test (Figure 14, Table 7) as a Modelica model, so
that the exporter (<code>fmus/</code>) builds it as an FMU (<code>build/fmus/SpeedController.fmu</code>)
and an exported system (SSP, <code>cosim/ssp.py</code>) carries its controller with it. The
co-simulation master runs the same controller in Python (<code>cosim/controller.py</code>).</p>
</html>"));
end SpeedControl;
