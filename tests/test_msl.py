"""The MSL conformance suite (conformance/): csv-compare's tube criterion against hand-made
cases, the child runner's time limit and memory, reading the reference folders, and the
regression check: every example of conformance/msl_passing.txt is built, run in the modes
listed there and must stay inside csv-compare's tube around its reference (../shared/msl);
and the constructs MSL examples need, each in its minimal case (tests/models/MslNeedsTests.mo)
against a closed form."""
import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest
from conftest import MODELS

from conformance import child, msl, tube
from fmus import cache
from fmus.errors import ModelError

# A test that needs the MSL and its reference results fails without them, never skips.
needs_msl = pytest.mark.usefixtures("msl_material")


@pytest.fixture
def msl_material():
    if not os.path.isdir(os.path.join(msl.REPO, msl.REFERENCES)):
        pytest.fail(f"{msl.MSL} (beside the repository) is missing: the MSL and its reference results")


# ---- the tube ---------------------------------------------------------------------------

def test_tube_size_is_csv_compares_legacy_base_times_the_tolerance():
    t = np.array([0.0, 1.0, 2.0])
    size = tube.tube_size(t, np.array([3.0, 5.0, 4.0]))
    assert size.dt == pytest.approx(2e-3 * 2.0)
    assert size.dy == pytest.approx(2e-3 * 3.0)     # max(range 2, |y_min| 3)
    size = tube.tube_size(t, np.array([-5.0, -3.0, -4.0]))
    assert size.dy == pytest.approx(2e-3 * 5.0)     # |y_min| = 5 beats the range 2
    assert tube.tube_size(t, np.zeros(3)).dy == pytest.approx(2e-3 * 1e-3)   # the nominal value
    assert tube.tube_size(t, np.zeros(3), nominal=1e-12).dy == pytest.approx(2e-15)


def test_a_ramp_shifted_in_time_by_less_than_the_tube_passes_and_by_more_fails():
    t_ref = np.linspace(0.0, 10.0, 1001)
    y_ref = t_ref.copy()                            # dt = 0.02 s, dy = 0.02
    t = np.linspace(1.0, 10.0, 451)
    # Shifted by 0.03 s: the rectangles reach 0.02 s and 0.02 up, together 0.04 along a unit slope.
    assert tube.compare(t, t - 0.03, t_ref, y_ref).passed
    late = tube.compare(t, t - 0.05, t_ref, y_ref)
    assert not late.passed and late.outside == 451
    # At t = 1: the window [0.98, 1.02] holds values down to 0.98, less dy: 0.96; 0.95 is 0.01 below.
    assert late.first_time == pytest.approx(1.0)
    assert late.max_deviation == pytest.approx(0.01, abs=1e-9)
    # Where the window is cut off by the reference's start, so is the tube: at t = 0 it is 0 - dy.
    early = tube.compare(np.array([0.0]), np.array([-0.03]), t_ref, y_ref)
    assert not early.passed and early.first_deviation == pytest.approx(0.01)


def test_a_step_may_come_early_or_late_by_the_half_width_of_the_tube():
    t_ref = np.array([0.0, 0.5, 0.5, 1.0])          # a jump at 0.5 s, as Dymola writes an event
    y_ref = np.array([0.0, 0.0, 1.0, 1.0])          # dt = 2e-3 s, dy = 2e-3
    t = np.linspace(0.0, 1.0, 10001)
    assert tube.compare(t, (t >= 0.5015).astype(float), t_ref, y_ref).passed
    assert tube.compare(t, (t >= 0.4985).astype(float), t_ref, y_ref).passed
    verdict = tube.compare(t, (t >= 0.503).astype(float), t_ref, y_ref)
    assert not verdict.passed
    assert 0.502 < verdict.first_time < 0.503
    assert verdict.first_deviation == pytest.approx(1.0 - 2e-3)


def test_a_value_just_outside_the_height_fails_and_nan_is_outside():
    t_ref = np.linspace(0.0, 1.0, 11)
    y_ref = np.full(11, 2.0)                        # constant: base |y_min| = 2, dy = 4e-3
    assert tube.compare(t_ref, y_ref + 3.9e-3, t_ref, y_ref).passed
    above = tube.compare(t_ref, y_ref + 4.1e-3, t_ref, y_ref)
    assert not above.passed and above.outside == 11
    assert above.first_deviation == pytest.approx(1e-4)
    y = y_ref.copy()
    y[5] = np.nan
    nan = tube.compare(t_ref, y, t_ref, y_ref)
    assert nan.outside == 1 and nan.first_time == pytest.approx(0.5) and nan.max_deviation == np.inf


def test_result_points_beyond_the_reference_are_not_checked():
    t_ref = np.linspace(0.0, 1.0, 11)
    t = np.array([-0.5, 0.0, 1.0, 1.5])
    verdict = tube.compare(t, np.array([9.0, 0.0, 0.0, 9.0]), t_ref, np.zeros(11))
    assert verdict.passed and verdict.checked == 2


def test_the_tube_is_the_extreme_of_the_reference_over_the_window():
    rng = np.random.default_rng(7)
    t_ref = np.sort(rng.uniform(0.0, 1.0, 200))
    y_ref = np.cumsum(rng.normal(size=200))
    size = tube.TubeSize(0.03, 0.1)
    t = np.linspace(t_ref[0], t_ref[-1], 777)
    lower, upper = tube.tube_bounds(t_ref, y_ref, t, size)
    dense = np.linspace(t_ref[0], t_ref[-1], 200001)   # the polyline, finely sampled
    values = np.interp(dense, t_ref, y_ref)
    for k in range(0, 777, 37):
        window = (dense >= t[k] - size.dt) & (dense <= t[k] + size.dt)
        assert upper[k] == pytest.approx(values[window].max() + 0.1, abs=1e-2)
        assert lower[k] == pytest.approx(values[window].min() - 0.1, abs=1e-2)


# ---- the child runner ---------------------------------------------------------------------

@pytest.mark.slow
def test_a_child_is_killed_at_its_time_limit_and_its_peak_memory_is_its_own():
    slow = child.run([sys.executable, "-c", "import time; time.sleep(30)"], timeout=1.0)
    assert slow.timed_out and slow.seconds < 10 and "time limit" in slow.ended()
    # measured from a small parent, as make msl's runner is: Linux's ru_maxrss keeps the larger
    # of the child's peak and the resident size of the image it was started from (the parent's
    # copy, before exec), so a test process holding cycle runs would be counted instead
    measure = ("import sys; from conformance import child; big = child.run([sys.executable, '-c', "
               "\"b = bytearray(300 * 2**20); b[::4096] = b'x' * len(b[::4096])\"], timeout=60); "
               "print(big.returncode, big.ended() or 'ok', big.peak_rss_bytes)")
    measured = subprocess.run([sys.executable, "-c", measure], cwd=msl.REPO, capture_output=True,
                              text=True, timeout=120)
    returncode, ended, peak = measured.stdout.split()
    assert (returncode, ended) == ("0", "ok"), measured.stderr
    assert 300 * 2**20 < int(peak) < 600 * 2**20
    crash = child.run([sys.executable, "-c", "import os, signal; os.kill(os.getpid(), signal.SIGSEGV)"],
                      timeout=60)
    assert crash.ended() == "died of SIGSEGV"


# ---- the reference material -----------------------------------------------------------------

def test_experiment_settings_are_read_in_both_formats(tmp_path):
    old = tmp_path / "old.txt"
    old.write_text('StartTime=0\nStopTime=1.5 // from model\nInterval=0.0005 // used annotation\n'
                   'Tolerance=1e-06 // used default\nsimulateModel(startTime=9, stopTime=9);\n')
    assert msl.read_experiment(str(old)) == msl.Experiment(0.0, 1.5, 0.0005, 1e-6)
    new = tmp_path / "new.txt"
    new.write_text("StartTime = 0.0    // set by user\nStopTime = 20.0    // from experiment "
                   "annotation\nInterval = 0.002    // x\nTolerance = 1e-10    // y\n")
    assert msl.read_experiment(str(new)) == msl.Experiment(0.0, 20.0, 0.002, 1e-10)
    (tmp_path / "bad.txt").write_text("StartTime=0\nStopTime=1\n")
    with pytest.raises(ValueError, match="Interval, Tolerance"):
        msl.read_experiment(str(tmp_path / "bad.txt"))


@needs_msl
def test_the_reference_folders_hold_110_examples_105_with_results():
    examples = msl.find_examples()
    assert len(examples) == 110
    assert sum(e.csv is not None for e in examples) == 105
    assert {e.sublibrary for e in examples} == set(msl.SUBLIBRARIES)
    clutches = next(e for e in examples if e.name == "Modelica.Mechanics.Rotational.Examples.CoupledClutches")
    assert clutches.experiment == msl.Experiment(0.0, 1.5, 0.0005, 1e-6)
    t, signals = msl.read_reference(clutches)
    assert t[0] == 0.0 and t[-1] == pytest.approx(1.5) and list(signals)[:2] == ["J1.phi", "J1.w"]
    assert signals["J1.w"][0] == pytest.approx(10.0)


# ---- what MSL examples need, in minimal cases ----------------------------------------------

def trapezoid_integral(t, start=-0.2, period=0.5, rising=0.1, width=0.2, falling=0.1):
    """The integral from 0 to t of the unit trapezoid of MslNeedsTests.PeriodCountStartedBefore
    (periods from start), by its area per period and the part of the current one."""
    def from_period_start(s):   # integral over [0, s] of one period, s in [0, period]
        a = min(s, rising) ** 2 / (2 * rising)
        a += min(max(s - rising, 0.0), width)
        f = min(max(s - rising - width, 0.0), falling)
        return a + f - f * f / (2 * falling)
    def total(u):               # integral from start to u
        n, s = divmod(u - start, period)
        return n * from_period_start(period) + from_period_start(s)
    return total(t) - total(0.0)


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_an_initial_algorithm_gives_a_discrete_variable_its_when_clause_then_keeps(corpus_fmu, interface):
    """Blocks.Sources.Trapezoid (and Pulse, SawTooth): `initial algorithm count :=
    integer((time - startTime)/period)` with `when ... then count = pre(count) + 1`.  At
    initialization pre(count) is count (its when-clause does not fire), and the algorithm's
    output starts from pre(count) (MLS 11.1.2), so `count = f(pre(count), ...)` read as
    `count = f(count, ...)`, an implicit Integer equation the exporter refused, although the
    algorithm assigns count before reading it.  The first period began at -0.2 s: a count or
    period start taken from the start values instead (0, 0) would shift every trapezoid."""
    from fmpy import simulate_fmu
    r = simulate_fmu(corpus_fmu("MslNeedsTests.PeriodCountStartedBefore"), fmi_type=interface,
                     stop_time=2.0, output_interval=0.01, relative_tolerance=1e-8,
                     output=["x", "count", "T_start"])
    assert r["count"][0] == 0 and r["T_start"][0] == pytest.approx(-0.2)
    assert r["count"][-1] == 4 and r["T_start"][-1] == pytest.approx(1.8)
    expected = np.array([trapezoid_integral(t) for t in r["time"]])
    assert expected[-1] == pytest.approx(4 * 0.3 + 0.05 + 0.1 - 0.15)   # whole periods and parts
    np.testing.assert_allclose(r["x"], expected, atol=1e-6)


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_index_reduction_inlines_a_function_whose_input_is_an_array(corpus_fmu, interface):
    """Blocks.Interfaces.Adaptors.Functions.state1 (the adaptors of the GenerationOfFMUs and
    ResonanceCircuits examples): s = state1({sin(t), cos(t)}, t), whose derivative annotation
    gives state1der1, which has none; differentiating again inlines state1der1's body
    `sder1 := u[2]` (an element of an array input at a constant subscript, MLS 12.7.1 leaves
    the rest to the tool).  So v = cos(t), f = m dv/dt = -2 sin(t), x = 2 (cos(t) - 1)."""
    from fmpy import simulate_fmu
    r = simulate_fmu(corpus_fmu("MslNeedsTests.PositionFromSignals"), fmi_type=interface,
                     stop_time=3.0, output_interval=0.01, relative_tolerance=1e-8,
                     output=["s", "v", "f", "x"])
    t = r["time"]
    np.testing.assert_allclose(r["s"], np.sin(t), atol=1e-12)
    np.testing.assert_allclose(r["v"], np.cos(t), atol=1e-12)
    np.testing.assert_allclose(r["f"], -2 * np.sin(t), atol=1e-12)
    np.testing.assert_allclose(r["x"], 2 * (np.cos(t) - 1), atol=1e-5)   # integrated at rtol 1e-8


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_a_bus_signal_that_no_one_puts_on_the_bus_is_not_present(corpus_fmu, interface):
    """Blocks.Examples.BusUsage's bus: an expandable connector declares signals, of which the
    model puts only some on it (MLS 9.1.3: the others are only potentially present, so not
    present; rumoca kept them as unknowns no equation determines, and the model was refused as
    not balanced).  Sender's bus, connected to the model's, carries speed = 2 t and torque = 3;
    unused is on neither bus, and what reads the buses gets the signals: x = t^2, y = 6."""
    from fmpy import read_model_description, simulate_fmu
    fmu = corpus_fmu("MslNeedsTests.BusSignals")
    names = {v.name for v in read_model_description(fmu).modelVariables}
    assert {"bus.speed", "bus.torque", "sender.bus.speed", "sender.bus.torque"} <= names
    assert not {"bus.unused", "sender.bus.unused"} & names
    r = simulate_fmu(fmu, fmi_type=interface, stop_time=1.0, output_interval=0.1,
                     relative_tolerance=1e-8, output=["x", "y", "bus.speed", "bus.torque"])
    t = r["time"]
    np.testing.assert_allclose(r["bus.speed"], 2 * t, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(r["bus.torque"], 3.0)
    np.testing.assert_array_equal(r["y"], 6.0)
    np.testing.assert_allclose(r["x"], t ** 2, rtol=0, atol=1e-7)


@pytest.mark.parametrize("model,message", [
    # read, but no connect() puts it on the bus: MLS 9.1.3 makes that an error
    ("BusSignalUsedButNotPut", "is not balanced"),
    # put on a bus that does not declare it: MLS 9.1.3 adds it, rumoca 0.10.2 does not
    ("BusSignalNotDeclared", "declare the signal in the expandable connector")])
def test_a_bus_signal_the_model_cannot_have_is_refused(model, message):
    from fmus.build import translate
    with pytest.raises(ModelError, match=message):
        translate(os.path.join(MODELS, "MslNeedsTests.mo"), f"MslNeedsTests.{model}")


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_an_evaluated_zero_capacitance_leaves_no_state(corpus_fmu, interface):
    """MLS 18.3: CapVal = 0 with Evaluate = true, bound to rc.C by a final modification, is
    used when the model is translated: i = 2 C der(v) is i = 0 (through the effective
    capacitance c = 2 C, a variable that is 0), the capacitor is an open circuit and v = u =
    3 sin(t), no state; CapVal and rc.C are constants of the FMU, and the final parameter k,
    without the annotation, stays a parameter."""
    from fmpy import read_model_description, simulate_fmu
    fmu = corpus_fmu("MslNeedsTests.EvaluatedZeroCapacitance")
    d = read_model_description(fmu)
    variables = {v.name: v for v in d.modelVariables}
    assert not d.derivatives
    assert (variables["CapVal"].variability, variables["rc.C"].variability) == ("constant",) * 2
    assert variables["k"].causality == "parameter"
    r = simulate_fmu(fmu, fmi_type=interface, stop_time=1.0, output_interval=0.1,
                     output=["rc.v", "rc.i", "rc.c"])
    np.testing.assert_allclose(r["rc.v"], 3 * np.sin(r["time"]), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(r["rc.i"], 0.0)
    np.testing.assert_array_equal(r["rc.c"], 0.0)


def test_a_tunable_zero_capacitance_cannot_initialise_and_says_why(corpus_fmu):
    """Without Evaluate = true the capacitance stays a parameter a user may change, so v keeps
    its derivative, which C = 0 leaves undetermined (der(v) = i / c divides by zero): refused
    at the initialisation, naming it."""
    from fmpy import simulate_fmu
    log = []
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        simulate_fmu(corpus_fmu("MslNeedsTests.TunableZeroCapacitance"), stop_time=1.0,
                     logger=lambda *args: log.append(args[-1].decode()))
    assert any(re.search(r"der\(rc\.v\) = -?nan is not finite", line) for line in log), log


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_function_outputs_sized_by_the_inputs_sizes(corpus_fmu, interface):
    """Blocks.Continuous.Internal.Filter.roots.lowPass (the Filter examples): outputs declared
    `cr[size(cr_in, 1)]`, and whole-vector assignments `cr := f_cut*cr_in` in the function
    body.  Each call's output shape comes from its arguments' shapes, the assignments run
    element by element: cr = f cr_base, c0 = f^2 c0_base, c1 = f c1_base, all = {cr, c0, c1}
    with f = 2 (1 + t)."""
    from fmpy import simulate_fmu
    names = ["cr[1]", "c0[1]", "c0[2]", "c1[1]", "c1[2]"] + [f"all[{k}]" for k in range(1, 6)]
    r = simulate_fmu(corpus_fmu("MslNeedsTests.RootsOfTheInputsSize"), fmi_type=interface,
                     stop_time=1.0, output_interval=0.1, output=names)
    f = 2 * (1 + r["time"])
    expected = {"cr[1]": 1.5 * f, "c0[1]": 2 * f ** 2, "c0[2]": 3 * f ** 2, "c1[1]": 4 * f,
                "c1[2]": 5 * f}
    for name, values in expected.items():
        np.testing.assert_allclose(r[name], values, rtol=1e-15, err_msg=name)
    for k, name in enumerate(["cr[1]", "c0[1]", "c0[2]", "c1[1]", "c1[2]"], start=1):
        np.testing.assert_array_equal(r[f"all[{k}]"], r[name])


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_an_assert_in_a_function_fails_the_call_naming_its_message(corpus_fmu, interface):
    """lowPass's `assert(f_cut > 0, "Cut-off frequency f_cut must be positive")`: with a scale
    1 - t the simulation runs to t = 1 and no further (Co-Simulation: fmi2Error; Model
    Exchange: fmi2Discard of the evaluation, as for the model's own asserts), its log naming
    the assert's file:line, the function, the time and the message (MLS 8.3.7)."""
    log = log_of_a_failing_run(corpus_fmu("MslNeedsTests.RootsPastTheirAssert"), interface, "cr[1]")
    found = [re.search(r"(\S+):(\d+): assert failed in function (\S+) at t = (\S+): (.*?)"
                       r"(?: \(discarded|$)", m) for m in log]
    where, line, name, time, message = next(f for f in found if f).groups()
    assert where.endswith("MslNeedsTests.mo") and int(line) == _line_of("assert(f_cut > 0")
    assert name.split(".")[-1] == "scaledRoots"
    assert message == "Cut-off frequency f_cut must be positive"
    assert float(time) == pytest.approx(1.0, abs=1e-9)


def log_of_a_failing_run(fmu, interface, output) -> list:
    """The FMU's log messages of a run to t = 2 s that must fail (fmi2Error in Co-Simulation,
    fmi2Discard of an evaluation in Model Exchange)."""
    from fmpy import simulate_fmu
    log = []
    with pytest.raises(Exception, match=r"failed with status [23]"):
        simulate_fmu(fmu, fmi_type=interface, stop_time=2.0, output_interval=0.01, output=[output],
                     logger=lambda *args: log.append(args[-1].decode()))
    return log


def _line_of(text: str) -> int:
    """The line of tests/models/MslNeedsTests.mo that holds text."""
    with open(os.path.join(MODELS, "MslNeedsTests.mo")) as f:
        return next(k for k, line in enumerate(f, start=1) if text in line)


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_a_function_output_sized_by_an_integer_argument(corpus_fmu, interface):
    """Blocks.Continuous.Internal.Filter.base.CriticalDamping(order): `output Real cr[order]`
    with order an Integer input; the call's argument is a parameter, whose value the shape
    needs at translation, so it becomes a constant of the FMU: y[i] = (1 + t) i, and order
    is not a tunable parameter of the FMU."""
    from fmpy import read_model_description, simulate_fmu
    fmu = corpus_fmu("MslNeedsTests.OutputSizedByAParameter")
    r = simulate_fmu(fmu, fmi_type=interface, stop_time=1.0, output_interval=0.1,
                     output=["y[1]", "y[2]", "y[3]"])
    for i in (1, 2, 3):
        np.testing.assert_allclose(r[f"y[{i}]"], (1 + r["time"]) * i, rtol=1e-15)
    order, = [v for v in read_model_description(fmu).modelVariables if v.name == "order"]
    assert order.variability != "tunable"


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_a_subscript_of_parameters_is_fixed_at_translation(corpus_fmu, interface):
    """Examples.InverseModel: `y = x[n]` with n the order that sizes x must be differentiated
    (index 2); a subscript known only at run time cannot be, so a subscript of parameters is
    evaluated when the model is translated and n becomes a constant of the FMU, as x's size
    is: x[2] = sin t, y = cos t, x[1] = 1 - cos t."""
    from fmpy import read_model_description, simulate_fmu
    fmu = corpus_fmu("MslNeedsTests.ElementOfTheOrder")
    r = simulate_fmu(fmu, fmi_type=interface, stop_time=2.0, output_interval=0.01,
                     relative_tolerance=1e-10, output=["x[1]", "x[2]", "y"])
    t = r["time"]
    np.testing.assert_allclose(r["x[2]"], np.sin(t), rtol=0, atol=1e-12)
    np.testing.assert_allclose(r["y"], np.cos(t), rtol=0, atol=1e-12)
    # x[1] integrates sin t: the integrator's global error (Rosenbrock23 in CS: 1.1e-7 at
    # rtol 1e-10, CVode 3.9e-9), far below the O(1) of a wrong element
    np.testing.assert_allclose(r["x[1]"], 1 - np.cos(t), rtol=0, atol=1e-6)
    n, = [v for v in read_model_description(fmu).modelVariables if v.name == "n"]
    assert n.variability == "constant"


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_the_error_function_is_inlined_as_its_assertion(corpus_fmu, interface):
    """Examples.FilterWithDifferentiation's Bessel coefficients call
    Modelica.Utilities.Streams.error, a function without outputs whose body is `assert(false,
    string)`, in the branch of the orders they do not know: the call is its assertion in
    place (MLS 12.4.1: a call statement of a function; 8.3.7: assert), with the call's message,
    so the model builds (it was refused: "function ... without outputs") and x = exp(-2.7234 t);
    the generated C keeps the assertion and its message, and no function for the error call."""
    import zipfile

    from fmpy import simulate_fmu
    fmu = corpus_fmu("MslNeedsTests.CoefficientsOfTheOrder")
    r = simulate_fmu(fmu, fmi_type=interface, stop_time=1.0, output_interval=0.1,
                     relative_tolerance=1e-10, output=["x", "c[1]", "c[2]"])
    assert r["c[1]"][0] == 1.3617 and r["c[2]"][0] == 2 * 1.3617
    np.testing.assert_allclose(r["x"], np.exp(-2 * 1.3617 * r["time"]), rtol=1e-6)
    with zipfile.ZipFile(fmu) as z:
        source = z.read("sources/model.c").decode()
    assert "Input argument order (= %d) of the filter is not in the range 1..2" in source
    call = _line_of('reportError("Input argument')
    assert f"MslNeedsTests.mo:{call}" in source
    assert "reportError" not in source.replace("MslNeedsTests.mo", "")


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_an_assert_message_shows_the_values_of_its_string_conversions(corpus_fmu, interface):
    """solveOneNonlinearEquation's message joins literals and String(x) of its values (MLS
    3.7.2: significantDigits, minimumLength; a Boolean as true or false): the log shows them
    at the time the assert fails, and a % of the text stays a %."""
    log = log_of_a_failing_run(corpus_fmu("MslNeedsTests.ScaleThatReachesZero"), interface, "y")
    found = [re.search(r"at t = (\S+): scale \(= (\S+)\) is not positive in call    7: false, "
                       r"100% sure", m) for m in log]
    time, scale = next(f for f in found if f).groups()
    assert float(time) == pytest.approx(1.0, abs=1e-9)
    assert float(scale) == pytest.approx(1 - float(time), abs=1e-3) and float(scale) <= 0


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_newton_finds_a_limiters_narrow_linear_region(corpus_fmu, interface):
    """The op-amp circuits of Electrical.Analog (IdealizedOpAmpLimited): at t = 0 Newton's
    first step lands in the upper limit, whose next step jumps across the 2 mV linear region
    into the lower one; the damped step must be able to shrink to 2^-11 of it (it stopped at
    2^-10 and the FMU failed at initialization).  The solution is the divider's closed form
    v_out = V0 v_p / (1 + V0 R1 / (R1 + R2)), inside the limits throughout."""
    from fmpy import simulate_fmu
    r = simulate_fmu(corpus_fmu("MslNeedsTests.LimitedAmplifier"), fmi_type=interface,
                     stop_time=1.0, output_interval=0.01, output=["v_out", "v_p"])
    expected = 15000 * r["v_p"] / (1 + 15000 * 1000 / 2000)
    assert np.max(np.abs(expected)) < 15
    np.testing.assert_allclose(r["v_out"], expected, rtol=0, atol=1e-10)


def relaxation_oscillator(t, v0=-10.0, limit=15.0, threshold=7.5 - 15 / 15000, tau=0.01):
    """MslNeedsTests.RelaxationOscillator's capacitor voltage and its switching times: from v0
    towards the upper limit, then between the thresholds, each half period an exponential
    towards the other limit (time constant tau)."""
    first = tau * np.log((limit - v0) / (limit - threshold))
    half = tau * np.log((limit + threshold) / (limit - threshold))
    n = np.floor((t - first) / half)
    s = t - first - n * half
    towards = np.where(n % 2 == 0, -limit, limit)
    v = np.where(t < first, limit - (limit - v0) * np.exp(-t / tau),
                 towards - (towards + np.where(n % 2 == 0, -threshold, threshold)) * np.exp(-s / tau))
    return v, first + half * np.arange(int((t[-1] - first) // half) + 1)


def oscillator_run(corpus_fmu, interface):
    """MslNeedsTests.RelaxationOscillator from 0 to 0.2 s at rtol 1e-6 in `interface`: (the
    result, v_c's closed form at its times, the closed-form switching times, the times where
    v_out changes sign)."""
    from fmpy import simulate_fmu
    r = simulate_fmu(corpus_fmu("MslNeedsTests.RelaxationOscillator"), fmi_type=interface,
                     stop_time=0.2, output_interval=1e-4, relative_tolerance=1e-6,
                     output=["v_c", "v_out"])
    expected, switches = relaxation_oscillator(r["time"])
    return r, expected, switches, r["time"][1:][np.diff(np.sign(r["v_out"])) != 0]


def test_a_schmitt_trigger_switches_where_its_branch_ends(corpus_fmu):
    """Electrical.Analog's Schmitt triggers and multivibrator (IdealizedOpAmpLimited with
    positive feedback): where the capacitor reaches the threshold, the output's branch of the
    loop ends, and Newton from it cycles between the limiter's pieces; the block is then solved
    on each piece of its relations (noEvent) and the solution that solves the loop taken, and
    the integrator's Jacobian is renewed after the jump.  Before, the FMU failed at the first
    switch; with the pieces but without the check of the other side of a kink, Newton accepted
    points on it that solve nothing and the switches came late; with a Jacobian of the piece
    before, the integrator stopped at the first switch.  Every switch shows in the output
    interval that holds its closed-form time; v_c is within 2 mV of its closed form, the switch
    being found within the integrator's step (no event: noEvent) at its 2250 V/s slope."""
    r, expected, switches, flips = oscillator_run(corpus_fmu, "CoSimulation")
    assert len(flips) == len(switches) == 18
    assert np.all((flips - switches >= 0) & (flips - switches < 1e-4 + 1e-12))
    np.testing.assert_allclose(r["v_c"], expected, rtol=0, atol=2e-3)
    assert set(np.abs(r["v_out"])) == {15.0}


def test_a_schmitt_trigger_in_model_exchange_switches_at_its_events(corpus_fmu):
    """The same oscillator in Model Exchange: between events the loop's relations keep their
    values, so its solution is a function of the states and fmpy's CVode stops where the
    piece ends (the relations' event indicators); at that event the solution on the
    relations' boundary gives way to the other piece's, the limit the output jumps to.
    Before, Newton from CVode's trial points reached the other limit early: 14 V off, no
    message; and with the events but the boundary's solution kept, the output ran past its
    limit on the unstable branch.  Each jump at its closed-form time to 1 us, v_c to 1 mV."""
    r, expected, switches, jumps = oscillator_run(corpus_fmu, "ModelExchange")
    assert len(jumps) == len(switches) == 18
    np.testing.assert_allclose(jumps, switches, rtol=0, atol=1e-6)
    np.testing.assert_allclose(r["v_c"], expected, rtol=0, atol=1e-3)
    assert np.max(np.abs(r["v_out"])) <= 15.0


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_a_loop_that_no_piece_of_its_relations_solves_fails_naming_it(corpus_fmu, interface):
    """Where Newton fails and no piece of the block's relations holds a solution either, the
    FMU fails with the block, its equation's place and its unknown, and says the pieces were
    tried: no piece's root counts unless the loop with its relations free solves it.  Before,
    Newton accepted x on the jump as the residual's rounding floor (a forward difference across
    it makes the Jacobian huge and the correction tiny), with the residual at 1 and no word; the
    backward difference there gives the correction of the other side, and no acceptance."""
    log = log_of_a_failing_run(corpus_fmu("MslNeedsTests.NoPieceSolves"), interface, "x")
    line = _line_of("0 = noEvent(if x > 0")
    assert any(re.search(rf"nonlinear block 1 \(\S*MslNeedsTests\.mo:{line}\) failed at t = 0: "
                         r".*; nor on any piece of its relations without an event; unknowns: x = ",
                         message) for message in log), log


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_a_boolean_in_an_algebraic_loop_is_iterated_to_its_fixed_point(corpus_fmu, interface):
    """The ideal diode of Electrical.Analog (IdealDiodes, Rectifier, the switches with arc):
    `off = s < 0` with s in the loop.  The Reals are solved with off as it is, then off again,
    until it settles (at an event; between events the relation is frozen).  The current is the
    closed form of each state: u/(R + Ron) conducting, Goff u/(1 + R Goff) blocking, and off
    changes where u changes sign (t = 0.5, 1, 1.5 s)."""
    from fmpy import simulate_fmu
    r = simulate_fmu(corpus_fmu("MslNeedsTests.IdealDiodeHalfWave"), fmi_type=interface,
                     stop_time=2.0, output_interval=0.001, output=["i", "u", "off"])
    ron = goff = 1e-5
    u = r["u"]
    expected = np.where(u > 0, u / (10 + ron), goff * u / (1 + 10 * goff))
    np.testing.assert_allclose(r["i"], expected, rtol=0, atol=1e-12)
    away = np.abs(u) > 1e-9   # (the rows at an event: fmpy records the left limit too)
    np.testing.assert_array_equal(r["off"][away], u[away] < 0)
    switches = r["time"][1:][np.diff(r["off"].astype(int)) != 0]
    np.testing.assert_allclose(switches, [0.5, 1.0, 1.5], atol=1.5e-3)


def test_a_mixed_block_without_a_fixed_point_fails_naming_it(corpus_fmu):
    """off = s < 0 with s = 1 + t where off and -1 - t where not: no state is consistent; the
    FMU stops at the initialization, naming the block and the variable, after the iterations
    and the search over off's two values."""
    from fmpy import simulate_fmu
    log = []
    with pytest.raises(Exception, match="failed with status 3"):
        simulate_fmu(corpus_fmu("MslNeedsTests.MixedBlockWithoutAFixedPoint"), stop_time=1.0,
                     logger=lambda *args: log.append(args[-1].decode()))
    assert any(re.search(r"mixed block 1 \(\S*MslNeedsTests\.mo:\d+\): no combination of off "
                         r"gives Reals that are solvable and give those values again, at t = 0",
                         m) for m in log), log


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_a_mixed_block_whose_discretes_as_they_are_leave_it_singular_finds_its_mode(
        corpus_fmu, interface):
    """Two stick-slip elements on one shaft (LossyGearDemo2's gear and bearing friction in
    small): both stuck, as they start, gives the shaft's acceleration twice and leaves the split
    of the load open, a singular linear block.  The search over the Booleans the Reals decide
    finds the one consistent mode, both sliding: a = (L - T1 - T2)/J, each element at its
    friction torque, with L = 10 + t, T1 = 0.5, T2 = 4, J = 2."""
    from fmpy import simulate_fmu
    r = simulate_fmu(corpus_fmu("MslNeedsTests.TwoFrictionsOnOneShaft"), fmi_type=interface,
                     stop_time=1.0, output_interval=0.125,
                     output=["a", "tau1", "tau2", "start1", "start2"])
    np.testing.assert_allclose(r["a"], (10 + r["time"] - 0.5 - 4) / 2, rtol=1e-14)
    assert np.all(r["tau1"] == 0.5) and np.all(r["tau2"] == 4.0)
    assert np.all(r["start1"]) and np.all(r["start2"])


def test_a_mixed_block_with_no_consistent_mode_fails_naming_its_booleans(corpus_fmu):
    """The two elements under a load of 3 N m, less than both friction torques together and more
    than either alone: both stuck is singular, and every other mode gives a path parameter
    below its threshold; the FMU stops at the initialization, naming the block, its Booleans
    and the first failure (the singular block)."""
    from fmpy import simulate_fmu
    log = []
    with pytest.raises(Exception, match="failed with status 3"):
        simulate_fmu(corpus_fmu("MslNeedsTests.TwoFrictionsOnOneShaft"), stop_time=1.0,
                     start_values={"L0": 3.0}, logger=lambda *args: log.append(args[-1].decode()))
    assert any(re.search(r"mixed block 1 \(\S*MslNeedsTests\.mo:\d+.*\): no combination of "
                         r"start1, start2 gives Reals .* at t = 0; the first try: linear block 1 "
                         r".*singular", m) for m in log), log


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_a_mixed_block_that_cycles_when_all_switch_at_once_settles_one_at_a_time(corpus_fmu,
                                                                                 interface):
    """The friction elements' mode logic (the MSL's Friction, SimpleGearShift, LossyGearDemo3):
    computed from the same Reals, forward and backward switch together (x = 1 makes forward
    true, x = -1 backward) and go round a cycle, and locked, which follows them, never takes
    part.  Where the sweep cycles, the first discrete that changed keeps its new value, the
    others their old, the followers are computed from them and the Reals solved again: the
    only consistent state (neither, locked, x = 0)."""
    from fmpy import simulate_fmu
    r = simulate_fmu(corpus_fmu("MslNeedsTests.TwoSwitchesAndAFollower"), fmi_type=interface,
                     stop_time=1.0, output_interval=0.1,
                     output=["x", "forward", "backward", "locked"])
    assert np.all(r["x"] == 0) and np.all(r["locked"])
    assert not np.any(r["forward"]) and not np.any(r["backward"])


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("pre_y_start", [True, False])
def test_pre_of_a_boolean_from_an_initial_equation(corpus_fmu, interface, pre_y_start):
    """Blocks.Logical.OnOffController (Thermal's ControlledTemperature): `pre(y) =
    pre_y_start` gives pre(y) its value at initialization, and y its own equation: the
    measurement u = 0.95 + 0.3 t starts inside the band, so y(0) = pre_y_start, and a y that
    starts on goes off where u leaves the band (t = 0.5 s) and stays off."""
    from fmpy import simulate_fmu
    r = simulate_fmu(corpus_fmu("MslNeedsTests.OnOffFromItsPre"), fmi_type=interface,
                     stop_time=1.0, output_interval=0.01, output=["y", "u"],
                     start_values={"pre_y_start": pre_y_start})
    expected = (r["u"] < 1.1) if pre_y_start else np.zeros(len(r), dtype=bool)
    away = np.abs(r["u"] - 1.1) > 1e-9   # (an event's rows: fmpy records the left limit too)
    assert r["y"][0] == pre_y_start
    np.testing.assert_array_equal(r["y"][away], expected[away])


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
@pytest.mark.parametrize("model", ["IdealDiodeHalfWave", "RootsOfTheInputsSize",
                                   "OutputSizedByAParameter", "RelaxationOscillator",
                                   "TwoFrictionsOnOneShaft"])
def test_the_c_these_constructs_take_is_clean_under_valgrind(corpus_fmu, model, tmp_path):
    """The mixed block's loop and its search, the outputs sized by the inputs (VLAs sized in the accessors),
    the element loops of whole-vector assignments and a loop solved on its pieces (Newton's
    workspace holds the guess and the best piece's root beside the Jacobian): no memory
    error, no leak."""
    from test_standards import check_under_valgrind
    check_under_valgrind(corpus_fmu(f"MslNeedsTests.{model}"), tmp_path)


# ---- the regression check -------------------------------------------------------------------

PASSING = msl.read_passing() if os.path.exists(msl.PASSING) else []


@needs_msl
def test_every_example_known_to_pass_has_a_reference():
    known = {e.name: e for e in msl.find_examples()}
    for name, modes in PASSING:
        assert name in known, f"{msl.PASSING}: {name} is no example with a reference folder"
        assert known[name].csv is not None, f"{name} has no reference result to pass against"
        assert set(modes) <= set(msl.MODES), f"{msl.PASSING}: {name}: modes are cs and me"


@pytest.fixture(scope="session")
def msl_fmu(tmp_path_factory):
    """build(example) -> path of its FMU, built as `make msl` builds it (the MSL's Modelica
    folder as the package, the library folder on MODELICAPATH) through the FMU cache
    (fmus.cache: build/cache/fmus or FMUS_CACHE), so that a warm run only copies it."""
    directory = str(tmp_path_factory.mktemp("msl"))

    def build(example):
        fmu = os.path.join(directory, example.name + ".fmu")
        if not os.path.exists(fmu):
            before = os.environ.get("MODELICAPATH")
            os.environ["MODELICAPATH"] = os.path.join(msl.REPO, msl.LIBRARY)
            try:
                cache.build_cached(os.path.join(msl.REPO, msl.PACKAGE), example.name, fmu)
            except ModelError as exc:
                pytest.fail(f"{example.name} no longer builds: {exc}")
            finally:
                if before is None:
                    del os.environ["MODELICAPATH"]
                else:
                    os.environ["MODELICAPATH"] = before
        return fmu
    return build


# Slow tier: each example is an MSL build (5-25 s cold, through the FMU cache after) and a run
# (147 runs: about 2 min on two cores with the FMUs cached).
# Both modes of an example run in one xdist group, so in one worker, one after the other: in two
# at once, the second waited on the FMU cache's lock for the first one's build.
@pytest.mark.slow
@needs_msl
@pytest.mark.parametrize("name,mode", [
    pytest.param(n, m, id=f"{n.removeprefix('Modelica.')}-{m}", marks=pytest.mark.xdist_group(f"msl-{n}"))
    for n, modes in PASSING for m in modes])
def test_an_example_known_to_pass_stays_inside_its_tube(name, mode, msl_fmu, tmp_path):
    example = next(e for e in msl.find_examples([name]) if e.name == name)
    fmu = msl_fmu(example)
    outcome = msl.run_mode(example, fmu, mode, msl.read_reference(example), str(tmp_path))
    assert outcome.status == "pass", f"{name} {mode.upper()}: {outcome.layer}: {outcome.message}"
    assert len(outcome.signals) == len(example.signals)


# ---- the MSL's tables: external objects and external C functions (MLS 12.9) ---------------

TABLE_MODELS = os.path.join(MODELS, "MslTableTests.mo")


@pytest.fixture(scope="module")
def table_fmu(tmp_path_factory):
    """build(model) -> the FMU of MslTableTests.<model>, the MSL given as --library."""
    directory = tmp_path_factory.mktemp("tables")

    def build(model):
        path = str(directory / f"{model}.fmu")
        if not os.path.exists(path):
            cache.build_cached(TABLE_MODELS, f"MslTableTests.{model}", path,
                               libraries=[os.path.join(msl.REPO, msl.LIBRARY)])
        return path
    return build


@needs_msl
@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_a_combi_time_table_is_its_tables_linear_interpolation(table_fmu, interface):
    """CombiTimeTable's external object (made by ModelicaStandardTables.c, compiled into the
    FMU) against the closed form: linear segments through the table's points and, beyond its
    last time, the last segment continued (Extrapolation.LastTwoPoints, the default)."""
    from fmpy import simulate_fmu
    result = simulate_fmu(table_fmu("TimeTable"), fmi_type=interface, stop_time=4.0,
                          output_interval=0.01, output=["y"])
    t = result["time"]
    expected = np.where(t <= 3, np.interp(t, [0, 1, 2, 3], [0, 1, 4, 9]), 9 + 5 * (t - 3))
    assert np.max(np.abs(result["y"] - expected)) < 1e-12


@needs_msl
def test_an_error_in_a_librarys_c_code_fails_the_initialisation_with_its_message(table_fmu):
    """ModelicaError in the table's constructor (its times go back) returns to the FMU, which
    logs the MSL's message and returns fmi2Error from the initialisation: no crash, no exit."""
    from fmpy import simulate_fmu
    messages = []
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        simulate_fmu(table_fmu("TimesNotIncreasing"), stop_time=1.0,
                     logger=lambda *args: messages.append(args[-1].decode()))
    assert any("not monotonically increasing because NoName(2,1) (=2.000000) > NoName(3,1) "
               "(=1.000000)" in m for m in messages), messages
    assert "function Modelica.Blocks.Types.ExternalCombiTimeTable failed at t = 0" in messages


@needs_msl
@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_an_integer_table_steps_through_its_values(table_fmu, interface):
    """Blocks.Sources.IntegerTable (a CombiTimeTable of constant segments, startTime = -inf):
    its when {time >= pre(nextTimeEvent), initial()} is active during the initialization
    (MLS 8.6), so the table's next event is known before its value is read.  Against the
    table; the FMU crashed in ModelicaStandardTables.c before (an interval index of -2)."""
    from fmpy import simulate_fmu
    result = simulate_fmu(table_fmu("IntegerSteps"), fmi_type=interface, stop_time=7.0,
                          output_interval=0.25, output=["y"])
    t = result["time"]
    off = np.min(np.abs(t[:, None] - np.array([1, 2, 3, 4, 6])[None, :]), axis=1) > 1e-9
    expected = np.select([t < 1, t < 2, t < 3, t < 4, t < 6], [0, 2, 4, 6, 4], 2)
    assert np.array_equal(result["y"][off], expected[off])


@needs_msl
@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_a_clutch_whose_friction_is_a_table_slides_then_locks(table_fmu, interface):
    """The MSL's Clutch binds `mu0` to a function of its friction table, an external object:
    rumoca 0.10.2 counts that binding as an equation (the model "unbalanced"), so the exporter
    gives it the parameter computed by the initialization (fmus/frontend/object_parameters.py).
    Closed form: 5 N.m of sliding torque (mu 0.5, fn 10 N) take the inertias (1 kg.m2 each)
    from 10 and 0 rad/s to 5 rad/s in 1 s, where the clutch locks them together."""
    from fmpy import simulate_fmu
    result = simulate_fmu(table_fmu("ClutchOfTwoInertias"), fmi_type=interface, stop_time=2.0,
                          output_interval=0.01, output=["fast.w", "still.w", "clutch.tau"])
    t = result["time"]
    assert np.max(np.abs(result["fast.w"] - np.where(t < 1, 10 - 5 * t, 5))) < 1e-6
    assert np.max(np.abs(result["still.w"] - np.where(t < 1, 5 * t, 5))) < 1e-6
    sliding, locked = t < 0.99, t > 1.01
    assert np.max(np.abs(result["clutch.tau"][sliding] + 5)) < 1e-9
    assert np.max(np.abs(result["clutch.tau"][locked])) < 1e-6


@needs_msl
def test_a_model_with_external_objects_refuses_fmu_states_and_directional_derivatives(
        table_fmu, capfd):
    """An external object keeps state of its own that an FMU state cannot hold, and an
    external function without a derivative annotation cannot be differentiated: the FMU says
    both (rather than a state that restores wrongly, or a derivative of zero), and
    fmi2GetFMUstate returns fmi2Error with the reason."""
    from fmpy import read_model_description
    from slave import Slave
    fmu = table_fmu("TimeTable")
    description = read_model_description(fmu)
    for interface in (description.coSimulation, description.modelExchange):
        assert not interface.canGetAndSetFMUstate
        assert not interface.providesDirectionalDerivative
    instance = Slave(fmu)
    with pytest.raises(Exception, match="fmi2GetFMUstate"):
        instance.fmu.getFMUstate()
    assert "the model has external objects (MLS 12.9.7)" in capfd.readouterr().out
    instance.close()


@needs_msl
def test_the_modelica_utilities_of_the_runtime_have_the_msls_prototypes(tmp_path):
    """fmus/runtime/external/modelica_utilities.c compiled against the MSL's
    ModelicaUtilities.h: a prototype that differs is a compiler error."""
    from fmus import settings
    sources = os.path.join(msl.REPO, msl.LIBRARY, "Modelica", "Resources", "C-Sources")
    runtime = os.path.join(os.path.dirname(cache.__file__), "runtime")
    (tmp_path / "settings.h").write_text(settings.c_header())
    result = subprocess.run(
        ["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-c", "-include",
         os.path.join(sources, "ModelicaUtilities.h"), "-I", runtime,
         "-I", os.path.join(runtime, "fmi2"), "-I", str(tmp_path),
         os.path.join(runtime, "external", "modelica_utilities.c"), "-o",
         str(tmp_path / "modelica_utilities.o")], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
