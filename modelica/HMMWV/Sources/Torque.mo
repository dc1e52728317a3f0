within HMMWV.Sources;
model Torque "Prescribed torque (ideal torque source)"
  extends HMMWV.Interfaces.PartialOneFlange;
  HMMWV.Interfaces.RealInput tau(unit="N.m") "Torque driving the connected component";
equation
  flange.tau = -tau;
  annotation(Documentation(info="<html><p>Drives the connected component with the torque
<code>tau</code> (<code>flange.tau = -tau</code>: the source is acted on by the reaction).</p></html>"));
end Torque;
