within;
package SolverTests "How blocks of equations are solved"
  model PredatorPreySteadyState "Lotka-Volterra started in a steady state (initial equations)"
    parameter Real a(unit = "1/s") = 1 "Prey growth rate";
    parameter Real b(unit = "1/s") = 2 "Predation rate";
    parameter Real c(unit = "1/s") = 4 "Predator growth per prey";
    parameter Real d(unit = "1/s") = 3 "Predator death rate";
    Real x(start = 0) "Prey";
    Real y(start = 0) "Predators";
  equation
    der(x) = x * (a - b * y);
    der(y) = y * (c * x - d);
  initial equation
    der(x) = 0;
    der(y) = 0;
    annotation(Documentation(info = "<html><p>The initialization problem is one block in x and
y.  Tearing it by solving der(x) = x (a - b y) for y divides by x b, which is zero at the start
value x = 0; the exporter keeps both unknowns in Newton's method instead.  From (0, 0) the
steady state is (0, 0); from (1, 1) it is (d/c, a/b).</p></html>"));
  end PredatorPreySteadyState;

  model PredatorPrey "Lotka-Volterra oscillation: its first integral is conserved"
    parameter Real a(unit = "1/s") = 1 "Prey growth rate";
    parameter Real b(unit = "1/s") = 2 "Predation rate";
    parameter Real c(unit = "1/s") = 4 "Predator growth per prey";
    parameter Real d(unit = "1/s") = 3 "Predator death rate";
    Real x(start = 1, fixed = true) "Prey";
    Real y(start = 1, fixed = true) "Predators";
    output Real V "c x - d log(x) + b y - a log(y), constant";
  equation
    der(x) = x * (a - b * y);
    der(y) = y * (c * x - d);
    V = c * x - d * log(x) + b * y - a * log(y);
    annotation(Documentation(info = "<html><p>V is a first integral of the system.</p></html>"));
  end PredatorPrey;
  model SmallDecay "a state of size 1e-6 with its nominal value: an importer's integrator scales its absolute tolerance by it"
    parameter Real size = 1e-6 "The state's size, its nominal value";
    Real x(start = size, fixed = true, nominal = size) "1e-6 exp(-t)";
    Real y(start = 1, fixed = true) "exp(-t), nominal 1";
  equation
    der(x) = -x;
    der(y) = -y;
    annotation(Documentation(info = "<html><p>x = 1e-6 exp(-t), y = exp(-t); fmi2GetNominalsOfContinuousStates gives 1e-6 and 1.</p></html>"));
  end SmallDecay;
  annotation(Documentation(info = "<html><p>Test models of the solver.</p></html>"));
end SolverTests;
