"""Bad input: the exporter names the cause and the place; a generated FMU reports run-time
faults through the logger and returns an error instead of crashing."""
import os
import re
import subprocess
import sys

import pytest
from conftest import INDEX_MODELS, ROOT, TEST_MODELS, simulate_logged
from fmpy import simulate_fmu

from fmus.build import translate
from fmus.errors import ModelError


def line_of(text):
    """1-based line of the first line of ExporterTests.mo containing text."""
    with open(TEST_MODELS) as f:
        for number, line in enumerate(f, start=1):
            if text in line:
                return number
    raise AssertionError(text)


def export_error(model, path=TEST_MODELS):
    with pytest.raises(ModelError) as info:
        translate(path, model)
    return str(info.value)


def source_error(tmp_path, model, text):
    """The exporter's message for class `model` of a file <model>.mo holding text."""
    source = tmp_path / f"{model.split('.')[0]}.mo"
    source.write_text(text)
    return export_error(model, str(source))


@pytest.mark.slow
def test_unbalanced_model_names_the_undetermined_unknown():
    message = export_error("ExporterTests.Unbalanced")
    assert "not balanced: 1 equations for 2 unknowns" in message
    assert "der(x)" in message or " y" in message


def test_over_determined_model_names_the_extra_equation(tmp_path):
    source = tmp_path / "Over.mo"
    source.write_text("model Over\n  Real x(start = 0, fixed = true);\n  Real y;\nequation\n"
                      "  der(x) = y;\n  y = 1;\n  y = x;\nend Over;\n")
    message = export_error("Over", str(source))
    assert "not balanced: 3 equations for 2 unknowns" in message
    assert f"{source}:7: y = x" in message or f"{source}:6: y = 1" in message


def test_unsupported_construct_names_file_and_line():
    message = export_error("ExporterTests.Clocked")
    assert f"ExporterTests.mo:{line_of('    Clock c = Clock(0.1)')}" in message
    assert "unsupported construct: Clock variable c" in message and "exporter" in message


def test_a_whole_matrix_assigned_in_a_function_is_refused_naming_it(tmp_path):
    """`y := 2*x` of matrices in a function: only vectors are assigned element by element
    (Algorithms.array_assignment); a matrix is refused, naming the target and the line."""
    message = source_error(tmp_path, "Sized.M",
                           "package Sized\n  function f\n    input Real x[:, :];\n"
                           "    output Real y[size(x, 1), size(x, 2)];\n  algorithm\n"
                           "    y := 2*x;\n  end f;\n"
                           "  model M\n    Real y[2, 2];\n  equation\n"
                           "    y = f({{time, 1}, {2, 3}});\n  end M;\nend Sized;\n")
    assert "Sized.mo:6" in message, message
    assert "assignment of a whole array of more than one dimension to y in a function" in message


def test_a_whole_vector_in_a_scalar_assignment_is_refused_naming_it(tmp_path):
    """`s := x*y` of two vectors in a function (a scalar product the exporter does not expand)
    was printed as C that multiplies two pointers, and the build ended in the C compiler's
    message; now refused naming the array, the target and the line."""
    message = source_error(tmp_path, "Dot.M",
                           "package Dot\n  function dot\n    input Real x[:];\n"
                           "    input Real y[size(x, 1)];\n    output Real s;\n  algorithm\n"
                           "    s := x*y;\n  end dot;\n  model M\n"
                           "    Real z = dot({time, 1}, {2, 3});\n  end M;\nend Dot;\n")
    assert "Dot.mo:7" in message, message
    assert "the whole array x in the expression assigned to s" in message
    assert "C compiler" not in message


def test_syntax_error_points_at_the_source(tmp_path):
    source = tmp_path / "Broken.mo"
    source.write_text("model Broken\n  Real x;\nequation\n  der(x) = -x +;\nend Broken;\n")
    message = export_error("Broken", str(source))
    assert "Broken.mo" in message and ":4" in message


@pytest.mark.slow
def test_missing_file_and_unknown_model_are_named(tmp_path):
    assert "no-such.mo: no such file" in export_error("M", str(tmp_path / "no-such.mo"))
    assert "ExporterTests.NoSuchModel" in export_error("ExporterTests.NoSuchModel")


def ours(stderr: str) -> list:
    """The lines of the exporter's stderr less rumoca's own notes about its cache in the user's
    cache folder ("Rumoca cache auto-prune: ...", printed when that cache outgrows its limit)."""
    return [line for line in stderr.splitlines() if not line.startswith("Rumoca cache ")]


@pytest.mark.slow
def test_command_line_reports_error_and_writes_nothing(tmp_path):
    out = tmp_path / "x.fmu"
    result = subprocess.run([sys.executable, "-m", "fmus", "build", TEST_MODELS,
                             "ExporterTests.Unbalanced", "-o", str(out)],
                            cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 1
    assert ours(result.stderr)[0].startswith("error: ") and "not balanced" in result.stderr
    assert not out.exists() and not list(tmp_path.iterdir())


@pytest.mark.slow
def test_command_line_prints_warnings_and_builds(tmp_path):
    """The static state selection of an index-reduced model is reported, the FMU written."""
    out = tmp_path / "Pendulum.fmu"
    result = subprocess.run([sys.executable, "-m", "fmus", "build", INDEX_MODELS,
                             "IndexReductionTests.Pendulum", "-o", str(out), "--no-binary"],
                            cwd=ROOT, capture_output=True, text=True,
                            env={**os.environ, "MODELICAPATH": os.path.join(ROOT, "modelica")})
    assert result.returncode == 0 and out.exists()
    assert ours(result.stderr)[0].startswith("warning: ") and "chose the states x, vx" in result.stderr


@pytest.mark.slow
def test_command_line_help():
    result = subprocess.run([sys.executable, "-m", "fmus", "build", "--help"], cwd=ROOT,
                            capture_output=True, text=True)
    assert result.returncode == 0 and "package directory" in result.stdout


def run_with_log(fmu, interface, start_values):
    """The log of a run of 1 s that fails."""
    result, log = simulate_logged(fmu, fmi_type=interface, stop_time=1.0, output_interval=0.01,
                                  start_values=start_values)
    assert result is None
    return log


@pytest.mark.slow
def test_an_fmu_logs_after_a_run_with_a_logger_of_its_own(test_fmu):
    """fmpy's logger proxy kept pointing at the freed callback of a run with its own logger: the
    next FMU that logged through fmpy's default callbacks crashed the process (a segmentation
    fault, so the check runs in a process of its own).  simulate_logged restores it."""
    script = ("import gc, sys\n"
              "from conftest import simulate_logged\n"
              "from fmpy import simulate_fmu\n"
              "simulate_logged(sys.argv[1], stop_time=0.1, debug_logging=True)\n"
              "gc.collect()\n"
              "try:\n"
              "    simulate_fmu(sys.argv[1], stop_time=1.0, start_values={'fault': 1})\n"
              "except Exception:\n"
              "    print('failed, as it should, and logged')\n")
    result = subprocess.run([sys.executable, "-c", script, test_fmu("Faults")],
                            cwd=os.path.join(ROOT, "tests"), capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stderr
    assert "failed, as it should, and logged" in result.stdout and "der(x)" in result.stdout


# fmpy's CVode callback raises inside C on the discarded step; pytest reports it as unraisable.
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_nan_derivative_is_an_error_naming_the_variable(test_fmu, interface):
    log = run_with_log(test_fmu("Faults"), interface, {"fault": 1})
    assert "der(x)" in log
    assert "t=0.5" in log or "t = 0.5" in log


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_newton_failure_is_an_error_naming_the_unknown(test_fmu, interface):
    log = run_with_log(test_fmu("Faults"), interface, {"fault": 2})
    assert "z" in log and "block" in log


def test_unstable_fixed_step_is_discarded_with_a_hint(test_fmu):
    """RK4 at h = 10 ms on a mode of 2000 1/s (k h = 20, far beyond its stability limit 2.79):
    x grows by 5500 per step until it is not finite (in 0.8 s), and the discarded step says
    what to change."""
    log = run_with_log(test_fmu("Quadrature"), "CoSimulation",
                       {"k": 2000.0, "solver.method": 4})
    assert "step discarded" in log and "is not finite" in log
    assert "solver.step" in log and "solver.method 1 or 2" in log


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_subscript_out_of_range_in_a_function_is_an_error(test_fmu, interface):
    """As in an equation: the evaluation fails, naming the function, instead of going on with
    the subscript clamped into the array."""
    fmu = test_fmu("FunctionSubscript")
    result = simulate_fmu(fmu, fmi_type=interface, stop_time=0.1, start_values={"i": 3},
                          output=["y"])
    assert list(result["y"]) == [30.0] * len(result)
    log = run_with_log(fmu, interface, {"i": 4})
    assert "function pick: a subscript is out of range at t = 0" in log


def simulate_with_log(fmu, start_values, **kwargs):
    """(result, log text) of a Co-Simulation run of 0.1 s that succeeds."""
    result, log = simulate_logged(fmu, stop_time=0.1, output_interval=0.01,
                                  start_values=start_values, **kwargs)
    assert result is not None, log
    return result, log


def test_generated_ranges_and_solver_limits_reach_the_runtime(test_fmu):
    """modelDescription.xml and model.c agree: an input outside its min/max is used, with one
    warning; a solver.step below its minimum is refused; solver.maxSteps bounds a step."""
    from fmpy import read_model_description
    fmu = test_fmu("FunctionSubscript")
    variables = {v.name: v for v in read_model_description(fmu).modelVariables}
    assert (variables["u"].min, variables["u"].max) == ("0.0", "1.0")
    assert variables["solver.step"].min == "0.0"
    assert (variables["solver.maxSteps"].start, variables["solver.maxSteps"].min) == \
        ("100000", "1")
    assert "at least 1e-12 s" in variables["solver.step"].description
    result, log = simulate_with_log(fmu, {"u": 2.0})
    assert list(result["y"]) == [22.0] * len(result)
    assert log.count("u = 2 is outside its range [0, 1]") == 1
    assert "solver.step = 1e-20 is below the smallest step, 1e-12 s" in \
        run_with_log(fmu, "CoSimulation", {"solver.step": 1e-20})
    assert "more than solver.maxSteps = 100000" in \
        run_with_log(fmu, "CoSimulation", {"solver.method": 4, "solver.step": 1e-9})


def test_rumoca_error_is_placed_in_the_models_own_class(tmp_path):
    """rumoca names the unresolved 'x' without a place: the exporter finds it in the model's
    class, not at the first 'x' of the file (a description in another model)."""
    package = tmp_path / "Lib"
    package.mkdir()
    (package / "package.mo").write_text(
        "package Lib\n  model A \"uses x fine\"\n    Real x(start = 1, fixed = true);\n"
        "  equation\n    der(x) = -x;\n  end A;\n  model B\n    Real y(start = 1, fixed = true);\n"
        "  equation\n    der(y) = -x;\n  end B;\nend Lib;\n")
    message = export_error("Lib.B", str(package))
    assert "unresolved component reference: 'x'" in message
    assert f"{package / 'package.mo'}:10: 'x' is used here" in message
    assert ":2:" not in message and ":3:" not in message


@pytest.mark.parametrize("body,explanation", [
    ("  Real x(start = 1, fixed = true);\n  Real y;\nequation\n  der(x + y) = 1;\n  y = time;",
     "der() of an expression"),
    ("  Real y;\n  Real z;\nalgorithm\n  y := time;\n  z := 2 * time;",
     "an algorithm section that assigns several variables"),
])
def test_rumoca_limits_are_explained(tmp_path, body, explanation):
    message = source_error(tmp_path, "Limit", f"model Limit\n{body}\nend Limit;\n")
    assert "rumoca could not compile Limit" in message
    assert "This is a limit of rumoca 0.10.2 (the Modelica front end)" in message
    assert explanation in message


def test_integer_of_an_enumeration_variable_is_explained(tmp_path):
    message = source_error(tmp_path, "EnumInteger",
                           "model EnumInteger\n  type E = enumeration(a, b);\n"
                           "  E e = if time > 1 then E.b else E.a;\n  Integer k;\nequation\n"
                           "  k = Integer(e);\nend EnumInteger;\n")
    assert "limit of rumoca 0.10.2" in message and "Integer() of an enumeration" in message


def test_a_rumoca_panic_is_a_model_error(tmp_path):
    """rumoca 0.10.2 panics (a pyo3 PanicException, not an Exception) on this reduction."""
    message = source_error(tmp_path, "Panic",
                           "model Panic\n  parameter Real A[2, 2] = [1, 0; 0, 2];\n"
                           "  Real x[2](each start = 1, each fixed = true);\nequation\n"
                           "  for i in 1:2 loop\n    der(x[i]) = -sum(A[i, j] * x[j] for j in 1:2);\n"
                           "  end for;\nend Panic;\n")
    assert "rumoca 0.10.2 failed inside on Panic" in message


def test_external_function_is_named_as_an_exporter_limit(tmp_path):
    message = source_error(tmp_path, "Ext",
                           "model Ext\n  function f\n    input Real u;\n    output Real y;\n"
                           "  external \"C\" y = sin(u);\n  end f;\n  Real y;\nequation\n"
                           "  y = f(time);\nend Ext;\n")
    assert "Ext.mo:2: unsupported construct: external function" in message


def test_string_variable_and_incompatible_display_unit_are_named(tmp_path):
    assert "String variable s" in source_error(
        tmp_path, "Str", "model Str\n  String s = \"a\";\n  Real y;\nequation\n"
                         "  y = if s == \"a\" then 1 else 0;\nend Str;\n")
    message = source_error(tmp_path, "Disp",
                           "model Disp\n  Real v(unit = \"m/s\", displayUnit = \"degC\") = time;\n"
                           "end Disp;\n")
    assert "Disp.mo:2: v: displayUnit degC is not a unit of the same quantity as m/s" in message


def test_array_built_in_inside_a_function_is_named(tmp_path):
    message = source_error(tmp_path, "Inside.M",
                           "package Inside\n  function f\n    input Real x[:];\n    output Real y;\n"
                           "  algorithm\n    y := max(x);\n  end f;\n  model M\n    Real y;\n"
                           "  equation\n    y = f({time, 1});\n  end M;\nend Inside;\n")
    assert "Inside.mo:6: unsupported construct: max() inside a function" in message



@pytest.mark.parametrize("declaration", ["Real m[2, 3] = [M, {1, 2, 3}] * time",
                                         "Real m[3, 2] = [M; 1, 2, 3] * time"])
def test_matrix_constructor_with_blocks_that_do_not_fit_is_refused(tmp_path, declaration):
    """rumoca rejects the shapes; the exporter's own check (below) stands behind it."""
    text = ("model Blocks\n  parameter Real M[2, 2] = [1, 2; 3, 4];\n"
            f"  {declaration};\nend Blocks;\n")
    assert "shape mismatch" in source_error(tmp_path, "Blocks", text)


def test_matrix_concatenation_checks_the_blocks_dimensions():
    from fmus import ir
    from fmus.frontend import arrays
    M = arrays.Array((2, 2), tuple(ir.Const(k) for k in range(4)))
    v = arrays.Array((3,), tuple(ir.Const(k) for k in range(3)))
    with pytest.raises(arrays.ShapeError, match=re.escape(
            "[A, B]: the blocks of a row must have the same number of rows (MLS 10.4.2), not "
            "blocks of shapes [2, 2], [3, 1]")):
        arrays.matrix_concatenation(2, [M, v])
    with pytest.raises(arrays.ShapeError, match=re.escape(
            "[A; B]: the rows must have the same number of columns (MLS 10.4.2), not blocks "
            "of shapes [2, 2], [1, 1]")):
        arrays.matrix_concatenation(1, [M, ir.Const(1.0)])


def test_subscript_out_of_range_in_a_branch_that_may_be_taken_is_refused(tmp_path):
    """A branch whose condition is known only at run time may be taken: T[4] of a T[3] is refused
    there (a branch decided when the model is translated is dropped: test_constructs)."""
    message = source_error(tmp_path, "Reach",
                           "model Reach\n  parameter Integer n = 3;\n"
                           "  Real T[n](each start = 1, each fixed = true);\nequation\n"
                           "  for i in 1:n loop\n"
                           "    der(T[i]) = (if time > 1 then T[i + 1] else 0) - T[i];\n"
                           "  end for;\nend Reach;\n")
    assert ("Reach.mo:6: subscript [4] out of range for T[3], in a branch of an if-expression "
            "that may be taken (its condition is known only at run time)") in message


_OSCILLATOR = ("package Merge\n  model Oscillator\n    parameter Real k = 1;\n    Real phi(start = 0);\n"
               "    Real w(start = 0, fixed = true);\n  equation\n    der(phi) = w;\n"
               "    der(w) = -k * phi;\n  end Oscillator;\n  model Pair\n    Oscillator inertia2;\n"
               "  end Pair;\n  model First\n    parameter Boolean fixPhi = true;\n"
               "    parameter Real phi0 = 0.5;\n    Pair pair(inertia2({first}));\n  end First;\n"
               "  model Second\n    extends First({second});\n  end Second;\nend Merge;\n")


@pytest.mark.parametrize("first,second,name,attribute,line", [
    ("phi(fixed = fixPhi or phi0 > 1)", "pair(inertia2(phi(start = 1)))",   # rumoca drops it
     "phi", "fixed = fixPhi or phi0 > 1", 16),
    ("k = phi0", "pair(inertia2(w(start = 1)))", "k", "= phi0", 16),   # rumoca: Oscillator's k
    ("phi(fixed = true, start = phi0)", "pair.inertia2.phi(start = 2 * phi0)",   # First's wins
     "phi", "start = 2 * phi0", 19),
])
def test_modification_rumoca_merges_wrongly_is_refused_unless_a_literal(tmp_path, first, second,
                                                                        name, attribute, line):
    """A literal, or for fixed a parameter bound to one, is restored (test_constructs);
    another expression is refused, naming the variable, the modification and the rule."""
    text = _OSCILLATOR.format(first=first, second=second)
    message = source_error(tmp_path, "Merge.Second", text)
    assert f"Merge.mo:{line}: pair.inertia2.{name}: rumoca" in message
    assert (f"drops or overrides the modification {attribute}, which applies (MLS 7.2.3: "
            "modifications are merged attribute by attribute, the outer one first)") in message


_EXTERNAL_OBJECT = """package Tables
  package Internal
    class Table "an external object"
      extends ExternalObject;
      function constructor
        input Real a;
        output Table table;
      external "C" table = tableInit(a);
      end constructor;
      function destructor
        input Table table;
      external "C" tableFree(table);
      end destructor;
    end Table;
    function value
      input Table table;
      input Real u;
      output Real y;
    external "C" y = tableValue(table, u);
    end value;
  end Internal;
  model Friction
    import Tables.Internal.{Table, value};
    parameter Table table = Table(2);
    parameter Real mu0 = value(table, 0) "as MSL's Clutch: rumoca miscounts its equations";
    Real mu;
  equation
    mu = value(table, time);
  end Friction;
  model Uses
    Friction friction;
    Real x(start = 1, fixed = true);
  equation
    der(x) = -friction.mu * x;
  end Uses;
end Tables;
"""


def test_external_object_is_refused_naming_the_component(tmp_path):
    """rumoca fails on some external objects (MLS 12.9.7) with a message about its own
    internals, or reports the model unbalanced where a parameter is bound to a function of
    the object (`mu0 = value(table, 0)`, as the MSL's Clutch).  The exporter rewrites that
    binding for rumoca in the copy of a library it gives it (object_parameters), not in the
    user's own sources, which rumoca reads as they are: here it names the component."""
    message = source_error(tmp_path, "Tables.Uses", _EXTERNAL_OBJECT)
    assert ("Tables.mo:24: friction.table: rumoca 0.10.2 cannot compile Tables.Uses with this "
            "external object (Tables.Internal.Table extends ExternalObject, MLS 12.9.7)") in message
