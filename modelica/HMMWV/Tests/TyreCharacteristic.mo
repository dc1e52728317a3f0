within HMMWV.Tests;
model TyreCharacteristic "Probe: magic formula (7) for the four surfaces of Table 1, and the slip (6)"
  parameter Real k[4, 4](each unit="1") = [10, 1.9, 1.0, 0.97; 12, 2.3, 0.82, 1.0; 5, 2.0, 0.3, 1.0; 4, 2.0, 0.1, 1.0]
    "Pacejka k0..k3 (columns) per surface (rows); the test sets the values the Vehicle FMU exposes";
  parameter Real v_eps(unit="m/s") = 0.1 "Slip regularisation speed, as in Components.Chassis.Axle";
  input Real lambda(unit="1") "Slip fed to the magic formula";
  input Real v(unit="m/s") "Vehicle (hub) speed for the slip";
  input Real vw(unit="m/s") "Wheel circumferential speed w R for the slip";
  output Real mu_dry(unit="1") "Friction coefficient, dry tarmac (row 1)";
  output Real mu_wet(unit="1") "Friction coefficient, wet tarmac (row 2)";
  output Real mu_snow(unit="1") "Friction coefficient, snow (row 3)";
  output Real mu_ice(unit="1") "Friction coefficient, ice (row 4)";
  output Real slip(unit="1") "Slip (6) of v and vw, regularised as in the axle";
equation
  mu_dry = HMMWV.Functions.pacejka(lambda, k[1, :]);
  mu_wet = HMMWV.Functions.pacejka(lambda, k[2, :]);
  mu_snow = HMMWV.Functions.pacejka(lambda, k[3, :]);
  mu_ice = HMMWV.Functions.pacejka(lambda, k[4, :]);
  slip = HMMWV.Functions.wheelSlip(v, vw, v_eps);
  annotation(Documentation(info="<html>
<p>Calls the two functions <code>Components.Chassis.Axle</code> uses, the same way it calls them
(<code>pacejka(slip, k[surface, :])</code>, <code>wheelSlip(v, w R, v_eps)</code>), with the slip and
the two speeds as inputs, so that mu(lambda) can be sampled on a fine grid. No states.</p>
</html>"));
end TyreCharacteristic;
