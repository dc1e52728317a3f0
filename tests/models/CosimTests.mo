within;
package CosimTests "Models for testing the co-simulation master"
  model MassA "Mass 1 on a spring to ground, pushed by the coupling force"
    parameter Real m1(unit = "kg") = 1 "Mass";
    parameter Real k1(unit = "N/m") = 10 "Spring to ground";
    input Real f_coupling(unit = "N") "Force of the coupling spring on mass 1";
    output Real x1(unit = "m", start = 1, fixed = true) "Position";
    output Real v1(unit = "m/s", start = 0, fixed = true) "Velocity";
  equation
    der(x1) = v1;
    m1 * der(v1) = -k1 * x1 + f_coupling;
    annotation(Documentation(info = "<html><p>Half of a split two-mass oscillator.</p></html>"));
  end MassA;

  model MassB "Mass 2 on a spring to ground and a coupling spring to mass 1"
    parameter Real m2(unit = "kg") = 2 "Mass";
    parameter Real k2(unit = "N/m") = 20 "Spring to ground";
    parameter Real kc(unit = "N/m") = 15 "Coupling spring";
    input Real x1(unit = "m") "Position of mass 1";
    output Real f_coupling(unit = "N") "Force of the coupling spring on mass 1";
    output Real x2(unit = "m", start = 0, fixed = true) "Position";
    output Real v2(unit = "m/s", start = 0, fixed = true) "Velocity";
  equation
    der(x2) = v2;
    m2 * der(v2) = -k2 * x2 - f_coupling;
    f_coupling = kc * (x2 - x1);
    annotation(Documentation(info = "<html><p>The other half; its output f_coupling depends
    directly on its input x1.</p></html>"));
  end MassB;
  model PassThrough "A trivial FMU: output = input, no states (for the master's overhead)"
    input Real u "Input";
    output Real y "Equals u";
  equation
    y = u;
    annotation(Documentation(info = "<html><p>Costs the FMU nothing per step.</p></html>"));
  end PassThrough;
  annotation(Documentation(info = "<html><p>Split mass-spring system with a closed-form
  solution, and a trivial FMU.</p></html>"));
end CosimTests;
