within HMMWV.Sensors;
model SpeedSensor "Ideal angular speed sensor"
  extends HMMWV.Interfaces.PartialOneFlange;
  HMMWV.Interfaces.RealOutput w(unit="rad/s") "Measured angular speed";
equation
  w = flange.w;
  flange.tau = 0;
  annotation(Documentation(info="<html><p><code>w = flange.w</code>, no torque taken.</p></html>"));
end SpeedSensor;
