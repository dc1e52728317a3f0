within HMMWV.Sensors;
model TorqueSensor "Ideal torque sensor between two flanges"
  extends HMMWV.Interfaces.PartialTwoFlanges;
  HMMWV.Interfaces.RealOutput tau(unit="N.m") "Torque transmitted from flange_a to flange_b";
equation
  flange_a.w = flange_b.w;
  flange_a.tau + flange_b.tau = 0;
  tau = flange_a.tau;
  annotation(Documentation(info="<html><p>Rigid massless connection; <code>tau</code> is the torque
flowing in at <code>flange_a</code> and out at <code>flange_b</code> (positive when the component on the
flange_a side drives the one on the flange_b side).</p></html>"));
end TorqueSensor;
