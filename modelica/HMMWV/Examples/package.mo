within HMMWV;
package Examples "Models without inputs, for checking"
  annotation(Documentation(info="<html><p>Runnable checks: full-throttle verification runs of the
paper (100 % throttle from standstill, 100 s, flat dry tarmac) for both transmissions, a CVT
actuator step response and a converter stall test.</p></html>"));
end Examples;
