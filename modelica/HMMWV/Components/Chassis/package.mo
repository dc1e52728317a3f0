within HMMWV.Components;
package Chassis "Axles with Pacejka tyres and the vehicle body (eqs. (1)-(8), Tables 1 and 3)"
  annotation(Documentation(info="<html><p>Two lumped axles (two wheels each) and a body with load
transfer, drag and grade.</p></html>"));
end Chassis;
