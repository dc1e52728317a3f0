"""Tests of the shared FMI 2.0 runtime (fmus/runtime), independent of the exporter.

The hand-written model tests/runtime_fixture/model.c (see its header for the Modelica source) is
compiled with the runtime exactly as the exporter builds an FMU, zipped with
tests/runtime_fixture/modelDescription.xml and run with fmpy.  It combines
  x' = -k x, with a when-clause counting the crossing of x < 0.5 (at t = ln 2) and
  a bouncing ball h'' = -g with reinit(v, -e pre(v)) at h < 0,
which have closed-form solutions, plus a nonlinear block (w^2 + w = x + b), a linear block
(3 v1 + v2 = x, v1 - v2 = 1), an output s = sqrt(x - xmin) that becomes NaN when xmin > x, and
an input u switching a relation (above = u > 0.5).
"""
import ctypes
import math
import shutil
import struct
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")

from fmpy import read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException, calloc, free  # noqa: E402
from fmpy.fmi2 import (  # noqa: E402
    FMU2Model,
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2LastSuccessfulTime,
    fmi2Terminated,
)
from fmpy.logging import addLoggerProxy  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from fmus.backend.package import write_runtime_sources  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
RUNTIME = ROOT / "fmus" / "runtime"
FIXTURE = ROOT / "tests" / "runtime_fixture"
IDENTIFIER = "RuntimeFixture"
GUID = "{8c4e810f-3df3-4a00-8276-176fa3c9f000}"

OK, WARNING, DISCARD, ERROR = 0, 1, 2, 3

# closed form of the ball (h0 = 1, v0 = 0, g = 9.81, e = 0.7)
G, E = 9.81, 0.7
T1 = math.sqrt(2 / G)
BOUNCE_TIMES = [T1 + 2 * T1 * sum(E**j for j in range(1, n)) for n in range(1, 6)]
LN2 = math.log(2)


def ball_height(t):
    t = np.asarray(t, dtype=float)
    h = 1 - G * t**2 / 2
    for n, tn in enumerate(BOUNCE_TIMES[:-1], start=1):
        after = t >= tn
        v = E**n * G * T1
        h = np.where(after, v * (t - tn) - G * (t - tn) ** 2 / 2, h)
    return h


def compile_runtime(model_c, output, extra_flags=()):
    """The runtime and model_c compiled into the shared library output in one gcc command
    (plus extra_flags), from the sources an FMU ships; returns gcc's messages."""
    sources = Path(output).parent / f"{Path(output).stem}-sources"
    sources.mkdir()
    write_runtime_sources(str(sources))
    command = ["gcc", "-shared", "-fPIC", "-O2", "-std=c99", "-Wall", *extra_flags,
               "-I", str(sources), str(model_c),
               *sorted(str(p) for p in sources.glob("*.c")), "-o", str(output), "-lm"]
    result = subprocess.run(command, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return result.stderr


@pytest.fixture(scope="session")
def fmu(tmp_path_factory):
    if shutil.which("gcc") is None:
        pytest.skip("gcc is not installed")
    build = tmp_path_factory.mktemp("runtime_fixture")
    binary = build / f"{IDENTIFIER}.so"
    compile_runtime(FIXTURE / "model.c", binary)
    path = build / f"{IDENTIFIER}.fmu"
    with zipfile.ZipFile(path, "w") as archive:
        archive.write(FIXTURE / "modelDescription.xml", "modelDescription.xml")
        archive.write(binary, f"binaries/linux64/{IDENTIFIER}.so")
    return path


@pytest.fixture(scope="session")
def unzipped(fmu, tmp_path_factory):
    directory = tmp_path_factory.mktemp("unzipped")
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(directory)
    return directory


@pytest.fixture(scope="session")
def vr(fmu):
    return {v.name: v.valueReference for v in read_model_description(str(fmu)).modelVariables}


class Log:
    """fmi2CallbackFunctions whose logger records (status, category, message)."""

    def __init__(self):
        self.messages = []
        self.callbacks = fmi2CallbackFunctions()
        self._logger = fmi2CallbackLoggerTYPE(self._log)  # kept alive with self
        self.callbacks.logger = self._logger
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(ctypes.byref(self.callbacks))  # formats the variadic message

    def _log(self, environment, instance, status, category, message):
        self.messages.append((status, category.decode(), message.decode()))

    def text(self):
        return "\n".join(message for _, _, message in self.messages)


def instance(unzipped, cls=FMU2Slave, log=None, guid=GUID, name="instance"):
    f = cls(guid=guid, unzipDirectory=str(unzipped), modelIdentifier=IDENTIFIER,
            instanceName=name)
    f.log = log or Log()  # the FMU keeps a pointer to the callbacks: keep them alive
    f.instantiate(callbacks=f.log.callbacks)
    return f


def started(unzipped, vr, method=4, step=1e-3, tolerance=None, log=None, values=None, name="a"):
    """A Co-Simulation instance after initialisation, with the given solver settings."""
    f = instance(unzipped, log=log, name=name)
    f.setupExperiment(tolerance=tolerance, startTime=0)
    f.setInteger([vr["solver.method"]], [method])
    f.setReal([vr["solver.step"]], [step])
    for name_, value in (values or {}).items():
        f.setReal([vr[name_]], [value])
    f.enterInitializationMode()
    f.exitInitializationMode()
    return f


def doubles(values):
    return (ctypes.c_double * len(values))(*values)


def read(getter, n):
    """Calls a Model Exchange getter (fmpy passes the output array through) and returns a list."""
    values = (ctypes.c_double * n)()
    getter(values, n)
    return list(values)


def failing(call, *args):
    """The status of an FMI call that must fail."""
    with pytest.raises(FMICallException) as info:
        call(*args)
    return info.value.status


# ---- build and model description ----

@pytest.mark.slow
def test_runtime_compiles_without_warnings(tmp_path):
    messages = compile_runtime(FIXTURE / "model.c", tmp_path / "strict.so",
                               ["-Wextra", "-pedantic", "-Werror"])
    assert messages == ""


def test_only_fmi_functions_are_exported(fmu, unzipped):
    if shutil.which("nm") is None:
        pytest.skip("nm is not installed")
    binary = unzipped / "binaries" / "linux64" / f"{IDENTIFIER}.so"
    result = subprocess.run(["nm", "-D", "--defined-only", str(binary)], capture_output=True,
                            text=True, check=True)
    symbols = [line.split()[-1] for line in result.stdout.splitlines() if line.strip()]
    assert symbols and all(s.startswith("fmi2") for s in symbols), symbols


def test_fmpy_validation(fmu):
    assert validate_fmu(str(fmu)) == []


# ---- simulation against the closed forms ----

# Co-Simulation, stop time 2 s, communication step 0.01 s, default tolerance 1e-6 (from the
# DefaultExperiment).  The fixed-step methods use 1 ms, the adaptive ones no step limit.
# Bounds on the error of x = exp(-t), with a margin of about 10 over the measured errors:
#   RK4 at 1 ms: global error ~ h^4 / 120 ~ 1e-14;  BS3 at 1 ms: ~ h^3 / 24 ~ 1e-11;
#   adaptive Bogacki-Shampine 3(2): error per unit step controlled to rtol, ~1e-8 measured;
#   Rosenbrock23 is second order (ode23s): its global error is ~ 1.5 rtol here;
#   Rodas4 is fourth order: its steps of 10 ms (the communication step) err by ~1e-11 in all.
# The ball's path is quadratic between bounces, which all five methods and the cubic Hermite
# interpolant of the event search reproduce exactly: the bounce times are found to the event
# tolerance (1e-12), so the height follows the closed form to ~1e-11.
CS_CASES = {1: (0.0, 2e-5), 2: (0.0, 1e-6), 3: (1e-3, 1e-9), 4: (1e-3, 1e-12), 5: (0.0, 1e-10)}


@pytest.mark.parametrize("method", sorted(CS_CASES))
def test_co_simulation_matches_closed_form(fmu, method):
    step, x_tolerance = CS_CASES[method]
    result = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=2, output_interval=0.01,
                          start_values={"solver.method": method, "solver.step": step},
                          output=["x", "h", "y", "s", "w", "v1", "v2", "count", "bounces",
                                  "t_low", "t_bounce", "above"])
    t = result["time"]
    x = result["x"]
    assert t[-1] == pytest.approx(2)
    assert np.max(np.abs(x - np.exp(-t))) < x_tolerance
    assert result["count"][-1] == 1
    assert result["t_low"][-1] == pytest.approx(LN2, abs=2 * x_tolerance / 0.5)
    assert result["bounces"][-1] == 4
    assert result["t_bounce"][-1] == pytest.approx(BOUNCE_TIMES[3], abs=1e-9)
    assert np.max(np.abs(result["h"] - ball_height(t))) < 1e-8
    # algebraic parts: outputs, the nonlinear and the linear block
    assert np.allclose(result["y"], x, rtol=0, atol=1e-15)
    assert np.allclose(result["s"], np.sqrt(x + 1), rtol=1e-15)
    # Newton applies its last correction (<= 1e-10, scaled): the remaining error is its square
    w = result["w"]
    assert np.max(np.abs(w * w + w - x)) < 1e-13
    assert np.max(np.abs(result["v1"] - (x + 1) / 4)) < 1e-15
    assert np.max(np.abs(result["v2"] - ((x + 1) / 4 - 1))) < 1e-15
    assert np.all(result["above"] == 0)


def test_model_exchange_with_cvode(fmu):
    # CVode at rtol 1e-8 (fmpy's default absolute tolerance): its global error here is ~2e-7.
    result = simulate_fmu(str(fmu), fmi_type="ModelExchange", solver="CVode", stop_time=2,
                          relative_tolerance=1e-8,
                          output=["x", "h", "count", "bounces", "t_low", "t_bounce"])
    t = result["time"]
    assert np.max(np.abs(result["x"] - np.exp(-t))) < 2e-6
    assert np.max(np.abs(result["h"] - ball_height(t))) < 2e-5
    assert result["count"][-1] == 1
    assert result["t_low"][-1] == pytest.approx(LN2, abs=2e-6)
    assert result["bounces"][-1] == 4
    assert result["t_bounce"][-1] == pytest.approx(BOUNCE_TIMES[3], abs=2e-5)


# one communication step over the whole event: the crossing must be found inside it
INSIDE_CASES = {1: (0.0, 1e-4), 2: (0.0, 1e-5), 3: (1e-3, 1e-9), 4: (1e-3, 1e-11), 5: (0.0, 1e-5)}


@pytest.mark.parametrize("method", sorted(INSIDE_CASES))
def test_events_are_located_inside_do_step(unzipped, vr, method):
    step, tolerance = INSIDE_CASES[method]
    f = started(unzipped, vr, method=method, step=step)
    f.doStep(0, 1.9)
    t_low, t_bounce = f.getReal([vr["t_low"], vr["t_bounce"]])
    count, bounces = f.getInteger([vr["count"], vr["bounces"]])
    assert count == 1 and bounces == 4
    # the located crossing of the numerical solution, which RK4 follows to ~1e-14: the event
    # tolerance is 1e-12; for the other methods the bound is their solution error / |x'|
    assert abs(t_low - LN2) < tolerance
    assert abs(t_bounce - BOUNCE_TIMES[3]) < 1e-9
    f.terminate()
    f.freeInstance()


@pytest.mark.parametrize("method, amplification", [(3, lambda h: 1 - h + h**2 / 2 - h**3 / 6),
                                                   (4, lambda h: 1 - h + h**2 / 2 - h**3 / 6
                                                    + h**4 / 24)])
def test_fixed_step_methods_take_ceil_h_over_step_substeps(unzipped, vr, method, amplification):
    # no events (threshold -1, g = 0): x(1) is the method's amplification factor for x' = -x
    # to the power of the number of substeps, ceil(1 / 0.3) = 4 steps of 0.25
    f = started(unzipped, vr, method=method, step=0.3, values={"threshold": -1, "g": 0})
    f.doStep(0, 1.0)
    (x,) = f.getReal([vr["x"]])
    assert x == pytest.approx(amplification(0.25) ** 4, rel=1e-14)
    f.freeInstance()


@pytest.mark.parametrize("method", [1, 5])
def test_rosenbrock_is_stable_on_a_stiff_problem(unzipped, vr, method):
    # k = 1e5: an explicit method needs ~1e5 steps per second for stability; the L-stable
    # Rosenbrock23 and Rodas4 cross the stiff transient in a few steps and damp it completely
    f = started(unzipped, vr, method=method, step=0.0, values={"k": 1e5})
    f.doStep(0, 1.0)
    x, t_low = f.getReal([vr["x"], vr["t_low"]])
    assert abs(x) < 1e-12
    assert t_low == pytest.approx(LN2 / 1e5, rel=1e-3)
    assert f.getInteger([vr["count"], vr["bounces"]]) == [1, 1]
    f.freeInstance()


# ---- FMU states, reset, independent instances ----

@pytest.mark.parametrize("method", [1, 2, 3, 4, 5])
def test_fmu_state_rollback_is_bit_identical(unzipped, vr, method):
    f = started(unzipped, vr, method=method, step=1e-2 if method in (3, 4) else 0.0)
    f.doStep(0, 0.3)
    state = f.getFMUstate()
    serialized = f.serializeFMUstate(state)
    names = [vr["x"], vr["h"], vr["v"], vr["w"], vr["t_low"], vr["t_bounce"]]

    def run():
        t, values = 0.3, []
        for _ in range(10):
            f.doStep(t, 0.17)
            t += 0.17
            values.append(f.getReal(names) + f.getInteger([vr["count"], vr["bounces"]]))
        return values

    first = run()
    f.setFMUstate(state)
    second = run()
    copy = f.deSerializeFMUstate(serialized)
    f.setFMUstate(copy)
    third = run()
    assert first == second == third
    f.freeFMUstate(state)
    f.freeFMUstate(copy)
    f.freeInstance()


def test_model_exchange_fmu_state(unzipped, vr):
    f = instance(unzipped, FMU2Model)
    f.setupExperiment(startTime=0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    f.newDiscreteStates()
    f.enterContinuousTimeMode()
    f.setTime(0.3)
    f.setContinuousStates(doubles([0.7, 0.5, -3.0]), 3)
    state = f.getFMUstate()
    f.setTime(0.4)
    f.setContinuousStates(doubles([0.6, 0.2, -4.0]), 3)
    f.enterEventMode()
    f.setFMUstate(state)  # back in continuous-time mode at t = 0.3
    assert read(f.getContinuousStates, 3) == [0.7, 0.5, -3.0]
    assert read(f.getDerivatives, 3) == [-0.7, -3.0, -G]
    f.setContinuousStates(doubles([0.7, 0.5, -3.0]), 3)
    f.freeFMUstate(state)
    f.freeInstance()


def test_fmu_state_of_another_instance_type_is_rejected(unzipped, vr):
    log = Log()
    cs = started(unzipped, vr, log=log)
    me = instance(unzipped, FMU2Model, log=log)
    state = cs.getFMUstate()
    assert failing(me.setFMUstate, state) == ERROR
    assert "does not belong to this model and instance type" in log.text()
    cs.freeFMUstate(state)
    me.freeInstance()
    cs.freeInstance()


def test_reset_returns_to_start_values(unzipped, vr):
    f = started(unzipped, vr)
    f.setReal([vr["k"]], [3.0])
    f.doStep(0, 1.0)
    f.reset()
    f.setupExperiment(startTime=0)
    f.enterInitializationMode()
    assert f.getReal([vr["x"], vr["k"], vr["mk"]]) == [1.0, 1.0, -1.0]
    assert f.getInteger([vr["count"], vr["solver.method"]]) == [0, 1]
    f.exitInitializationMode()
    f.setInteger([vr["solver.method"]], [4])
    f.doStep(0, 1.0)
    assert f.getReal([vr["x"]])[0] == pytest.approx(math.exp(-1), abs=1e-12)
    f.freeInstance()


def test_instances_are_independent(unzipped, vr):
    a = started(unzipped, vr, name="a")
    b = started(unzipped, vr, name="b", values={"k": 2.0})
    t = 0.0
    for _ in range(10):
        a.doStep(t, 0.1)
        b.doStep(t, 0.1)
        t += 0.1
    assert a.getReal([vr["x"]])[0] == pytest.approx(math.exp(-1), abs=1e-12)
    assert b.getReal([vr["x"]])[0] == pytest.approx(math.exp(-2), abs=1e-12)
    assert a.getInteger([vr["count"]]) == [1] and b.getInteger([vr["count"]]) == [1]
    assert a.getReal([vr["t_low"]])[0] == pytest.approx(LN2, abs=1e-10)
    assert b.getReal([vr["t_low"]])[0] == pytest.approx(LN2 / 2, abs=1e-10)
    a.freeInstance()
    b.freeInstance()


# ---- lazy evaluation, parameters, inputs, blocks ----

def test_initialization_mode_evaluates_lazily(unzipped, vr):
    f = instance(unzipped)
    f.setupExperiment(startTime=0)
    f.enterInitializationMode()
    f.setReal([vr["k"]], [2.0])
    assert f.getReal([vr["mk"], vr["der(x)"]]) == [-2.0, -2.0]
    f.setReal([vr["x"]], [0.25])  # a state's start value, below the threshold
    assert f.getReal([vr["der(x)"]]) == [-0.5]
    assert f.getBoolean([vr["low"]]) == [True]
    f.exitInitializationMode()
    # low is true from the start: no edge, so the when-clause does not fire at t0
    assert f.getInteger([vr["count"]]) == [0]
    f.freeInstance()


def test_tunable_parameter_during_simulation(unzipped, vr):
    f = started(unzipped, vr)
    f.doStep(0, 1.0)
    f.setReal([vr["k"]], [2.0])
    assert f.getReal([vr["mk"], vr["der(x)"]]) == pytest.approx([-2.0, -2 * math.exp(-1)])
    f.doStep(1.0, 1.0)
    assert f.getReal([vr["x"]])[0] == pytest.approx(math.exp(-3), abs=1e-12)
    f.freeInstance()


def test_input_switches_a_relation_between_steps(unzipped, vr):
    f = started(unzipped, vr)
    f.doStep(0, 0.5)
    assert f.getInteger([vr["above"]]) == [0]
    f.setReal([vr["u"]], [1.0])
    assert f.getInteger([vr["above"]]) == [1]  # the event iteration runs on the get
    x, y = f.getReal([vr["x"], vr["y"]])
    assert y == x + 1
    f.doStep(0.5, 0.5)
    f.setReal([vr["u"]], [0.0])
    f.doStep(1.0, 0.5)  # and before the step when nothing was read
    assert f.getInteger([vr["above"]]) == [0]
    f.freeInstance()


def test_linear_block_costs_one_jacobian(unzipped, vr):
    f = started(unzipped, vr)
    # one Jacobian: f(x0), n = 2 finite-difference columns, the Newton step f(x1), at most one
    # chord step f(x2) with the same factors (it removes the ~1e-8 error of the finite-difference
    # Jacobian) and the final correction below the tolerance f(x3): at most n + 4 = 6 calls.
    # A second Jacobian would take at least 2 n + 3 = 7.
    assert f.getReal([vr["lin_calls"]])[0] <= 6
    t = 0.0
    for _ in range(5):
        f.doStep(t, 0.2)
        t += 0.2
        assert f.getReal([vr["lin_calls"]])[0] <= 6
    f.freeInstance()


def test_newton_failure_is_reported(unzipped, vr):
    log = Log()
    f = instance(unzipped, log=log)
    f.setupExperiment(startTime=0)
    f.setReal([vr["b"]], [-2.0])  # w^2 + w = x - 2 has no real root for x < 1.75
    f.enterInitializationMode()
    assert failing(f.exitInitializationMode) == ERROR
    text = log.text()
    assert "nonlinear block w^2 + w = x + b failed at t = 0" in text
    assert "residual norm" in text and "unknowns: w = " in text
    assert failing(f.doStep, 0, 0.1) == ERROR  # the instance is in the error state
    assert "fmi2DoStep: not allowed in state error" in log.text()
    f.reset()  # the way out of the error state
    f.setupExperiment(startTime=0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    f.freeInstance()


# ---- NaN paths ----

def test_nan_in_co_simulation_discards_the_step(unzipped, vr):
    log = Log()
    f = started(unzipped, vr, method=2, step=0.0, log=log, values={"xmin": 0.7})
    t_nan = math.log(1 / 0.7)  # s = sqrt(x - 0.7) is NaN after this time
    assert failing(f.doStep, 0, 1.0) == DISCARD
    t_last = f.getRealStatus(fmi2LastSuccessfulTime)
    assert t_last == pytest.approx(t_nan, abs=1e-5)  # BS3(2) at rtol 1e-6
    assert f.getBooleanStatus(fmi2Terminated) is False or \
        f.getBooleanStatus(fmi2Terminated) == 0
    x, s = f.getReal([vr["x"], vr["s"]])  # the instance is at the last accepted point
    assert x == pytest.approx(math.exp(-t_last), abs=1e-5) and math.isfinite(s)
    text = log.text()
    assert "s = " in text and "is not finite at t = 0.3566" in text
    assert "fmi2DoStep: step discarded at t = 0.3566" in text
    # the failed tries before (retried with smaller steps) were not logged: one message, with
    # status fmi2Discard, gives the integrator's reason and the model's (which variable, when)
    assert len(log.messages) == 1 and log.messages[0][0] == DISCARD
    assert failing(f.doStep, t_last, 0.1) == ERROR
    assert "fmi2DoStep: not allowed in state stepFailed" in log.text()
    f.terminate()
    f.freeInstance()


def test_nan_in_fixed_step_method_discards_at_last_good_substep(unzipped, vr):
    f = started(unzipped, vr, method=4, step=0.01, values={"xmin": 0.7})
    assert failing(f.doStep, 0, 1.0) == DISCARD
    t_last = f.getRealStatus(fmi2LastSuccessfulTime)
    assert math.log(1 / 0.7) - 0.01 <= t_last <= math.log(1 / 0.7)
    assert round(t_last / 0.01) == pytest.approx(t_last / 0.01, abs=1e-9)  # a grid point
    f.freeInstance()


def test_nan_at_initialization_is_an_error(unzipped, vr):
    log = Log()
    f = instance(unzipped, log=log)
    f.setupExperiment(startTime=0)
    f.setReal([vr["xmin"]], [2.0])
    f.enterInitializationMode()
    assert failing(f.exitInitializationMode) == ERROR
    assert any(status == ERROR and category == "logError" and "s = " in message
               and "is not finite at t = 0" in message
               for status, category, message in log.messages)
    f.freeInstance()


def test_nan_in_model_exchange_is_discarded(unzipped, vr):
    log = Log()
    f = instance(unzipped, FMU2Model, log=log)
    f.setupExperiment(startTime=0)
    f.setReal([vr["xmin"]], [0.7])
    f.enterInitializationMode()
    f.exitInitializationMode()
    assert f.newDiscreteStates()[0] == 0
    f.enterContinuousTimeMode()
    f.setTime(0.5)
    f.setContinuousStates(doubles([0.6, 1.0, 0.0]), 3)
    assert failing(read, f.getDerivatives, 3) == DISCARD  # FMI 2.0: retry with a smaller step
    # one message, logged with the status returned
    assert log.messages == [(DISCARD, "logStatusDiscard", log.messages[0][2])]
    assert log.messages[0][2].startswith("fmi2GetDerivatives: s = ")
    assert "is not finite at t = 0.5" in log.text()
    f.setContinuousStates(doubles([0.9, 1.0, 0.0]), 3)  # still in continuous-time mode
    assert read(f.getDerivatives, 3) == pytest.approx([-0.9, 0.0, -G])
    f.terminate()
    f.freeInstance()


def test_model_exchange_event_iteration(unzipped, vr):
    f = instance(unzipped, FMU2Model)
    f.setupExperiment(startTime=0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    f.newDiscreteStates()
    f.enterContinuousTimeMode()
    f.setTime(0.46)
    f.setContinuousStates(doubles([0.6, -0.01, -4.5]), 3)  # the ball just below the floor
    assert read(f.getEventIndicators, 3)[1] > 0
    f.enterEventMode()
    # evaluating in event mode before fmi2NewDiscreteStates must not hide the edge of h < 0
    assert f.getReal([vr["h"]]) == [-0.01]
    info = f.newDiscreteStates()
    assert info[0] == 1 and info[3] == 1  # newDiscreteStatesNeeded, valuesOfContinuousStatesChanged
    info = f.newDiscreteStates()
    assert info[0] == 0 and info[3] == 1  # converged; the reinit is reported for the event
    f.enterContinuousTimeMode()
    assert read(f.getContinuousStates, 3) == pytest.approx([0.6, -0.01, 0.7 * 4.5])
    assert f.getInteger([vr["bounces"]]) == [1]
    assert f.getReal([vr["t_bounce"]]) == [0.46]
    f.freeInstance()


# ---- the state machine and invalid arguments ----

def test_wrong_guid(unzipped):
    log = Log()
    with pytest.raises(Exception):  # noqa: B017 - fmpy raises a bare Exception
        instance(unzipped, log=log, guid="{00000000-0000-0000-0000-000000000000}")
    assert "fmi2Instantiate: wrong GUID {00000000-0000-0000-0000-000000000000}" in log.text()


def test_calls_in_the_wrong_state(unzipped, vr):
    log = Log()
    f = instance(unzipped, log=log)
    assert failing(f.doStep, 0, 0.1) == ERROR
    assert "fmi2DoStep: not allowed in state instantiated" in log.text()
    assert failing(f.getReal, [vr["x"]]) == ERROR
    assert "fmi2GetReal: not allowed in state instantiated" in log.text()
    f.setupExperiment(startTime=0)
    f.enterInitializationMode()
    assert failing(f.doStep, 0, 0.1) == ERROR
    assert "fmi2DoStep: not allowed in state initializationMode" in log.text()
    assert failing(f.setupExperiment, None, 0.0) == ERROR
    assert "fmi2SetupExperiment: not allowed in state initializationMode" in log.text()
    f.exitInitializationMode()
    assert failing(f.exitInitializationMode) == ERROR
    assert "fmi2ExitInitializationMode: not allowed in state stepComplete" in log.text()
    # a Model Exchange function on a Co-Simulation instance
    enter_event_mode = f.dll.fmi2EnterEventMode
    enter_event_mode.argtypes, enter_event_mode.restype = [ctypes.c_void_p], ctypes.c_int
    assert enter_event_mode(f.component) == ERROR
    assert "fmi2EnterEventMode: not allowed in Co-Simulation" in log.text()
    assert failing(f.cancelStep) == ERROR
    assert "fmi2CancelStep: not allowed, fmi2DoStep never returns fmi2Pending" in log.text()
    f.doStep(0, 0.1)  # the failed calls left the instance usable
    f.terminate()
    assert failing(f.doStep, 0.1, 0.1) == ERROR
    assert "fmi2DoStep: not allowed in state terminated" in log.text()
    f.freeInstance()


def test_model_exchange_wrong_state(unzipped, vr):
    log = Log()
    f = instance(unzipped, FMU2Model, log=log)
    f.setupExperiment(startTime=0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    assert failing(f.setContinuousStates, doubles([1.0, 1.0, 0.0]), 3) == ERROR
    assert "fmi2SetContinuousStates: not allowed in state eventMode" in log.text()
    f.enterContinuousTimeMode()
    assert failing(f.newDiscreteStates) == ERROR
    assert "fmi2NewDiscreteStates: not allowed in state continuousTimeMode" in log.text()
    assert failing(f.setInteger, [vr["solver.method"]], [2]) == ERROR
    assert "fmi2SetInteger: not allowed in state continuousTimeMode" in log.text()
    assert failing(f.setReal, [vr["k"]], [2.0]) == ERROR
    assert "fmi2SetReal: cannot set k (value reference 6, parameter) in state " \
           "continuousTimeMode" in log.text()
    f.setReal([vr["u"]], [1.0])  # a continuous input may be set
    assert f.getReal([vr["y"]]) == [2.0]
    assert failing(read, f.getDerivatives, 2) == ERROR
    assert "fmi2GetDerivatives: nx = 2, but the model has 3" in log.text()
    f.freeInstance()


def test_invalid_value_references_and_kinds(unzipped, vr):
    log = Log()
    f = instance(unzipped, log=log)
    f.setupExperiment(startTime=0)
    f.enterInitializationMode()
    assert failing(f.getReal, [99]) == ERROR
    assert "fmi2GetReal: invalid value reference 99 (the model has 23 Real variables)" in log.text()
    assert failing(f.setInteger, [5], [1]) == ERROR
    assert "fmi2SetInteger: invalid value reference 5 (the model has 5 Integer variables)" \
        in log.text()
    assert failing(f.getBoolean, [1]) == ERROR
    assert failing(f.getString, [0]) == ERROR
    assert "fmi2GetString: invalid value reference 0 (the model has 0 String variables)" \
        in log.text()
    assert failing(f.setString, [0], ["a"]) == ERROR
    for name, kind in [("y", "output"), ("mk", "calculated parameter"),
                       ("der(x)", "state derivative")]:
        assert failing(f.setReal, [vr[name]], [1.0]) == ERROR
        assert f"fmi2SetReal: cannot set {name} (value reference {vr[name]}, {kind}) in state " \
               "initializationMode" in log.text()
    # start values (initial = "exact" or "approx" in FMI 2.0): states and (discrete) locals
    f.setInteger([vr["count"]], [3])
    f.setReal([vr["w"]], [0.6])
    f.exitInitializationMode()
    assert f.getInteger([vr["count"]]) == [3]
    for name, kind in [("x", "state"), ("w", "local variable"),
                       ("t_low", "discrete local variable")]:
        assert failing(f.setReal, [vr[name]], [0.5]) == ERROR
        assert f"fmi2SetReal: cannot set {name} (value reference {vr[name]}, {kind}) in state " \
               "stepComplete" in log.text()
    assert failing(f.setInteger, [vr["count"]], [4]) == ERROR
    assert "cannot set count (value reference 0, discrete local variable) in state stepComplete" \
        in log.text()
    f.setReal([vr["k"]], [1.5])  # a tunable parameter may be set here
    f.freeInstance()


def test_unsupported_functions(unzipped, vr):
    log = Log()
    f = started(unzipped, vr, log=log)
    assert failing(f.getDirectionalDerivative, [vr["y"]], [vr["u"]], [1.0]) == ERROR
    assert "not supported (providesDirectionalDerivative = false)" in log.text()
    # first-order input derivatives are taken (tests/test_extrapolation.py), not higher ones
    assert failing(f.setRealInputDerivatives, [vr["u"]], [2], [1.0]) == ERROR
    assert "derivative of order 2 of u refused" in log.text()
    # output derivatives come from directional derivatives, which this model.c has not
    assert failing(f.getRealOutputDerivatives, [vr["y"]], [1]) == ERROR
    assert "maxOutputDerivativeOrder = 0" in log.text()
    assert failing(f.setDebugLogging, True, ["logNothing"]) == ERROR
    assert "fmi2SetDebugLogging: unknown category logNothing" in log.text()
    f.setDebugLogging(True, ["logInfo"])
    f.doStep(0, 1.0)
    assert any(category == "logInfo" and "state event at t = 0.69314718" in message
               for _, category, message in log.messages)
    assert failing(f.setInteger, [vr["solver.method"]], [7]) == ERROR
    assert "fmi2SetInteger: solver.method = 7 is not one of 1" in log.text()
    f.doStep(1.0, 0.1)  # with the method it had
    f.freeInstance()


def test_errors_only_are_logged_by_default(unzipped, vr):
    log = Log()
    f = started(unzipped, vr, log=log)
    f.doStep(0, 2.0)
    assert log.messages == []
    f.freeInstance()


# ---- hostile input: what the FMU refuses, and what it still answers ----

def set_real_status(f, vrs, values):
    """The status of fmi2SetReal (fmpy's setReal raises above fmi2Warning, returns nothing)."""
    return f.fmi2SetReal(f.component, (ctypes.c_uint * len(vrs))(*vrs), len(vrs),
                         doubles(values))


# (fmi2SetupExperiment's arguments, the refusal that names them); fmi3EnterInitializationMode
# refuses the same (test_fmi3.py)
SETUP_REFUSALS = [
    (dict(startTime=math.nan), "startTime = nan is not finite"),
    (dict(startTime=math.inf), "startTime = inf is not finite"),
    (dict(startTime=-math.inf), "startTime = -inf is not finite"),
    (dict(startTime=1e17), "startTime = 1e+17 is beyond the times the FMU accepts, |t| <= 1e9 s"),
    (dict(startTime=0, stopTime=math.nan), "stopTime = nan is not finite"),
    (dict(startTime=0, stopTime=1e17), "stopTime = 1e+17 is beyond the times"),
    (dict(startTime=1, stopTime=0.5), "stopTime = 0.5 is before startTime = 1"),
    (dict(startTime=0, tolerance=math.nan), "tolerance = nan is not a relative tolerance"),
    (dict(startTime=0, tolerance=-1e-6), "tolerance = -1e-06 is not a relative tolerance")]


@pytest.mark.parametrize("arguments, named", SETUP_REFUSALS)
def test_setup_experiment_refuses_times_and_tolerances_it_cannot_simulate(unzipped, vr,
                                                                          arguments, named):
    log = Log()
    f = instance(unzipped, log=log)
    assert failing(f.setupExperiment, *[arguments.get(k) for k in ("tolerance", "startTime",
                                                                   "stopTime")]) == ERROR
    assert f"fmi2SetupExperiment: {named}" in log.text()
    f.setupExperiment(startTime=0)  # the refused call changed nothing
    f.enterInitializationMode()
    f.exitInitializationMode()
    f.doStep(0, 0.5)
    assert f.getReal([vr["x"]])[0] == pytest.approx(math.exp(-0.5), abs=1e-5)
    f.freeInstance()


def test_do_step_refuses_a_communication_point_that_is_not_finite_or_not_the_fmus_time(
        unzipped, vr):
    log = Log()
    f = instance(unzipped, log=log)
    f.setupExperiment(startTime=1e7)
    f.enterInitializationMode()
    f.exitInitializationMode()
    for point, named in [(math.nan, "currentCommunicationPoint = nan is not finite"),
                         (math.inf, "currentCommunicationPoint = inf is not finite"),
                         # 9 ms off at t = 1e7 s (the old test, 1e-9 |t|, took up to 10 ms)
                         (1e7 + 0.009, "currentCommunicationPoint = 10000000.009, but the FMU "
                                       "is at t = 10000000")]:
        assert failing(f.doStep, point, 0.01) == ERROR
        assert f"fmi2DoStep: {named}" in log.text()
    assert failing(f.doStep, 1e7, 2e9) == ERROR
    assert "fmi2DoStep: the end of the step = 2010000000 is beyond the times" in log.text()
    # a master's rounding is accepted: it counts steps, the FMU adds them
    t = 1e7
    for k in range(1, 11):
        f.doStep(t, 0.01)
        t = 1e7 + k * 0.01
    assert f.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(1e7 + 0.1, abs=1e-8)
    assert f.getReal([vr["x"]])[0] == pytest.approx(math.exp(-0.1), abs=1e-5)
    f.freeInstance()


def test_stepping_past_stop_time_is_an_error(unzipped, vr):
    log = Log()
    f = instance(unzipped, log=log)
    f.setupExperiment(startTime=0, stopTime=0.3)
    f.enterInitializationMode()
    f.exitInitializationMode()
    assert failing(f.doStep, 0, 1.0) == ERROR
    assert "fmi2DoStep: the step from t = 0 to 1 goes past stopTime = 0.2999" in log.text()
    t = 0.0
    for _ in range(3):  # to stopTime, which t += 0.1 passes by rounding: 0.30000000000000004
        f.doStep(t, 0.1)
        t += 0.1
    assert t > 0.3
    assert failing(f.doStep, t, 0.01) == ERROR
    assert f.getReal([vr["x"]])[0] == pytest.approx(math.exp(-0.3), abs=1e-6)
    f.freeInstance()


def test_non_finite_real_is_refused_naming_the_variable(unzipped, vr):
    log = Log()
    f = started(unzipped, vr, log=log)
    f.doStep(0, 0.1)
    for value in (math.nan, math.inf):
        assert failing(f.setReal, [vr["k"], vr["u"]], [2.0, value]) == ERROR
        assert f"fmi2SetReal: u = {value} is not finite (value reference 12, input)" in log.text()
    assert f.getReal([vr["k"], vr["u"]]) == [1.0, 0.0]  # nothing was set
    f.doStep(0.1, 0.1)
    x, y = f.getReal([vr["x"], vr["y"]])
    assert y == x == pytest.approx(math.exp(-0.2), abs=1e-5)
    f.freeInstance()


def test_out_of_range_value_warns_once_per_variable(unzipped, vr):
    log = Log()
    f = started(unzipped, vr, log=log)
    assert set_real_status(f, [vr["u"]], [20.0]) == WARNING
    assert log.messages == [(WARNING, "logStatusWarning",
                             "fmi2SetReal: u = 20 is outside its range [-10, 10] (min and max in "
                             "modelDescription.xml); the value is used, and further values of u "
                             "outside the range are not reported")]
    x, y = f.getReal([vr["x"], vr["y"]])
    assert y == x + 20  # used
    for value in (30.0, -11.0, 5.0):
        assert set_real_status(f, [vr["u"]], [value]) == OK
    assert len(log.messages) == 1
    assert set_real_status(f, [vr["k"]], [1e6]) == OK  # k has no range
    f.freeInstance()


@pytest.mark.parametrize("step, named", [(1e-20, "below the smallest step, 1e-12 s"),
                                         (-1e-3, "is negative"), (math.nan, "is not finite")])
def test_solver_step_below_its_minimum_is_refused(unzipped, vr, step, named):
    log = Log()
    f = started(unzipped, vr, method=4, step=1e-3, log=log)
    assert failing(f.setReal, [vr["solver.step"]], [step]) == ERROR
    assert f"fmi2SetReal: solver.step = {step:g} " in log.text() and named in log.text()
    assert failing(f.setInteger, [vr["solver.maxSteps"]], [0]) == ERROR
    assert "fmi2SetInteger: solver.maxSteps = 0 is not at least 1" in log.text()
    f.doStep(0, 0.01)  # with the step it had: 10 RK4 steps
    assert f.getReal([vr["x"]])[0] == pytest.approx(math.exp(-0.01), abs=1e-14)
    f.setReal([vr["solver.step"]], [1e-12])  # the smallest, and 0: one step per
    f.setReal([vr["solver.step"]], [0.0])    # communication step
    f.freeInstance()


@pytest.mark.parametrize("method, step, values", [
    (4, 1e-6, {}),            # 10^4 fixed steps in a 10 ms communication step
    (2, 0.0, {"k": 1e6})])    # explicit Bogacki-Shampine on a stiff mode: h < 2.5e-6 s
def test_more_steps_than_solver_max_steps_discard_the_step(unzipped, vr, method, step, values):
    log = Log()
    f = started(unzipped, vr, method=method, step=step, log=log, values=values)
    f.setInteger([vr["solver.maxSteps"]], [1000])
    assert failing(f.doStep, 0, 0.01) == DISCARD
    assert "solver.maxSteps = 1000" in log.text()
    assert log.messages[-1][:2] == (DISCARD, "logStatusDiscard")
    assert 0 <= f.getRealStatus(fmi2LastSuccessfulTime) < 0.01
    f.freeInstance()


def test_max_steps_bound_a_step_with_absurd_parameters_from_an_fmu_state(unzipped, vr):
    """k = 1e8 with the explicit adaptive method needs 4e5 steps per 10 ms: an FMU state that
    brings it into a sane instance ends the step after solver.maxSteps = 1e5 steps."""
    stiff = started(unzipped, vr, method=2, step=0.0, values={"k": 1e8})
    serialized = stiff.serializeFMUstate(stiff.getFMUstate())
    stiff.freeInstance()
    log = Log()
    f = started(unzipped, vr, log=log)
    f.setFMUstate(f.deSerializeFMUstate(serialized))
    assert f.getReal([vr["k"]]) == [1e8]
    assert failing(f.doStep, 0, 0.01) == DISCARD
    assert "more than solver.maxSteps = 100000 steps in this communication step" in log.text()
    f.freeInstance()


def test_getters_return_the_last_values_after_an_error(unzipped, vr):
    for cls in (FMU2Slave, FMU2Model):
        f = instance(unzipped, cls)
        f.setupExperiment(startTime=0)
        f.setReal([vr["b"], vr["k"]], [-2.0, 3.0])  # no root of w^2 + w = x - 2
        f.enterInitializationMode()
        assert failing(f.exitInitializationMode) == ERROR
        x, b, mk, w = f.getReal([vr["x"], vr["b"], vr["mk"], vr["w"]])
        assert (x, b, mk) == (1.0, -2.0, -3.0) and math.isfinite(w)  # w: Newton's start again
        assert f.getInteger([vr["count"]]) == [0] and f.getBoolean([vr["low"]]) == [False]
        if cls is FMU2Model:
            assert read(f.getContinuousStates, 3) == [1.0, 1.0, 0.0]
            assert read(f.getDerivatives, 3) == [-3.0, 0.0, -G]
        f.freeInstance()


# The header of a serialized state (fmi2_api.c, FmuState): magic, guid hash (unsigned int),
# size (size_t), time, tolerance, stopTime, h, w_h (double), type, fmiState, mode,
# needsEvaluation, stopTimeDefined, jacobianValid, jacobianAge, slowSteps, parametersChanged,
# statesChanged, terminateRequested, slowBackoff (int), hRestart (double); then the persistent
# block: r (23 doubles), pre_r, z (3), the Jacobian (3 x 3), before_r (23; no time events,
# samples or delays), the input ramp's base, slope and start time (1 input: 3), i (5 ints),
# pre_i, b (1), ...  Fields by name, or (offset, format).
HEADER = {"time": (16, "d"), "tolerance": (24, "d"), "h": (40, "d"), "w_h": (48, "d"),
          "fmi_state": (60, "i"), "mode": (64, "i"), "needs_evaluation": (68, "i"),
          "jacobian_valid": (76, "i"), "jacobian_age": (80, "i"), "slow_steps": (84, "i"),
          "parameters_changed": (88, "i"), "terminate_requested": (96, "i"),
          "slow_backoff": (100, "i"), "h_restart": (104, "d")}
REALS, INTEGERS = 112, 112 + 8 * (3 * 23 + 3 + 9 + 3)
RAMP = REALS + 8 * (3 * 23 + 3 + 9)   # input u's base, slope, start time
BOOLEANS = INTEGERS + 4 * 2 * 5
STEP_COMPLETE, INSTANTIATED = 1 << 4, 1 << 0
NO_INTEGRATION = {"h": 0.0, "w_h": 0.0, "jacobian_valid": 0, "jacobian_age": 0,
                  "slow_steps": 0, "slow_backoff": 0, "h_restart": 0.0}


def forged(serialized, changes):
    """A copy of the bytes with the fields {name or (offset, format): value} changed."""
    data = bytearray(serialized)
    for field, value in changes.items():
        offset, code = HEADER.get(field, field)
        struct.pack_into(code, data, offset, value)
    return bytes(data)


# (changes, the refusal that names them); the FMI 3.0 API refuses the same (test_fmi3.py)
FORGED_STATES = [
    ({"fmi_state": 0}, "fmiState = 0 is not a state of a Co-Simulation instance"),
    ({"fmi_state": 1 << 2}, "fmiState = 4 is not a state of a Co-Simulation instance"),
    ({"fmi_state": STEP_COMPLETE | 1 << 7}, "fmiState = 144 is not a state"),
    ({"fmi_state": INSTANTIATED}, "an instance in state instantiated has not integrated"),
    ({"fmi_state": INSTANTIATED, **NO_INTEGRATION},
     "an instance in state instantiated has never been evaluated"),
    ({"mode": 5}, "mode, needsEvaluation, stopTimeDefined, jacobianValid, parametersChanged, "
                  "statesChanged = 5, "),
    ({"time": math.nan}, "time = nan is not finite"),
    ({"time": 1e17}, "time = 1e+17 is beyond the times the FMU accepts"),
    ({"tolerance": -1.0}, "tolerance = -1 is not in (0, 1)"),
    ({"h": math.inf}, "the integrator's steps h = inf"),
    ({"h_restart": -1.0}, "the integrator's steps h = "),
    ({"slow_backoff": 6}, "the integrator's steps h = "),
    ({"terminate_requested": 1}, "terminateRequested = 1 is not 0 or the number of one of the "
                                 "model's 0 terminate() messages"),
    ({(REALS + 8 * 6, "d"): math.nan}, "k = nan is not finite (parameter)"),
    ({(REALS + 8 * 0, "d"): math.inf}, "x = inf is not finite (state)"),
    ({(REALS + 8 * 21, "d"): 1e-20}, "solver.step = 1e-20 is below the smallest step"),
    ({(INTEGERS + 4 * 4, "i"): 0}, "solver.maxSteps = 0 is not at least 1"),
    ({(INTEGERS + 4 * 3, "i"): 9}, "solver.method = 9 is not one of 1"),
    ({(BOOLEANS, "i"): 2}, "a Boolean, relation or when-condition is neither 0 nor 1"),
    ({(RAMP + 8, "d"): math.nan}, "input u ramps from 0 at t = 0 with slope nan"),
    ({(RAMP, "d"): 1.0}, "input u ramps from 1 at t = 0 with slope 0"),
    ({(RAMP + 8, "d"): 1.0, (RAMP + 16, "d"): 0.5},
     "input u ramps from 0 at t = 0.5 with slope 1, which fmi2SetRealInputDerivatives cannot")]


@pytest.mark.parametrize("changes, named", FORGED_STATES)
def test_forged_fmu_state_is_refused(unzipped, vr, changes, named):
    log = Log()
    f = started(unzipped, vr, method=1, step=0.0, log=log)
    f.doStep(0, 0.3)
    previous = f.getFMUstate()  # handed back for reuse below: must stay as it is
    serialized = f.serializeFMUstate(previous)
    # the layout this test forges, checked on the fields as the instance has them
    assert struct.unpack_from("d", serialized, 16)[0] == 0.3
    assert struct.unpack_from("i", serialized, 60)[0] == STEP_COMPLETE
    assert struct.unpack_from("d", serialized, REALS + 8 * vr["k"])[0] == 1.0
    assert struct.unpack_from("i", serialized, INTEGERS + 4 * vr["solver.maxSteps"])[0] == 100000
    with pytest.raises(FMICallException) as info:
        f.deSerializeFMUstate(forged(serialized, changes), previous)
    assert info.value.status == ERROR
    assert f"fmi2DeSerializeFMUstate: the FMU state is refused, {named}" in log.text()
    assert f.serializeFMUstate(previous) == serialized
    # the instance is as it was: no initialisation again, stepping on, a reset still possible
    assert failing(f.enterInitializationMode) == ERROR
    f.doStep(0.3, 0.1)
    assert f.getReal([vr["x"]])[0] == pytest.approx(math.exp(-0.4), abs=1e-4)
    f.reset()
    f.freeFMUstate(previous)
    f.freeInstance()


def test_a_consistent_instantiated_state_is_an_instance_before_initialisation(unzipped, vr):
    """What a forger can still do: a state whose every field is that of an instance after
    fmi2Reset (with the variables of a later time as its start values) is such a state, and
    leads into initialisation like one."""
    f = started(unzipped, vr, method=1, step=0.0)
    f.doStep(0, 0.3)
    x = f.getReal([vr["x"]])[0]
    before = forged(f.serializeFMUstate(f.getFMUstate()),
                    {"fmi_state": INSTANTIATED, "time": 0.0, "mode": 0, "needs_evaluation": 1,
                     "parameters_changed": 1, **NO_INTEGRATION})
    f.setFMUstate(f.deSerializeFMUstate(before))
    f.enterInitializationMode()
    f.exitInitializationMode()
    f.doStep(0, 0.1)
    assert f.getReal([vr["x"]])[0] == pytest.approx(x * math.exp(-0.1), abs=1e-5)
    f.freeInstance()


def states_in_every_state_machine_state(unzipped, vr, cls):
    """[(state name, serialized FMU state)] of one instance of cls in each of its states."""
    f = instance(unzipped, cls)
    saved = []

    def save(name):
        saved.append((name, f.serializeFMUstate(f.getFMUstate())))
    f.setupExperiment(startTime=0, stopTime=2)
    save("instantiated")
    f.enterInitializationMode()
    save("initializationMode")
    f.exitInitializationMode()
    if cls is FMU2Slave:
        f.doStep(0, 0.5)
        save("stepComplete")
        f.setReal([vr["xmin"]], [0.5])  # s = sqrt(x - 0.5) is NaN from t = ln 2
        assert failing(f.doStep, 0.5, 0.5) == DISCARD
        save("stepFailed")
    else:
        save("eventMode")
        f.enterContinuousTimeMode()
        f.setTime(0.1)
        f.setContinuousStates(doubles([0.9, 0.95, -1.0]), 3)
        save("continuousTimeMode")
    f.terminate()
    save("terminated")
    f.reset()
    f.setupExperiment(startTime=0)
    f.setReal([vr["b"]], [-2.0])
    f.enterInitializationMode()
    assert failing(f.exitInitializationMode) == ERROR
    save("error")
    f.freeInstance()
    return saved


@pytest.mark.parametrize("cls", [FMU2Slave, FMU2Model])
def test_fmu_states_saved_in_every_state_are_accepted(unzipped, vr, cls):
    saved = states_in_every_state_machine_state(unzipped, vr, cls)
    assert len(saved) == 6
    f = instance(unzipped, cls)
    for name, serialized in saved:
        state = f.deSerializeFMUstate(serialized)
        f.setFMUstate(state)
        assert f.serializeFMUstate(state) == serialized, name
        f.freeFMUstate(state)
    f.freeInstance()


# ---- memory ----

@pytest.mark.slow
def test_valgrind(unzipped, tmp_path):
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind is not installed")
    binary = tmp_path / f"{IDENTIFIER}.so"
    compile_runtime(FIXTURE / "model.c", binary, ["-g"])
    driver = tmp_path / "driver"
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-g", "-I", str(RUNTIME / "fmi2"),
                    str(FIXTURE / "driver.c"), "-o", str(driver), "-ldl", "-lm"], check=True)
    result = subprocess.run(["valgrind", "-q", "--leak-check=full", "--errors-for-leak-kinds=all",
                             "--error-exitcode=1", str(driver), str(binary), GUID],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
