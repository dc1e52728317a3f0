within HMMWV;
package Sources "Prescribed speed and torque"
  annotation(Documentation(info="<html><p>Sources that drive an acausal flange from a causal signal.
With the sensors of <code>HMMWV.Sensors</code> they form the causal ports of the subsystem FMUs:
a port that receives a speed drives a <code>Speed</code> source, a port that receives a torque drives
a <code>Torque</code> source.</p></html>"));
end Sources;
