within;
package MslTableTests "The MSL's tables (Modelica.Blocks.Sources.CombiTimeTable): external objects and external C functions, built with the MSL as --library"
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

  annotation(Documentation(info = "<html><p>Test models of tests/test_msl.py.</p></html>"));
end MslTableTests;
