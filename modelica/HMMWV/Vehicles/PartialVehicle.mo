within HMMWV.Vehicles;
partial model PartialVehicle "Engine with torque converter and driveline/chassis; the transmission goes between"
  parameter Integer surface(min=1, max=4) = 1 "Road surface: 1 dry tarmac, 2 wet tarmac, 3 snow, 4 ice"
    annotation(Dialog(group="Road"));
  input Real throttle(unit="1", min=0, max=1) "Throttle 0..1";
  input Real grade(unit="rad") "Road grade (positive uphill)";
  output Real v(unit="m/s") "Vehicle speed";
  output Real a(unit="m/s2") "Vehicle acceleration";
  output Real x(unit="m") "Distance travelled";
  output Real w_front(unit="rad/s") "Front wheel speed";
  output Real w_rear(unit="rad/s") "Rear wheel speed";
  output Real slip_front(unit="1") "Front wheel slip";
  output Real slip_rear(unit="1") "Rear wheel slip";
  output Real w_engine(unit="rad/s") "Engine speed";
  output Real tau_engine(unit="N.m") "Engine brake torque";
  output Real fuel_rate(unit="kg/s") "Fuel mass flow";
  output Real fuel_mass(unit="kg") "Fuel burnt";
  output Real w_turbine(unit="rad/s") "Turbine (transmission input) speed";
  output Real tau_turbine(unit="N.m") "Turbine torque";
  output Real w_prop(unit="rad/s") "Propeller-shaft (transmission output) speed";
  output Real tau_prop(unit="N.m") "Propeller-shaft torque";
  output Real ratio(unit="1") "Transmission ratio";
  HMMWV.Assemblies.EngineTorqueConverter engineTC "Engine and torque converter";
  HMMWV.Assemblies.DrivelineChassis chassis(surface=surface) "Driveline and chassis";
  HMMWV.Sensors.TorqueSensor turbineTorque "Turbine torque";
  HMMWV.Sensors.SpeedSensor turbineSpeed "Turbine speed";
  HMMWV.Sensors.TorqueSensor propTorque "Propeller-shaft torque";
  HMMWV.Sensors.SpeedSensor propSpeed "Propeller-shaft speed";
equation
  engineTC.throttle = throttle;
  chassis.grade = grade;
  connect(engineTC.flange_turbine, turbineTorque.flange_a);
  connect(turbineSpeed.flange, turbineTorque.flange_a);
  connect(propTorque.flange_b, chassis.flange_prop);
  connect(propSpeed.flange, chassis.flange_prop);
  v = chassis.v;
  a = chassis.a;
  x = chassis.x;
  w_front = chassis.w_front;
  w_rear = chassis.w_rear;
  slip_front = chassis.slip_front;
  slip_rear = chassis.slip_rear;
  w_engine = engineTC.w_engine;
  tau_engine = engineTC.tau_engine;
  fuel_rate = engineTC.fuel_rate;
  fuel_mass = engineTC.fuel_mass;
  w_turbine = turbineSpeed.w;
  tau_turbine = turbineTorque.tau;
  w_prop = propSpeed.w;
  tau_prop = propTorque.tau;
  annotation(Documentation(info="<html><p>Common part of <code>VehicleAT</code> and
<code>VehicleCVT</code>: the transmission is connected between <code>turbineTorque.flange_b</code>
and <code>propTorque.flange_a</code>, and the model extending this one sets <code>ratio</code>.</p></html>"));
end PartialVehicle;
