within HMMWV.Sources;
model Speed "Prescribed angular speed (ideal speed source)"
  extends HMMWV.Interfaces.PartialOneFlange;
  HMMWV.Interfaces.RealInput w_ref(unit="rad/s") "Prescribed flange speed";
equation
  flange.w = w_ref;
  annotation(Documentation(info="<html><p>Imposes <code>flange.w = w_ref</code>; the flange torque
follows from the connected components. Massless: it must be connected to components without
an inertia rigidly coupled to it (which keeps the models index-1).</p></html>"));
end Speed;
