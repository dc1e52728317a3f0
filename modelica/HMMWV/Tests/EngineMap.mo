within HMMWV.Tests;
model EngineMap "Probe: diesel engine at a prescribed crankshaft speed (torque map, throttle lag, fuel rate)"
  input Real throttle(unit="1") "Throttle 0..1";
  input Real w(unit="rad/s") "Prescribed crankshaft speed";
  output Real tau(unit="N.m") "Brake torque delivered at the crankshaft (measured)";
  output Real fuel_rate(unit="kg/s") "Fuel mass flow";
  HMMWV.Components.Engine.DieselEngine engine "Engine under test";
  HMMWV.Sensors.TorqueSensor torque "Measures the torque out of the crankshaft";
  HMMWV.Sources.Speed speed "Imposes the crankshaft speed (a dynamometer)";
equation
  engine.throttle = throttle;
  speed.w_ref = w;
  connect(engine.flange, torque.flange_a);
  connect(torque.flange_b, speed.flange);
  tau = torque.tau;
  fuel_rate = engine.fuel_rate;
  annotation(Documentation(info="<html>
<p>An engine dynamometer: the crankshaft speed is imposed, the brake torque is measured. The
engine component is massless, so the speed can be prescribed. States: the lagged throttle of
(10) and the fuel mass. Held at constant inputs for many lag time constants (10 ms), the output
is the steady torque map <code>T(u, N)</code> and the fuel map.</p>
<p>Sign: <code>tau</code> is the torque the engine delivers to the dynamometer (the torque
flowing from the sensor's flange_a, on the engine side, to its flange_b).</p>
</html>"));
end EngineMap;
