within HMMWV.Functions;
function shiftThreshold "Shift-speed threshold against throttle: flat, linear, flat (Figure 7)"
  input Real u(unit="1") "Throttle 0..1";
  input Real u_low(unit="1") "Lower corner point of the throttle axis (0.2)";
  input Real u_high(unit="1") "Upper corner point of the throttle axis (0.8)";
  input Real w_low(unit="rad/s") "Threshold speed at and below u_low";
  input Real w_high(unit="rad/s") "Threshold speed at and above u_high";
  output Real w(unit="rad/s") "Threshold speed";
algorithm
  w := w_low + (w_high - w_low)*(min(max(u, u_low), u_high) - u_low)/(u_high - u_low);
  annotation(Documentation(info="<html>
<p>The paper's shift profile (Figure 7) has two corner points at 20 % and 80 % throttle: the
threshold is constant below the first, linear between them and constant above the second.
Used for the upshift and the downshift curves of <code>Components.Transmission.ShiftSchedule</code>.</p>
</html>"));
end shiftThreshold;
