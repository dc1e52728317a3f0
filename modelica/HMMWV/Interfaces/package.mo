within HMMWV;
package Interfaces "Connectors and partial models"
  annotation(Documentation(info="<html>
<p>Rotational flanges carry the angular speed <code>w</code> [rad/s] as potential variable and the
torque <code>tau</code> [N.m] as flow variable (positive into the component); translational flanges
carry the speed <code>v</code> [m/s] and the force <code>f</code> [N]. Using speed instead of angle as the
potential keeps every model free of angle states nobody needs (the paper's model is written in
speeds). Signal connectors are the usual <code>RealInput</code>/<code>RealOutput</code>.</p>
</html>"));
end Interfaces;
