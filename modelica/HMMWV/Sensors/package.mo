within HMMWV;
package Sensors "Ideal speed and torque sensors"
  annotation(Documentation(info="<html><p>Ideal sensors turning flange quantities into signals.</p></html>"));
end Sensors;
