within;
package MslTableTests "The MSL's tables (Modelica.Blocks.Sources.CombiTimeTable, the friction table of Rotational.Components.Clutch): external objects and external C functions, built with the MSL as --library"
  model TimeTable "y follows the table by linear segments, and the last two points beyond it"
    Modelica.Blocks.Sources.CombiTimeTable source(table = [0, 0; 1, 1; 2, 4; 3, 9],
      smoothness = Modelica.Blocks.Types.Smoothness.LinearSegments);
    Real y = source.y[1] "the table's value";
    annotation(Documentation(info = "<html><p>Closed form: the piecewise linear interpolation of the table, continued by its last segment.</p></html>"));
  end TimeTable;

  model TimesNotIncreasing "a table whose times go back: the MSL's C code refuses it (ModelicaError)"
    Modelica.Blocks.Sources.CombiTimeTable source(table = [0, 0; 2, 1; 1, 4]);
    Real y = source.y[1] "the table's value";
    annotation(Documentation(info = "<html><p>The constructor of the table fails with the MSL's message.</p></html>"));
  end TimesNotIncreasing;

  model IntegerSteps "Blocks.Sources.IntegerTable: a CombiTimeTable of constant segments from startTime = -inf"
    Modelica.Blocks.Sources.IntegerTable integerTable(table = [0, 0; 1, 2; 2, 4; 3, 6; 4, 4; 6, 2]) "the steps";
    Integer y = integerTable.y "the table's value";
    annotation(Documentation(info = "<html><p>Closed form: 0, 2, 4, 6, 4 from t = 0, 1, 2, 3, 4, and 2 from t = 6 on (HoldLastPoint). The table's next event is computed by a when-clause on initial() before its value is read (MLS 8.6); read first, the MSL's C code indexed out of its bounds and the FMU crashed.</p></html>"));
  end IntegerSteps;

  model ClutchOfTwoInertias "two inertias, one spinning, joined by a closed clutch: they slide, then lock"
    Modelica.Mechanics.Rotational.Components.Inertia fast(J = 1, w(start = 10, fixed = true), phi(start = 0, fixed = true)) "spins at 10 rad/s";
    Modelica.Mechanics.Rotational.Components.Inertia still(J = 1, w(start = 0, fixed = true), phi(start = 0, fixed = true)) "at rest";
    Modelica.Mechanics.Rotational.Components.Clutch clutch(fn_max = 10) "friction coefficient 0.5 (the default table mu_pos = [0, 0.5])";
    Modelica.Blocks.Sources.Constant force(k = 1) "the clutch fully closed";
  equation
    connect(fast.flange_b, clutch.flange_a);
    connect(clutch.flange_b, still.flange_a);
    connect(force.y, clutch.f_normalized);
    annotation(Documentation(info = "<html><p>Closed form: the sliding torque mu*fn = 0.5*10 = 5 N.m decelerates the fast inertia and accelerates the other at 5 rad/s2 until t = 1 s, when both turn at 5 rad/s and the clutch locks. The clutch's mu0 is bound to a function of its friction table (an external object), which rumoca 0.10.2 miscounts (fmus/frontend/object_parameters.py).</p></html>"));
  end ClutchOfTwoInertias;

  annotation(Documentation(info = "<html><p>Test models of tests/test_msl.py.</p></html>"));
end MslTableTests;
