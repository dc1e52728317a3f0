"""Inputs that are not steps: the FMUs' first-order input derivatives
(fmi2SetRealInputDerivatives, canInterpolateInputs) and output derivatives
(fmi2GetRealOutputDerivatives, fmi3GetOutputDerivatives, maxOutputDerivativeOrder = 1), checked
against closed forms on tests/models/ExtrapolationTests.mo, and the master's linear
extrapolation of the connections from them (cosim/algorithm.py, cosim/loop.c)."""
import dataclasses
import logging
import math
import os
import shutil
import subprocess
import zipfile

import numpy as np
import pytest
from conftest import FMU_DIR, ROOT, fmi3_twin
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from test_compiled_loop import RAMPS, assert_same_bits, run
from test_runtime import Log

from cosim import compiled
from cosim import scenario as scenarios
from cosim.algorithm import CoSimulation
from cosim.simulation import simulate
from cosim.system import MasterError, System, load_systems

RAMP = "ExtrapolationTests.Ramp"
METHODS = [1, 2, 3, 4, 5]   # solver.method: every Co-Simulation integrator of the runtime


@pytest.fixture(scope="module")
def ramp(corpus_fmu, tmp_path_factory):
    """(unzipped directory, model description, value references by name) of the Ramp FMU."""
    fmu = corpus_fmu(RAMP)
    directory = extract(fmu, str(tmp_path_factory.mktemp("ramp")))
    md = read_model_description(fmu)
    yield directory, md, {v.name: v.valueReference for v in md.modelVariables}
    shutil.rmtree(directory, ignore_errors=True)


def slave(ramp, method, log=None):
    """A started Co-Simulation instance of the Ramp FMU at t = 0 with solver.method."""
    directory, md, vr = ramp
    f = FMU2Slave(guid=md.guid, unzipDirectory=directory,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ramp")
    f.log = log or Log()  # the FMU keeps a pointer to the callbacks: keep them alive
    f.instantiate(callbacks=f.log.callbacks)
    f.setupExperiment(tolerance=1e-10, startTime=0.0)
    f.setInteger([vr["solver.method"]], [method])
    f.enterInitializationMode()
    f.exitInitializationMode()
    return f


def test_model_description_declares_the_derivatives(corpus_fmu):
    md = read_model_description(corpus_fmu(RAMP))
    assert md.coSimulation.canInterpolateInputs
    assert md.coSimulation.maxOutputDerivativeOrder == 1
    with zipfile.ZipFile(fmi3_twin(corpus_fmu(RAMP))) as z:
        xml = z.read("modelDescription.xml").decode()
    assert 'maxOutputDerivativeOrder="1"' in xml


@pytest.mark.parametrize("method", METHODS)
def test_a_ramped_input_integrates_exactly(ramp, method):
    """x' = u with u = u0 + du (t - t0): x = x0 + u0 h + du h^2 / 2 at t0 + h, which every
    method of order >= 2 integrates exactly (to rounding); over a second step without a new
    value the ramp goes on, and fmi2SetReal ends it (the input is held again)."""
    _, _, vr = ramp
    f = slave(ramp, method)
    u0, du, h = 0.7, -1.3, 0.25
    # the explicit methods to rounding; the Rosenbrock methods (1, 5) take df/dt = du as a
    # forward difference over sqrt(eps) max(1, |t|), wrong by about sqrt(eps) |u| (the
    # rounding of f over that interval), which moves x by up to h^2 times that
    tol = h * h * math.sqrt(2.2e-16) * 2 if method in (1, 5) else 1e-14
    f.setReal([vr["u"]], [u0])
    f.setRealInputDerivatives([vr["u"]], [1], [du])
    f.doStep(0.0, h)
    x, u = f.getReal([vr["x"], vr["u"]])
    assert abs(x - (1 + u0 * h + du * h * h / 2)) < tol
    assert abs(u - (u0 + du * h)) < 1e-15
    f.doStep(h, h)
    x, u = f.getReal([vr["x"], vr["u"]])
    assert abs(x - (1 + u0 * 2 * h + du * (2 * h) ** 2 / 2)) < 2 * tol
    assert abs(u - (u0 + du * 2 * h)) < 1e-15
    # a new value, no slope: held from here
    x1, u1 = x, 0.4
    f.setReal([vr["u"]], [u1])
    f.doStep(2 * h, h)
    assert abs(f.getReal([vr["x"]])[0] - (x1 + u1 * h)) < 1e-14
    # a slope set again starts from the value the input has now
    f.setRealInputDerivatives([vr["u"]], [1], [2.0])
    f.doStep(3 * h, h)
    assert abs(f.getReal([vr["x"]])[0] - (x1 + u1 * h + u1 * h + 2.0 * h * h / 2)) < 1e-14 + tol
    f.terminate()
    f.freeInstance()


def closed_form_derivatives(t, x, u, du):
    """d/dt of y = u + x^2 + sin t and of z (z + z^3 = x) and x, with x' = u."""
    z = f_z(x)
    return [du + 2 * x * u + math.cos(t), u / (1 + 3 * z * z), u]


def f_z(x):
    """The real root of z + z^3 = x (Newton from x)."""
    z = x
    for _ in range(60):
        z -= (z + z ** 3 - x) / (1 + 3 * z * z)
    return z


@pytest.mark.parametrize("du", [0.0, -1.3])
def test_output_derivatives_match_the_closed_form(ramp, du):
    """fmi2GetRealOutputDerivatives: the time derivative of each output at the step's end,
    through the states (x' = u), the ramping input and the explicit time, and through a
    nonlinear block (z + z^3 = x): exact to rounding."""
    _, _, vr = ramp
    f = slave(ramp, 1)
    outputs = [vr["y"], vr["z"], vr["x"]]
    f.setReal([vr["u"]], [0.7])
    if du:
        f.setRealInputDerivatives([vr["u"]], [1], [du])
    t = 0.0
    for _ in range(3):
        f.doStep(t, 0.3)
        t += 0.3
        x, u = f.getReal([vr["x"], vr["u"]])
        got = f.getRealOutputDerivatives(outputs, [1, 1, 1])
        want = closed_form_derivatives(t, x, u, du)
        for g, w in zip(got, want):
            assert abs(g - w) < 1e-13 * max(1, abs(w))
    f.terminate()
    f.freeInstance()


def test_output_derivatives_match_a_finite_difference_along_a_run(ramp):
    """Along a run whose input is continuous and piecewise linear, its slope renewed at every
    step (that of sin 3t there, from the value the input has reached), the derivatives of the
    outputs that do not feed the input through (z, x) at each communication point against the
    central difference of the outputs (error h^2/6 times the third derivative, and the slope's
    change: O(h^2), about 1e-6 at h = 1e-3), independent of the symbolic derivatives."""
    _, _, vr = ramp
    f = slave(ramp, 2)
    h, n = 1e-3, 400
    outputs = [vr["z"], vr["x"]]
    values, slopes = [], []
    for k in range(n):
        t = k * h
        if k:
            values.append(f.getReal(outputs))
            slopes.append(f.getRealOutputDerivatives(outputs, [1, 1]))
        f.setRealInputDerivatives([vr["u"]], [1], [3 * math.cos(3 * t)])
        f.doStep(t, h)
    worst = 0.0
    for k in range(1, len(values) - 1):
        for j in range(2):
            central = (values[k + 1][j] - values[k - 1][j]) / (2 * h)
            worst = max(worst, abs(central - slopes[k][j]))
    assert worst < 1e-5, worst
    f.terminate()
    f.freeInstance()


def test_higher_orders_are_refused_naming_the_variable(ramp):
    """Order 2 (or 0) asked of either function: fmi2Error, the variable and the order logged."""
    _, _, vr = ramp
    log = Log()
    f = slave(ramp, 1, log=log)
    f.doStep(0.0, 0.1)
    with pytest.raises(FMICallException):
        f.getRealOutputDerivatives([vr["y"]], [2])
    assert "derivative of order 2 of y refused: maxOutputDerivativeOrder = 1" in log.text()
    with pytest.raises(FMICallException):
        f.setRealInputDerivatives([vr["u"]], [2], [1.0])
    assert "derivative of order 2 of u refused" in log.text()
    with pytest.raises(FMICallException):
        f.getRealOutputDerivatives([vr["u"]], [1])
    assert "value reference 0 (u) is not a Real output" in log.text()
    with pytest.raises(FMICallException):
        f.setRealInputDerivatives([vr["x"]], [1], [1.0])
    assert "is not a Real input" in log.text()
    f.freeInstance()


def test_a_ramp_is_part_of_the_fmu_state(ramp):
    """An FMU state taken while an input ramps restores the ramp: the step after it is the
    same to the bit."""
    _, _, vr = ramp
    f = slave(ramp, 1)
    f.setReal([vr["u"]], [0.7])
    f.setRealInputDerivatives([vr["u"]], [1], [-1.3])
    f.doStep(0.0, 0.2)
    state = f.getFMUstate()
    f.doStep(0.2, 0.2)
    first = f.getReal([vr["x"], vr["y"], vr["u"]])
    f.setReal([vr["u"]], [5.0])    # ends the ramp ...
    f.setFMUstate(state)           # ... which the state brings back
    f.doStep(0.2, 0.2)
    assert f.getReal([vr["x"], vr["y"], vr["u"]]) == first
    f.freeFMUstate(state)
    f.freeInstance()


def test_fmi3_output_derivatives(corpus_fmu, tmp_path):
    """fmi3GetOutputDerivatives: FMI 2.0's with the FMI 3.0 value references (FMI 3.0 has no
    input derivatives: the input is held, du = 0)."""
    fmu = fmi3_twin(corpus_fmu(RAMP))
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    f = FMU3Slave(guid=md.guid, unzipDirectory=extract(fmu, str(tmp_path)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ramp3")
    f.instantiate()
    f.enterInitializationMode(tolerance=1e-10, startTime=0.0)
    f.exitInitializationMode()
    f.setFloat64([vr["u"]], [0.7])
    f.doStep(0.0, 0.3)
    x, u = f.getFloat64([vr["x"], vr["u"]])
    got = f.getOutputDerivatives([vr["y"], vr["z"]], [1, 1])
    want = closed_form_derivatives(0.3, x, u, 0.0)[:2]
    for g, w in zip(got, want):
        assert abs(g - w) < 1e-13 * max(1, abs(w))
    with pytest.raises(Exception, match="fmi3GetOutputDerivatives failed"):
        f.getOutputDerivatives([vr["y"]], [2])
    f.terminate()
    f.freeInstance()


# ---- the master's linear extrapolation -------------------------------------------------------

needs_loop = pytest.mark.skipif(compiled.library()[0] is None, reason=f"{compiled.library()[1]}")
# y = t^2 of the clock feeds the ramp's input (der(x) = u, x(0) = 1), through gain g, offset c
CLOCKED = System(name="clocked", description="a known output derivative into an integrator",
                 instances=[("src", "Clock"), ("dst", "Ramp")], connections=[("src.y", "dst.u")],
                 signals={"x": "dst.x", "y": "src.y"})
GAIN, OFFSET = 2.5, 0.75


@pytest.fixture(scope="module")
def clocked_fmus(corpus_fmu, tmp_path_factory):
    """A directory with Clock.fmu, Ramp.fmu, NotInTime.fmu and Clock3.fmu (the clock in FMI
    3.0)."""
    directory = tmp_path_factory.mktemp("clocked")
    for name in ("Clock", "Ramp", "NotInTime"):
        shutil.copy(corpus_fmu(f"ExtrapolationTests.{name}"), directory / f"{name}.fmu")
    shutil.copy(fmi3_twin(corpus_fmu("ExtrapolationTests.Clock")), directory / "Clock3.fmu")
    return str(directory)


def with_conversion(monkeypatch):
    """CoSimulation whose one connection converts dst.u = GAIN * src.y + OFFSET."""
    wire = CoSimulation._wire

    def wire_with_conversion(self):
        wire(self)
        self.wiring.copies[0] = self.wiring.copies[0][:4] + (GAIN, OFFSET)
        if self.extrapolation == "linear":   # the plan was made from the wiring before
            self.slopes = self._plan_extrapolation()
    monkeypatch.setattr(CoSimulation, "_wire", wire_with_conversion)


def clocked_run(fmu_dir, loop, order, extrapolation, system=CLOCKED, duration=1.0, h=0.01):
    cosim = CoSimulation(system, fmu_dir=fmu_dir, step=h, order=order, loop=loop,
                         extrapolation=extrapolation, parameters={"dst.solver.method": 3})
    result = cosim.run(scenarios.parse({"duration": duration, "throttle": {
        "time": [0.0], "percent": [0.0]}}, "<test>", "test"))
    assert cosim.timing["loop"] == loop
    return result


def expected_x(order, extrapolation, n, h):
    """dst.x after n steps, in closed form: the input over [t, t + h] is held at g y + c
    (none), ramps from g y(t) + c with slope g y'(t) (linear, Jacobi: the clock steps after),
    or ramps to g y(t + h) + c with slope g y'(t + h) (linear, Gauss-Seidel: it stepped
    before); integrated exactly by the fixed-step Bogacki-Shampine method."""
    x = 1.0
    for k in range(n):
        t = k * h
        if extrapolation == "none":
            seen = t if order == "jacobi" else t + h
            x += (GAIN * seen * seen + OFFSET) * h
        elif order == "jacobi":
            x += (GAIN * t * t + OFFSET) * h + GAIN * 2 * t * h * h / 2
        else:
            end = t + h
            x += (GAIN * end * end + OFFSET - h * GAIN * 2 * end) * h + GAIN * 2 * end * h * h / 2
    return x


@needs_loop
@pytest.mark.parametrize("source", ["Clock", "Clock3"])
@pytest.mark.parametrize("order", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("extrapolation", ["none", "linear"])
def test_extrapolated_connections_in_closed_form(clocked_fmus, monkeypatch, order,
                                                 extrapolation, source):
    """The integrator's state after each macro step against the closed form of what each
    extrapolation feeds it (the slope scaled by the conversion's gain, not shifted by its
    offset), in both loops, which agree to the bit; the source in FMI 2.0 and in FMI 3.0
    (its fmi3GetOutputDerivatives through cosim/fmi3.py's shim)."""
    with_conversion(monkeypatch)
    system = dataclasses.replace(CLOCKED, instances=[("src", source), ("dst", "Ramp")])
    python, compiled_ = (clocked_run(clocked_fmus, loop, order, extrapolation, system)
                         for loop in ("python", "compiled"))
    assert_same_bits(compiled_, python)
    h = 0.01
    for n in (1, 2, 50, 100):
        assert abs(python["x"][n] - expected_x(order, extrapolation, n, h)) < 1e-12


@pytest.mark.slow
def test_a_source_without_output_derivatives_is_held_with_a_note(clocked_fmus, caplog):
    """A source with maxOutputDerivativeOrder 0 (NotInTime: no time derivative): the
    connection is held, said once, and the run is the one without extrapolation, to the bit."""
    system = dataclasses.replace(CLOCKED, name="untimed",
                                 instances=[("src", "NotInTime"), ("dst", "Ramp")])
    with caplog.at_level(logging.WARNING, logger="cosim.algorithm"):
        linear = clocked_run(clocked_fmus, "python", "gauss-seidel", "linear", system)
        clocked_run(clocked_fmus, "python", "gauss-seidel", "linear", system)
    notes = [r.message for r in caplog.records if "linear extrapolation" in r.message]
    assert notes == ["note: linear extrapolation: src.y -> dst.u is held (src gives no output "
                     "derivatives)"]
    assert_same_bits(linear, clocked_run(clocked_fmus, "python", "gauss-seidel", "none", system))


def test_an_unknown_extrapolation_is_refused():
    with pytest.raises(MasterError, match="unknown extrapolation 'cubic' \\(choose from none, linear\\)"):
        CoSimulation(CLOCKED, extrapolation="cubic")


@pytest.mark.slow
@needs_loop
@pytest.mark.parametrize("order", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("system", ["at", "cvt"])
def test_both_loops_agree_to_the_bit_with_linear_extrapolation(system, order):
    """The project's systems on the closed-loop ramps of tests/test_compiled_loop.py (PID with
    its derivative, brake, grade, surface), linear extrapolation in both loops."""
    system = load_systems()[system]
    python, compiled_ = (run(system, RAMPS, loop, order=order, extrapolation="linear")
                         for loop in ("python", "compiled"))
    assert_same_bits(compiled_, python)
    held = run(system, RAMPS, "compiled", order=order)
    assert not np.array_equal(held["v"], python["v"])   # the extrapolation did something


FULL_THROTTLE_5S = scenarios.parse({"duration": 5.0, "throttle": {"time": [0.0], "percent": [100.0]}},
                                   "<test>", "launch")


@pytest.mark.slow
@pytest.mark.parametrize("system", ["at", "cvt"])
def test_linear_extrapolation_cuts_the_couplings_energy_error(system):
    """The energy a bond creates or destroys, measured exactly by the two FMUs' own integrals
    of their shaft power (the engine's turbine work against the transmission's input work,
    cosim/energy.py), with the inputs held and ramped: ramped, at most a third of held at
    10 ms (the extrapolation issue's target).  And the bond check, which integrates the ramps
    the master recorded (der(...) columns), passes."""
    residuals = {}
    for extrapolation in ("none", "linear"):
        run_ = simulate(system, FULL_THROTTLE_5S, step=0.01, extrapolation=extrapolation)
        s = run_.signals
        residuals[extrapolation] = abs(
            (s["energy.engine.turbine"][-1] - s["energy.engine.turbine"][0])
            - (s["energy.gearbox.transmission_in"][-1]
               - s["energy.gearbox.transmission_in"][0]))
        assert run_.checks["passed"], run_.checks["failures"]
        assert ("der(engine.tau_turbine)" in s) == (extrapolation == "linear")
    assert residuals["linear"] <= residuals["none"] / 3, residuals


def test_a_model_not_differentiable_in_time_keeps_its_directional_derivatives(corpus_fmu,
                                                                              tmp_path):
    """Where the time's derivative cannot be formed (a function with a call statement of
    time), the FMU still has directional derivatives (in the states and inputs) but no output
    derivatives: maxOutputDerivativeOrder 0, and the call refused saying why."""
    fmu = corpus_fmu("ExtrapolationTests.NotInTime")
    md = read_model_description(fmu)
    assert md.coSimulation.providesDirectionalDerivative
    assert md.coSimulation.maxOutputDerivativeOrder == 0
    vr = {v.name: v.valueReference for v in md.modelVariables}
    log = Log()
    f = slave((extract(fmu, str(tmp_path)), md, vr), 1, log=log)
    f.doStep(0.0, 0.1)
    assert f.getDirectionalDerivative([vr["y"]], [vr["x"]], [1.0]) == [1.0]
    with pytest.raises(FMICallException):
        f.getRealOutputDerivatives([vr["y"]], [1])
    assert ("not supported (maxOutputDerivativeOrder = 0): the exporter cannot differentiate the "
            "model with respect to the time: the function half cannot be differentiated") in log.text()
    f.freeInstance()


def test_the_command_line_takes_the_extrapolation(capsys):
    """run.py (and hmmwv run, which is it) passes --extrapolation on, none by default, and
    refuses another value naming the choices."""
    from cosim.run import parse_arguments
    assert parse_arguments(["--transmission", "cvt"]).extrapolation == "none"
    assert parse_arguments(["--transmission", "cvt", "--extrapolation", "linear"]).extrapolation == "linear"
    with pytest.raises(SystemExit) as exit_:
        parse_arguments(["--transmission", "cvt", "--extrapolation", "cubic"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "--extrapolation: invalid choice: 'cubic'" in err and "linear" in err


# A C driver for valgrind: one Co-Simulation instance whose Real inputs ramp (slopes set every
# step), its output derivatives got after every step, an FMU state taken, restored and freed.
VALGRIND_DRIVER = r"""
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi2Functions.h"
static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c,
                   fmi2String m, ...) { (void)e; (void)n; (void)s; (void)c; (void)m; }
#define LOAD(name) fmi2##name##TYPE *name = (fmi2##name##TYPE *)dlsym(lib, "fmi2" #name); \
    if (!name) return 3;
int main(int argc, char **argv) {  /* library guid n_in in_vrs... n_out out_vrs... */
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) return 2;
    LOAD(Instantiate) LOAD(FreeInstance) LOAD(SetupExperiment) LOAD(EnterInitializationMode)
    LOAD(ExitInitializationMode) LOAD(SetReal) LOAD(SetRealInputDerivatives)
    LOAD(GetRealOutputDerivatives) LOAD(DoStep) LOAD(Terminate) LOAD(GetFMUstate)
    LOAD(SetFMUstate) LOAD(FreeFMUstate)
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    size_t n_in = (size_t)atol(argv[3]), n_out = (size_t)atol(argv[4 + n_in]);
    fmi2ValueReference in[64], out[64];
    fmi2Integer order[64];
    fmi2Real values[64], slopes[64];
    for (size_t k = 0; k < n_in; k++) in[k] = (fmi2ValueReference)atol(argv[4 + k]);
    for (size_t k = 0; k < n_out; k++) out[k] = (fmi2ValueReference)atol(argv[5 + n_in + k]);
    for (size_t k = 0; k < 64; k++) order[k] = 1;
    fmi2Component c = Instantiate("v", fmi2CoSimulation, argv[2], "", &callbacks, fmi2False,
                                  fmi2False);
    if (!c || SetupExperiment(c, fmi2False, 0, 0, fmi2False, 0) > fmi2Warning ||
        EnterInitializationMode(c) > fmi2Warning || ExitInitializationMode(c) > fmi2Warning)
        return 4;
    fmi2FMUstate state = NULL;
    for (int step = 0; step < 200; step++) {
        for (size_t k = 0; k < n_in; k++) { values[k] = 0.3 + 0.001 * step; slopes[k] = 0.1; }
        if (SetReal(c, in, n_in, values) > fmi2Warning ||
            SetRealInputDerivatives(c, in, n_in, order, slopes) > fmi2Warning ||
            DoStep(c, 0.01 * step, 0.01, fmi2True) > fmi2Warning ||
            GetRealOutputDerivatives(c, out, n_out, order, values) > fmi2Warning)
            return 5;
        if (step == 100 && GetFMUstate(c, &state) > fmi2Warning) return 6;
    }
    if (SetFMUstate(c, state) > fmi2Warning || FreeFMUstate(c, &state) > fmi2Warning) return 7;
    Terminate(c);
    FreeInstance(c);
    dlclose(lib);
    return 0;
}
"""


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
@pytest.mark.parametrize("stem", ["CVT", "EngineTC"])
def test_the_derivative_calls_are_clean_under_valgrind(stem, tmp_path):
    """The project FMUs with ramped inputs and output derivatives every step, and an FMU
    state over the ramps: no memory errors, no leaks."""
    fmu = os.path.join(FMU_DIR, stem + ".fmu")
    if not os.path.exists(fmu):
        pytest.skip("run `make fmus` first")
    md = read_model_description(fmu)
    directory = extract(fmu, str(tmp_path / "fmu"))
    source, driver = tmp_path / "driver.c", tmp_path / "driver"
    source.write_text(VALGRIND_DRIVER)
    subprocess.run(["cc", "-g", "-std=c99", "-I", os.path.join(ROOT, "fmus", "runtime", "fmi2"),
                    "-o", str(driver), str(source), "-ldl"], check=True)
    inputs = [v.valueReference for v in md.modelVariables
              if v.causality == "input" and v.type == "Real"]
    outputs = [v.valueReference for v in md.modelVariables
               if v.causality == "output" and v.type == "Real" and v.variability == "continuous"]
    library = os.path.join(directory, "binaries", "linux64", md.coSimulation.modelIdentifier + ".so")
    result = subprocess.run(
        ["valgrind", "-q", "--leak-check=full", "--errors-for-leak-kinds=definite,indirect",
         "--error-exitcode=1", str(driver), library, md.guid, str(len(inputs)),
         *map(str, inputs), str(len(outputs)), *map(str, outputs)],
        capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, (result.returncode, result.stderr)
