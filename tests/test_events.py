"""Events in exported FMUs (tests/models/EventTests.mo): time events (relations of time with a
discrete-time expression, sample), reinit, edge and change, initial() and terminal(),
terminate and delay.  Each model is checked in Co-Simulation and Model Exchange against its
closed form, and passes fmpy's validation and a strict compile of its sources; the FMI
behaviour (the next event time in Model Exchange, terminate per FMI 2.0, FMU states with
time events and delay histories) through the FMI functions themselves."""
import ctypes
import math
import shutil
import zipfile
from fractions import Fraction

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model, FMU2Slave, fmi2LastSuccessfulTime, fmi2Terminated
from fmpy.validation import validate_fmu
from test_constructs import INTERFACES, STATE_ERROR, away, piecewise, simulate
from test_runtime import Log
from test_standards import check_under_valgrind, compile_sources_strictly

from fmus.build import build_fmu
from fmus.errors import ModelError

DISCARD, ERROR = 2, 3


def instantiate(fmu, cls, directory, log=None, logging_on=False):
    """An instance (FMU2Slave or FMU2Model) of the FMU unzipped into directory, and the value
    references by name; its log in f.log (with logInfo if logging_on)."""
    description = read_model_description(fmu)
    with zipfile.ZipFile(fmu) as z:
        z.extractall(directory)
    interface = description.coSimulation if cls is FMU2Slave else description.modelExchange
    f = cls(guid=description.guid, unzipDirectory=str(directory),
            modelIdentifier=interface.modelIdentifier, instanceName="instance")
    f.log = log or Log()   # the FMU keeps a pointer to the callbacks: keep them alive
    f.instantiate(callbacks=f.log.callbacks, loggingOn=logging_on)
    return f, {v.name: v.valueReference for v in description.modelVariables}


def initialized(fmu, cls, directory, start_values=None, log=None, tolerance=None,
                logging_on=False):
    """instantiate(), then through the initialization with the start values (Reals) given."""
    f, vr = instantiate(fmu, cls, directory, log, logging_on)
    f.setupExperiment(tolerance=tolerance, startTime=0)
    for name, value in (start_values or {}).items():
        f.setReal([vr[name]], [value])
    f.enterInitializationMode()
    f.exitInitializationMode()
    return f, vr


def real(f, vr, name):
    return f.getReal([vr[name]])[0]


# ---- the bouncing ball ---------------------------------------------------------------------

H0, E, G = 1.0, 0.8, 9.81
V0 = math.sqrt(2 * G * H0)
IMPACTS = [math.sqrt(2 * H0 / G)]
while len(IMPACTS) < 12:
    IMPACTS.append(IMPACTS[-1] + 2 * E ** len(IMPACTS) * V0 / G)
PEAKS = [0.0] + [t + E ** k * V0 / G for k, t in enumerate(IMPACTS, start=1)]


# The error of the ball after 9 impacts: in CS ours locates each to 1e-12 s and integrates
# the parabolas exactly (3e-12 found); in ME CVode at rtol 1e-8 errs by up to 4e-7.
BALL_ERROR = {"CS": 1e-10, "ME": STATE_ERROR}   # by kind; the FMI 3.0 twins (CS3, ME3) alike


@pytest.mark.parametrize("interface", INTERFACES)
def test_bouncing_ball_impacts_and_peak_heights(corpus_fmu, interface):
    """Impact k at t_k (closed form), the peak after it at h0 e^(2k), and between events the
    parabola of free fall from the last impact."""
    r = simulate(corpus_fmu("EventTests.BouncingBall"), interface, 3.5, step=0.005,
                 output=["h", "v", "impacts", "lastImpact", "peak"])
    t = r["time"]
    off = away(t, IMPACTS + PEAKS, 1e-6)
    k = np.searchsorted(IMPACTS, t, side="right")   # impacts up to t
    assert np.array_equal(r["impacts"][off], k[off]) and k[-1] == 9
    impact_times = np.where(k > 0, np.array([-1.0] + IMPACTS)[k], -1.0)
    assert np.max(np.abs(r["lastImpact"] - impact_times)[off]) < BALL_ERROR[interface.rstrip("3")]
    j = np.searchsorted(PEAKS, t, side="right") - 1   # peaks passed
    assert np.max(np.abs(r["peak"] - H0 * E ** (2 * j))[off]) < BALL_ERROR[interface.rstrip("3")]
    since = t - np.where(k > 0, np.array([0.0] + IMPACTS)[k], 0.0)
    up = np.where(k > 0, E ** k * V0, 0.0)
    height = np.where(k > 0, up * since - G * since ** 2 / 2, H0 - G * t ** 2 / 2)
    assert np.max(np.abs(r["h"] - height)[off]) < BALL_ERROR[interface.rstrip("3")]


# ---- time events ---------------------------------------------------------------------------

def instant(start, interval, k):
    """start + k*interval, rounded once (the exact sum of the two doubles)."""
    return float(Fraction(start) + k * Fraction(interval))


@pytest.mark.slow
@pytest.mark.parametrize("interface,stop", [("CS", 100.0), ("ME", 10.0)])
def test_sampled_counter_has_exact_instants(corpus_fmu, interface, stop):
    """10^5 instants of sample(0.0005, 0.001) in Co-Simulation (10^4 in Model Exchange, where
    fmpy's Python loop takes 0.1 ms per event): every one at start + k*interval rounded once;
    accumulating the interval would be 1.1e-10 s late at the last."""
    r = simulate(corpus_fmu("EventTests.SampledCounter"), interface, stop, step=1.0,
                 output=["n", "tk"])
    t = r["time"]
    whole = t == np.round(t)   # the output points (in ME fmpy records every event too)
    assert np.array_equal(r["n"][whole], np.round(1000 * t[whole]).astype(int))
    assert r["n"][-1] == round(stop * 1000)
    assert [instant(0.0005, 0.001, n - 1) for n in r["n"][1:]] == list(r["tk"][1:])
    drifted = 0.0005
    for _ in range(round(stop * 1000) - 1):
        drifted += 0.001
    assert drifted != r["tk"][-1]   # what the test tells apart


@pytest.mark.parametrize("interface", INTERFACES)
@pytest.mark.parametrize("T1,T2", [(0.25, 0.65), (0.3, 0.75)])
def test_step_input_is_a_time_event(corpus_fmu, interface, T1, T2):
    fmu = corpus_fmu("EventTests.StepInput")
    assert read_model_description(fmu).numberOfEventIndicators == 0
    r = simulate(fmu, interface, 1.0, step=0.1, start_values={"T1": T1, "T2": T2},
                 output=["u", "x"])
    t = r["time"]
    assert np.array_equal(r["u"], np.where((t >= T1) & (t < T2), 2.0, 0.0))
    exact = 2 * np.clip(np.minimum(t, T2) - T1, 0, None)
    assert np.max(np.abs(r["x"] - exact)) < 1e-12


@pytest.mark.parametrize("method", [3, 4])
def test_fixed_step_methods_step_to_time_events(corpus_fmu, method):
    """The fixed-step integrators end a step at a time event between their grid points (0.25
    and 0.65 on a grid of 0.1): the integral of the step input is exact to rounding."""
    r = simulate_fmu(corpus_fmu("EventTests.StepInput"), fmi_type="CoSimulation",
                     stop_time=1.0, output_interval=0.2, output=["x"],
                     start_values={"solver.method": method, "solver.step": 0.1})
    exact = 2 * np.clip(np.minimum(r["time"], 0.65) - 0.25, 0, None)
    assert np.max(np.abs(r["x"] - exact)) < 1e-15


@pytest.mark.parametrize("interface", INTERFACES)
def test_a_relation_first_evaluated_at_an_event_has_its_crossing_seen(corpus_fmu, interface):
    """`moving = started and v > 0`: v > 0 is evaluated only once started (t = 0.5), where
    v = 0 and it is false; its indicator must not be exactly 0 before that (CVode deactivates
    such a root function and then misses its crossing, and moving stayed false in ME, as the
    MSL's MassWithStopAndFriction's mode did), so moving is true right after 0.5 and v = t - 0.5."""
    r = simulate(corpus_fmu("EventTests.RelationFirstEvaluatedLater"), interface, 1.0, step=0.125,
                 output=["v", "moving"])
    t = r["time"]
    np.testing.assert_allclose(r["v"], np.clip(t - 0.5, 0, None), atol=1e-12)
    keep = away(t, [0.5])
    np.testing.assert_array_equal(r["moving"][keep], t[keep] > 0.5)


@pytest.mark.parametrize("interface", INTERFACES)
def test_every_form_of_a_time_relation(corpus_fmu, interface):
    """time >= T, time > T, T <= time ... change at T, and their when-clauses fire exactly at
    T (time > T too: at the event the relations take their values just after it)."""
    fmu = corpus_fmu("EventTests.TimeRelations")
    assert read_model_description(fmu).numberOfEventIndicators == 0
    r = simulate(fmu, interface, 1.0, step=0.125,
                 output=["ge", "gt", "le", "lt", "leftGe", "leftLt", "tGe", "tGt", "tLeft"])
    t = r["time"]
    after = t >= 0.5   # the output at 0.5 is taken after the event there
    for name, value in [("ge", after), ("gt", after), ("le", ~after), ("lt", ~after),
                        ("leftGe", ~after), ("leftLt", after)]:
        assert np.array_equal(r[name], value), name
    for name in ("tGe", "tGt", "tLeft"):
        assert np.array_equal(r[name], np.where(after, 0.5, -1.0)), name


@pytest.mark.parametrize("interface", INTERFACES)
def test_time_event_survives_index_reduction(corpus_fmu, interface):
    fmu = corpus_fmu("EventTests.RigidPairStep")
    assert read_model_description(fmu).numberOfEventIndicators == 0
    r = simulate(fmu, interface, 1.0, step=0.1, output=["w1", "w2", "f", "phi2"])
    t = r["time"]
    w = 2 * np.clip(t - 0.3, 0, None) / 4
    for name in ("w1", "w2"):
        assert np.max(np.abs(r[name] - w)) < STATE_ERROR, name
    assert np.max(np.abs(r["phi2"] - np.clip(t - 0.3, 0, None) ** 2 / 4)) < STATE_ERROR
    assert np.max(np.abs(r["f"] - np.where(t >= 0.3, 1.5, 0.0))) < 1e-9


def test_time_event_of_an_index_reduced_model_is_stepped_to(corpus_fmu, tmp_path):
    """One fmi2DoStep over the step: it ends an integration step at T (a time event in its
    log), not merely somewhere near it."""
    log = Log()
    f, vr = initialized(corpus_fmu("EventTests.RigidPairStep"), FMU2Slave, tmp_path, log=log,
                        logging_on=True)
    f.doStep(0.0, 1.0)
    assert "fmi2DoStep: time event at t = 0.29999999999999999" in log.text()
    assert abs(real(f, vr, "w2") - 0.35) < 1e-12   # the torque is constant on each side
    f.freeInstance()


@pytest.mark.parametrize("interface", INTERFACES)
def test_time_event_at_a_threshold_the_model_moves(corpus_fmu, interface):
    r = simulate(corpus_fmu("EventTests.DiscreteThreshold"), interface, 1.0, step=0.02,
                 output=["n", "tk"])
    thresholds = [0.05]
    while len(thresholds) < 11:
        thresholds.append(thresholds[-1] + 0.1)   # as the model accumulates them
    t = r["time"]
    n = np.searchsorted(thresholds, t, side="right")
    assert np.array_equal(r["n"], n)
    assert np.array_equal(r["tk"], np.where(n > 0, np.array([-1.0] + thresholds)[n], -1.0))


@pytest.mark.parametrize("interface", INTERFACES)
def test_time_event_in_an_algorithm_section(corpus_fmu, interface):
    fmu = corpus_fmu("EventTests.TimeEventInAlgorithm")
    assert read_model_description(fmu).numberOfEventIndicators == 0
    r = simulate(fmu, interface, 1.0, step=0.1, output=["y", "x"])
    assert np.max(np.abs(r["x"] - np.clip(r["time"] - 0.4, 0, None))) < 1e-12


@pytest.mark.parametrize("interface", INTERFACES)
def test_sample_and_hold(corpus_fmu, interface):
    r = simulate(corpus_fmu("EventTests.SampleAndHold"), interface, 2.0, step=0.05,
                 output=["y"])
    t = r["time"]
    held = np.sin(3 * 0.25 * np.floor(t / 0.25 + 1e-9))
    assert np.max(np.abs(r["y"] - held)) < 1e-15


@pytest.mark.parametrize("interface", INTERFACES)
def test_coinciding_instants_of_two_samples_are_one_event(corpus_fmu, interface):
    r = simulate(corpus_fmu("EventTests.CoincidingSamples"), interface, 2.0, step=0.05,
                 output=["n1", "n2", "either"])
    fifths = [Fraction(k, 5) for k in range(11)]
    thirds = [Fraction(3 * k, 10) for k in range(7)]
    t = r["time"]
    off = away(t, [float(x) for x in fifths + thirds])
    for name, instants in [("n1", fifths), ("n2", thirds), ("either", set(fifths + thirds))]:
        count = np.array([sum(1 for x in instants if x <= Fraction(s)) for s in t])
        assert np.array_equal(r[name][off], count[off]), name
    assert r["either"][-1] == 14   # 11 + 7 instants, 4 of them shared (0, 0.6, 1.2, 1.8)


# ---- edge, change, initial, terminal, terminate -----------------------------------------

@pytest.mark.parametrize("interface", INTERFACES)
def test_edge_and_change(corpus_fmu, interface):
    r = simulate(corpus_fmu("EventTests.EdgeAndChange"), interface, 2.5, step=0.01,
                 output=["high", "rises", "changes", "changesOfRises"])
    t = r["time"]
    ups = [1 / 12 + k for k in range(3)]
    downs = [5 / 12 + k for k in range(3)]
    off = away(t, ups + downs)
    rises = np.searchsorted(ups, t, side="right")
    falls = np.searchsorted(downs, t, side="right")
    assert np.array_equal(r["high"][off], (rises > falls)[off])
    assert np.array_equal(r["rises"][off], rises[off])
    assert np.array_equal(r["changes"][off], (rises + falls)[off])
    assert np.array_equal(r["changesOfRises"][off], rises[off])


@pytest.mark.parametrize("interface", INTERFACES)
def test_initial_in_when_conditions_and_as_a_value(corpus_fmu, interface):
    r = simulate(corpus_fmu("EventTests.InitialAndSamples"), interface, 2.2, step=0.1,
                 output=["n", "held", "first"])
    t = r["time"]
    off = away(t, [0.5, 1.0, 1.5, 2.0])
    assert np.array_equal(r["n"][off], (1 + np.floor(t / 0.5)).astype(int)[off])
    assert np.all(r["held"] == 3.0) and not np.any(r["first"])


@pytest.mark.parametrize("cls", [FMU2Slave, FMU2Model])
def test_initial_is_true_during_the_initialization(corpus_fmu, cls, tmp_path):
    f, vr = instantiate(corpus_fmu("EventTests.InitialAndSamples"), cls, tmp_path)
    f.setupExperiment(startTime=0)
    f.setReal([vr["x0"]], [5.0])
    f.enterInitializationMode()
    assert f.getBoolean([vr["first"]]) == [True]
    assert real(f, vr, "held") == 5.0 and f.getInteger([vr["n"]]) == [1]   # fired
    f.exitInitializationMode()
    assert f.getBoolean([vr["first"]]) == [False] and f.getInteger([vr["n"]]) == [1]
    f.terminate()
    f.freeInstance()


def test_terminal_is_true_in_the_last_event(corpus_fmu, tmp_path):
    fmu = corpus_fmu("EventTests.TerminalValue")
    f, vr = initialized(fmu, FMU2Slave, tmp_path / "cs", tolerance=1e-8)
    for k in range(10):
        f.doStep(0.1 * k, 0.1)
    assert real(f, vr, "atEnd") == -1.0 and f.getBoolean([vr["last"]]) == [False]
    x = real(f, vr, "x")
    assert abs(x - math.exp(-1)) < STATE_ERROR
    f.terminate()
    assert real(f, vr, "atEnd") == x and f.getBoolean([vr["last"]]) == [True]
    f.freeInstance()
    m, vr = initialized(fmu, FMU2Model, tmp_path / "me")
    m.newDiscreteStates()
    m.enterContinuousTimeMode()
    m.setTime(0.0)
    m.terminate()
    assert real(m, vr, "atEnd") == 1.0 and m.getBoolean([vr["last"]]) == [True]
    m.freeInstance()


def test_terminate_in_co_simulation(corpus_fmu, tmp_path):
    """FMI 2.0, 4.2.3: fmi2DoStep returns fmi2Discard, fmi2Terminated is true and
    fmi2LastSuccessfulTime the time of terminate(); the instance takes no further step."""
    log = Log()
    f, vr = initialized(corpus_fmu("EventTests.TerminateAtThreshold"), FMU2Slave, tmp_path,
                        log=log)
    f.doStep(0.0, 0.5)
    assert not f.getBooleanStatus(fmi2Terminated)
    with pytest.raises(FMICallException) as info:
        f.doStep(0.5, 0.5)
    assert info.value.status == DISCARD
    assert f.getBooleanStatus(fmi2Terminated)
    t = f.getRealStatus(fmi2LastSuccessfulTime)
    assert abs(t - 0.7) < 1e-11 and abs(real(f, vr, "x") - t) < 1e-12
    assert f"terminate() at t = {t:.17g}: x reached xMax" in log.text()
    with pytest.raises(FMICallException):
        f.doStep(t, 0.1)
    f.terminate()
    f.freeInstance()


@pytest.mark.parametrize("interface", INTERFACES)
def test_terminate_ends_the_simulation(corpus_fmu, interface):
    """fmpy stops where the FMU asks (CS: fmi2Terminated after fmi2Discard; ME: the event
    info's terminateSimulation)."""
    r = simulate_fmu(corpus_fmu("EventTests.TerminateAtThreshold"),
                     fmi_type="CoSimulation" if interface == "CS" else "ModelExchange",
                     stop_time=2.0, output_interval=0.1, output=["x"])
    assert abs(r["time"][-1] - 0.7) < 1e-11 and abs(r["x"][-1] - 0.7) < 1e-11


def test_terminate_in_model_exchange_sets_terminate_simulation(corpus_fmu, tmp_path):
    m, vr = initialized(corpus_fmu("EventTests.TerminateAtThreshold"), FMU2Model, tmp_path)
    assert not m.newDiscreteStates()[1]
    m.enterContinuousTimeMode()
    m.setTime(0.75)
    m.setContinuousStates((ctypes.c_double * 1)(0.75), 1)
    m.enterEventMode()
    needed, terminate = m.newDiscreteStates()[:2]
    assert terminate
    m.terminate()
    m.freeInstance()


# ---- delay ---------------------------------------------------------------------------------

@pytest.mark.parametrize("interface", INTERFACES)
def test_delay_of_a_sine(corpus_fmu, interface):
    """Cubic interpolation of a history 0.01 s apart (d = 0.305 s: between its points):
    9/16 h^4/24 w^4 = 3.7e-9 at most."""
    r = simulate(corpus_fmu("EventTests.DelayedSine"), interface, 3.0, step=0.01,
                 output=["y", "z", "dv", "x"])
    t = r["time"]
    w, d = 2.0, 0.305
    assert np.max(np.abs(r["y"] - np.where(t > d, np.sin(w * (t - d)), 0.0))) < 1e-8
    dv = 0.2 + 0.1 * np.sin(t)
    assert np.max(np.abs(r["z"] - np.where(t > dv, np.sin(w * (t - dv)), 0.0))) < 1e-8
    assert np.max(np.abs(r["x"] - np.where(t > d, (1 - np.cos(w * (t - d))) / w, 0.0))) < STATE_ERROR


@pytest.mark.parametrize("interface", INTERFACES)
def test_delay_differential_equation(corpus_fmu, interface):
    r = simulate(corpus_fmu("EventTests.DelayedDecay"), interface, 3.0, step=0.01, output=["x"])
    t = r["time"]
    exact = piecewise(t, [1, 2], [lambda s: 1 - s, lambda s: (s - 1) ** 2 / 2 - (s - 1),
                                  lambda s: -(s - 2) ** 3 / 6 + (s - 2) ** 2 / 2 - 0.5])
    assert np.max(np.abs(r["x"] - exact)) < STATE_ERROR


def test_the_output_derivative_of_a_delay_is_that_of_the_delayed_signal(corpus_fmu, tmp_path):
    """y = delay(sin(w t), d): fmi2GetRealOutputDerivatives gives w cos(w (t - d)) at every
    communication point after d, from the derivative of the history's cubic (its error on
    points 0.01 s apart at most about h^3 w^4 / 12 = 1.3e-6; 1.5e-9 measured); before d, y holds
    the start value and its derivative is 0.  A derivative without the time's seed would be 0
    throughout."""
    f, vr = initialized(corpus_fmu("EventTests.DelayedFeedback"), FMU2Slave, tmp_path)
    w, d, t, worst = 2.0, 0.305, 0.0, 0.0
    for k in range(150):
        f.doStep(t, 0.01)
        t = (k + 1) * 0.01
        slope = f.getRealOutputDerivatives([vr["y"]], [1])[0]
        if t < d:
            assert slope == 0.0, (t, slope)
        elif t > d + 0.05:
            worst = max(worst, abs(slope - w * math.cos(w * (t - d))))
    f.terminate()
    f.freeInstance()
    assert worst < 1e-7, worst


@pytest.mark.slow
def test_a_delay_makes_the_derivatives_depend_on_time(tmp_path):
    """der(x) = -delay(x, 1) reads the time through the history: Rosenbrock23 needs its df/dt
    (a model found autonomous gets df/dt = 0)."""
    from conftest import MODELS
    model_c = tmp_path / "model.c"
    build_fmu(f"{MODELS}/EventTests.mo", "EventTests.DelayedDecay", str(tmp_path / "d.fmu"),
              emit_c=str(model_c))
    assert ".autonomous = 0" in model_c.read_text()


# ---- reinit --------------------------------------------------------------------------------

@pytest.mark.parametrize("interface", INTERFACES)
def test_reinit_and_assignment_in_an_if_equation(corpus_fmu, interface):
    r = simulate(corpus_fmu("EventTests.ResetInIf"), interface, 4.4, step=0.05,
                 output=["x", "resets", "mode"])
    t = r["time"]
    resets = [1.0, 2.0, 3.0, 3.5, 4.0]
    off = away(t, resets, 1e-6)
    count = np.searchsorted(resets, t, side="right")
    assert np.array_equal(r["resets"][off], count[off])
    assert np.array_equal(r["mode"][off], np.select([count == 0, count <= 2], [0, 1], 2)[off])
    start = np.array([0.0] + resets)[count]
    exact = np.where(count <= 2, t - start, 0.5 + t - start)
    assert np.max(np.abs(r["x"] - exact)[off]) < 1e-9


@pytest.mark.parametrize("interface", INTERFACES)
def test_state_and_time_event_in_one_when_clause(corpus_fmu, interface):
    r = simulate(corpus_fmu("EventTests.ElsewhenReinit"), interface, 6.0, step=0.01,
                 output=["x", "resets"])
    ln2 = math.log(2)
    events = [k * ln2 for k in range(1, 5)] + [3.0]
    events += [3.0 + math.log(4) + k * ln2 for k in range(5)]
    t = r["time"]
    off = away(t, events, 1e-6)
    index = np.searchsorted(events, t, side="right")
    last = np.array([0.0] + events)[index]
    exact = np.where((index == 5), 2 * np.exp(-(t - 3.0)), np.exp(-(t - last)))
    assert np.max(np.abs(r["x"] - exact)[off]) < STATE_ERROR
    assert np.array_equal(r["resets"][off], (index - (index >= 5))[off])


# ---- when-statements ------------------------------------------------------------------------

@pytest.mark.parametrize("interface", INTERFACES)
def test_when_statements_in_algorithm_sections(corpus_fmu, interface):
    r = simulate(corpus_fmu("EventTests.WhenStatements"), interface, 1.6, step=0.05,
                 output=["n", "held"])
    t = r["time"]
    off = away(t, [0.5, 0.8] + [0.25 * k for k in range(7)])
    assert np.array_equal(r["n"][off], np.select([t < 0.5, t < 0.8], [0, 1], 11)[off])
    assert np.max(np.abs(r["held"] - np.sin(0.25 * np.floor(t / 0.25)))[off]) < 1e-15


@pytest.mark.parametrize("interface", INTERFACES)
def test_a_when_statement_on_initial_fires_once_at_the_initialization(corpus_fmu, interface):
    """MLS 8.6: a when-statement whose condition reads initial() is active at the
    initialization, in the event iteration that ends it (as a when-equation on initial()),
    and only there: count is 1 from t = 0 and 2 from T = 0.5, a = 2 k count."""
    r = simulate(corpus_fmu("EventTests.InitialWhenStatement"), interface, 1.0, step=0.05,
                 output=["count", "a"])
    t = r["time"]
    off = away(t, [0.5])
    expected = np.where(t < 0.5, 1, 2)
    assert np.array_equal(r["count"][off], expected[off])
    assert np.array_equal(r["a"][off], 6.0 * expected[off])


# ---- assert ------------------------------------------------------------------------------

def test_assert_fails_the_step_that_violates_it(corpus_fmu, tmp_path):
    """Co-Simulation: the step that passes x = 1 is discarded at the last point where the
    condition holds, with the assert's message; the warning is logged once."""
    log = Log()
    f, vr = initialized(corpus_fmu("EventTests.Assertions"), FMU2Slave, tmp_path, log=log)
    for k in range(9):
        f.doStep(0.1 * k, 0.1)
    with pytest.raises(FMICallException) as info:
        f.doStep(0.9, 0.2)
    assert info.value.status == DISCARD
    assert 1 - 1e-12 < f.getRealStatus(fmi2LastSuccessfulTime) < 1
    assert not f.getBooleanStatus(fmi2Terminated)
    text = log.text()
    assert text.count("x is above the limit") == 1 and "assert (level warning)" in text
    assert "EventTests.mo:" in text and "assert failed at t = 1" in text
    assert "x is above twice the limit" in text
    f.freeInstance()


def test_assert_in_model_exchange_discards_the_evaluation(corpus_fmu, tmp_path):
    m, vr = initialized(corpus_fmu("EventTests.Assertions"), FMU2Model, tmp_path)
    m.newDiscreteStates()
    m.enterContinuousTimeMode()
    m.setTime(0.9)
    m.setContinuousStates((ctypes.c_double * 1)(0.9), 1)
    m.getDerivatives((ctypes.c_double * 1)(), 1)
    m.setContinuousStates((ctypes.c_double * 1)(1.1), 1)
    with pytest.raises(FMICallException) as info:
        m.getDerivatives((ctypes.c_double * 1)(), 1)
    assert info.value.status == DISCARD   # the importer may retry with a smaller step
    m.freeInstance()


# ---- FMI: the next event time, FMU states --------------------------------------------------

def test_model_exchange_reports_the_next_event_time(corpus_fmu, tmp_path):
    m, vr = initialized(corpus_fmu("EventTests.StepInput"), FMU2Model, tmp_path)
    needed, _, _, _, defined, next_time = m.newDiscreteStates()
    assert not needed and defined and next_time == 0.25
    m.enterContinuousTimeMode()
    m.setTime(0.25)
    assert m.completedIntegratorStep()[0]   # a time event the importer has reached is due
    m.enterEventMode()
    while m.newDiscreteStates()[0]:
        pass
    assert m.newDiscreteStates()[4:] == (True, 0.65) and real(m, vr, "u") == 2.0
    m.terminate()
    m.freeInstance()


@pytest.mark.parametrize("model", ["SampledCounter", "DelayedSine", "TimeRelations",
                                   "BouncingBall", "DiscreteThreshold"])
def test_fmu_state_with_time_events_and_delays_rolls_back_bit_identically(
        corpus_fmu, tmp_path, model):
    """Saved between events (serialized and read back), the state of the time events, the
    samples and the delay histories: every variable after it again as the first time."""
    fmu = corpus_fmu(f"EventTests.{model}")
    f, vr = initialized(fmu, FMU2Slave, tmp_path)
    by_type = {}
    for v in read_model_description(fmu).modelVariables:
        by_type.setdefault(v.type, []).append(v.valueReference)
    for k in range(4):
        f.doStep(0.1 * k, 0.1)
    saved = f.serializeFMUstate(f.getFMUstate())

    def run():
        values = []
        for k in range(4, 12):
            f.doStep(0.1 * k, 0.1)
            values.append((f.getReal(by_type["Real"]), f.getInteger(by_type.get("Integer", [])),
                           f.getBoolean(by_type.get("Boolean", []))))
        return values

    first = run()
    f.setFMUstate(f.deSerializeFMUstate(saved))
    assert run() == first
    f.terminate()
    f.freeInstance()


def test_forged_delay_history_is_refused(corpus_fmu, tmp_path):
    log = Log()
    f, vr = initialized(corpus_fmu("EventTests.DelayedSine"), FMU2Slave, tmp_path, log=log)
    f.doStep(0.0, 0.5)
    saved = bytearray(f.serializeFMUstate(f.getFMUstate()))
    # the last ints of the persistent block: the delays' first points, counts and dropped
    # flags (2 each), the Integers before the last when-clauses (solver.method, maxSteps)
    count_of_first_delay = len(saved) - 4 * 6
    assert int.from_bytes(saved[count_of_first_delay:count_of_first_delay + 4], "little") > 0
    saved[count_of_first_delay:count_of_first_delay + 4] = (5000).to_bytes(4, "little")
    with pytest.raises(FMICallException) as info:
        f.deSerializeFMUstate(bytes(saved))
    assert info.value.status == ERROR
    assert "a delay's history is out of its ring" in log.text()
    f.terminate()
    f.freeInstance()


@pytest.mark.parametrize("model,start_values,named", [
    ("SampledCounter", {"interval": 0.0}, "sample(start = 0.0005, interval = 0) at t = 0"),
    ("DelayedSine", {"d": -0.1}, "delay(..., delayTime = -0.1, delayMax = -0.1) at t = 0"),
    ("DelayedSine", {"dMax": 0.25}, "delayMax = 0.25) at t = 0.52"),
])
def test_bad_arguments_of_sample_and_delay_are_refused(corpus_fmu, tmp_path, model,
                                                       start_values, named):
    """A sample interval that is not positive, a delay time outside [0, delayMax] (the
    varying one, 0.2 + 0.1 sin(t), passes 0.25 at t = 0.5236) end the simulation with a
    message naming the values and the time."""
    log = Log()
    f, vr = instantiate(corpus_fmu(f"EventTests.{model}"), FMU2Slave, tmp_path, log)
    f.setupExperiment(startTime=0)
    for name, value in start_values.items():
        f.setReal([vr[name]], [value])
    f.enterInitializationMode()
    with pytest.raises(FMICallException) as info:
        f.exitInitializationMode()
        f.doStep(0.0, 1.0)
    assert info.value.status in (DISCARD, ERROR)
    assert named in log.text()
    f.freeInstance()


# ---- translation errors --------------------------------------------------------------------

@pytest.mark.parametrize("equations,named", [
    ("when x > 1 then reinit(y, 0); end when;", "y is not a state"),
    ("when edge(x > 1) then n = pre(n) + 1; end when;", "edge(...) must have exactly one"),
    ("when change(x) then n = pre(n) + 1; end when;", "change(...) must name a discrete"),
    ("when sample(0, x) then n = pre(n) + 1; end when;", "sample interval is not parameter"),
    ("y = delay(x, 0.1, x);", "delayMax argument must be a parameter expression"),
])
def test_event_operators_used_wrongly_are_refused(tmp_path, equations, named):
    """rumoca 0.10.2 checks the operands of the event operators; its message reaches the
    user with the file."""
    source = tmp_path / "Wrong.mo"
    source.write_text("model Wrong\n  Real x(start = 0, fixed = true);\n  Real y;\n"
                      "  Integer n(start = 0, fixed = true);\nequation\n  der(x) = 1;\n"
                      + ("  y = 1;\n" if "delay" not in equations else "") + "  " + equations
                      + "\nend Wrong;\n")
    with pytest.raises(ModelError) as info:
        build_fmu(str(source), "Wrong", str(tmp_path / "Wrong.fmu"))
    assert named in str(info.value) and "Wrong.mo" in str(info.value)


# ---- every model of the corpus --------------------------------------------------------------

EVENT_MODELS = ["BouncingBall", "SampledCounter", "StepInput", "TimeRelations",
                "DiscreteThreshold", "TimeEventInAlgorithm", "SampleAndHold",
                "CoincidingSamples", "EdgeAndChange", "InitialAndSamples", "TerminalValue",
                "TerminateAtThreshold", "DelayedSine", "DelayedDecay", "DelayedFeedback", "ResetInIf",
                "ElsewhenReinit", "WhenStatements", "InitialWhenStatement", "Assertions",
                "RigidPairStep"]


@pytest.mark.parametrize("model", EVENT_MODELS)
def test_event_models_pass_fmpy_validation(corpus_fmu, model):
    assert validate_fmu(corpus_fmu(f"EventTests.{model}")) == []


@pytest.mark.parametrize("model", EVENT_MODELS)
def test_event_model_sources_compile_without_warnings(corpus_fmu, model, tmp_path):
    assert compile_sources_strictly(corpus_fmu(f"EventTests.{model}"), tmp_path) == ""


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
@pytest.mark.parametrize("model", ["BouncingBall", "SampledCounter", "DelayedSine",
                                   "WhenStatements"])
@pytest.mark.slow
def test_event_models_are_clean_under_valgrind(corpus_fmu, model, tmp_path):
    """instantiate -> simulate (ME and CS) -> free: reinit, samples, delay histories and
    when-statements make no memory errors and leak nothing."""
    check_under_valgrind(corpus_fmu(f"EventTests.{model}"), tmp_path)
