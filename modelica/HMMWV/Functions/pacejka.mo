within HMMWV.Functions;
function pacejka "Pacejka magic formula, eq. (7): friction coefficient as a function of slip"
  input Real lambda(unit="1") "Longitudinal slip, eq. (6)";
  input Real k[4](each unit="1") "Coefficients k0, k1, k2, k3 of one surface (a row of Table 1)";
  output Real mu(unit="1") "Friction coefficient (odd in lambda)";
algorithm
  mu := k[3]*sin(k[2]*atan(k[1]*lambda - k[4]*(k[1]*lambda - atan(k[1]*lambda))));
  annotation(Documentation(info="<html>
<p>Eq. (7): <code>mu = k2 sin(k1 atan(k0 lambda - k3 (k0 lambda - atan(k0 lambda))))</code>.
The result is odd in <code>lambda</code>; with the slip definition (6) the tyre force on the vehicle
is <code>Fx = -mu Fz</code> (see <code>Components.Chassis.Axle</code>). The coefficients come as
one array so that a row of the surface table can be passed directly, <code>pacejka(slip, k[surface, :])</code>.</p>
</html>"));
end pacejka;
