"""The exporter against closed-form solutions, in Co-Simulation (every integrator) and in
Model Exchange (fmpy's CVode), and against rumoca's own simulator."""
import ctypes
import math
import os
import re

import numpy as np
import pytest
from conftest import TEST_MODELS, simulate_logged
from fmpy import simulate_fmu

from fmus.build import translate

CS_SOLVERS = {1: "Rosenbrock 2(3)", 2: "Bogacki-Shampine 3(2)", 3: "fixed Bogacki-Shampine",
              4: "fixed RK4"}


def simulate(fmu, interface, stop, *, step=0.01, solver=None, start_values=None, **kwargs):
    """Result of fmpy's simulate_fmu in CS (with our integrator `solver`) or ME (CVode)."""
    values = dict(start_values or {})
    if interface == "CS" and solver is not None:
        values["solver.method"] = solver
    return simulate_fmu(fmu, fmi_type="CoSimulation" if interface == "CS" else "ModelExchange",
                        stop_time=stop, output_interval=step, start_values=values,
                        relative_tolerance=1e-8, **kwargs)


# (interface, solver) pairs every closed-form test runs under
RUNS = [("CS", s) for s in CS_SOLVERS] + [("ME", None)]
RUN_IDS = [f"CS-{CS_SOLVERS[s]}" for s in CS_SOLVERS] + ["ME-CVode"]


@pytest.mark.parametrize("interface,solver", RUNS, ids=RUN_IDS)
def test_exponential_decay(test_fmu, interface, solver):
    r = simulate(test_fmu("Decay"), interface, 2.0, solver=solver, output=["x", "y", "twice_k"])
    exact = 3.0 * np.exp(-2.0 * r["time"])
    # Fixed-step BS3 at h = 0.01 has a global error ~ (k h)^3 x0 / 24 per unit time: < 1e-5.
    assert np.max(np.abs(r["x"] - exact)) < 1e-5
    assert np.array_equal(r["y"], r["x"])
    assert np.all(r["twice_k"] == 4.0)


@pytest.mark.parametrize("interface,solver", RUNS, ids=RUN_IDS)
def test_quadratures_of_a_stiff_decay(test_fmu, interface, solver):
    """States no derivative depends on (integrals, like a fuel mass or an energy flow) next to a
    stiff one: X = (1 - exp(-k t))/k and E = (1 - exp(-2 k t))/(2 k) with k = 50 1/s."""
    fmu = test_fmu("Quadrature")
    step = 0.001 if solver in (3, 4) else 0.1   # the explicit fixed steps need k h < 2.5
    r = simulate(fmu, interface, 1.0, step=step, solver=solver, output=["x", "X", "E"])
    t, k = r["time"], 50.0
    assert np.max(np.abs(r["x"] - np.exp(-k * t))) < 1e-5
    assert np.max(np.abs(r["X"] - (1 - np.exp(-k * t)) / k)) < 1e-6
    assert np.max(np.abs(r["E"] - (1 - np.exp(-2 * k * t)) / (2 * k))) < 1e-6


def test_quadratures_solved_by_substitution_match_the_dense_solve(test_fmu):
    """Rosenbrock23 solves for states with a zero Jacobian column (Quadrature) by substitution
    after the LU solve of the others; the same model with those columns structurally present
    (QuadratureDense) takes the dense solve: the two agree to rounding."""
    runs = [simulate(test_fmu(name), "CS", 1.0, step=0.1, solver=1, output=["x", "X", "E"])
            for name in ("Quadrature", "QuadratureDense")]
    for name in ("x", "X", "E"):
        assert np.max(np.abs(runs[0][name] - runs[1][name])) < 1e-12, name


@pytest.mark.parametrize("rtol", [1e-3, 1e-4])
def test_rosenbrock_takes_df_dt_of_each_step(test_fmu, rtol):
    """x' = -lambda (x - sin 2t) + 2 cos 2t with lambda = 1e4: x = sin 2t.  At 10 ms
    communication steps that limit Rosenbrock23's steps, its Jacobian is kept, but its df/dt
    (about 2 lambda cos 2t) must be that of each step: with the one of the Jacobian's time the
    first stage takes the slope of the past, and only rejected steps hold the error at the
    tolerance (6.5e-4 at rtol = 1e-3).  With it the error is the formula's at h = 0.01 (3e-5,
    as for lambda = 100), and no step is rejected."""
    r, log = simulate_logged(test_fmu("ForcedStiff"), fmi_type="CoSimulation", stop_time=5.0,
                             output_interval=0.01, relative_tolerance=rtol, output=["x"],
                             start_values={"solver.method": 1}, debug_logging=True)
    assert np.max(np.abs(r["x"] - np.sin(2 * r["time"]))) < 1e-4
    assert "at t = 5: 500 steps, 0 rejected" in log.splitlines()[-1]


@pytest.mark.parametrize("rtol", [1e-3, 1e-6])
def test_a_stiff_state_follows_its_target_alike_on_any_time_scale(test_fmu, rtol):
    """ForcedStiff over 10 s (lambda = 1e4 /s, w = 2 rad/s) and the same 1e9 times faster
    (10 ns: the MSL's nanosecond circuits): the steps (within 10 %) and the error against
    sin(w t) are those of the same problem.  Rosenbrock23's df/dt is the exporter's symbolic
    one; differenced over sqrt(eps) of 1 s (15 ns, more than the run) the fast run took 30
    times the steps, nearly all rejected with a Jacobian each (192 719 at 1e-6), and the MSL's
    DifferenceAmplifier stopped at 1.2 ns with steps of 5e-14 s."""
    runs = {}
    for scale in (1.0, 1e-9):
        r, log = simulate_logged(test_fmu("ForcedStiff"), fmi_type="CoSimulation",
                                 stop_time=10.0 * scale, output_interval=0.1 * scale,
                                 relative_tolerance=rtol, output=["x"], debug_logging=True,
                                 start_values={"lambda": 1e4 / scale, "w": 2.0 / scale,
                                               "solver.method": 1})
        assert r is not None, log[-2000:]
        steps = int(re.search(r": (\d+) steps", log.splitlines()[-1]).group(1))
        runs[scale] = steps, np.max(np.abs(r["x"] - np.sin(2.0 / scale * r["time"])))
    assert runs[1e-9][0] <= 1.1 * runs[1.0][0], runs
    assert all(error < 5 * rtol for _, error in runs.values()), runs


@pytest.mark.slow
def test_models_whose_derivatives_do_not_depend_on_time_are_autonomous():
    """The exporter tells the runtime so (ModelDefinition.autonomous: Rosenbrock23 skips the
    evaluation of df/dt), also where the time reaches a derivative through other variables."""
    assert ".autonomous = 1," in translate(TEST_MODELS, "ExporterTests.Decay").model_c
    assert ".autonomous = 0," in translate(TEST_MODELS, "ExporterTests.ForcedStiff").model_c


@pytest.mark.parametrize("order", ["set before initialisation",
                                   "read, then set, in initialisation mode"])
def test_a_when_condition_true_at_the_start_does_not_fire(test_fmu, order):
    """Modelica: during initialisation pre(n) is n's start value (here from a parameter), so a
    condition true at the start is no rising edge; n changes at the first real rise (u falls
    at 1 s and rises at 2 s).  Whatever the order of the importer's calls (libcosim reads the
    outputs in initialisation mode before it sets the inputs)."""
    from slave import Slave
    fmu = test_fmu("WhenAtStart")
    with Slave(fmu) as slave:
        if order == "set before initialisation":   # Slave initialises; start again before it
            slave.fmu.reset()
            slave.fmu.setupExperiment(startTime=0.0)
            slave.set({"u": 1.0})
            slave.fmu.enterInitializationMode()
        else:
            slave.fmu.reset()
            slave.fmu.setupExperiment(startTime=0.0)
            slave.fmu.enterInitializationMode()
            assert slave.get("n") == 3
            slave.set({"u": 1.0})
        slave.fmu.exitInitializationMode()
        r = slave.run(3.0, 0.25, ["n"], lambda t: {"u": 0.0 if 1.0 <= t < 2.0 else 1.0})
    assert list(r["n"][r["time"] <= 2.0]) == [3] * 9
    assert list(r["n"][r["time"] > 2.0]) == [4] * 4


@pytest.mark.parametrize("interface", ["CS", "ME"])
def test_no_event_and_smooth_generate_no_events(test_fmu, interface):
    from fmpy import read_model_description
    fmu = test_fmu("NoEventSmooth")
    assert read_model_description(fmu).numberOfEventIndicators == 1
    r = simulate(fmu, interface, 2.0, step=0.05, output=["a", "b", "c"])
    x = r["time"] - 0.98
    assert np.allclose(r["a"], np.abs(x), atol=1e-9)
    assert np.allclose(r["b"], np.maximum(x, 0) ** 2, atol=1e-9)
    away = np.abs(x) > 1e-6      # ME output has the event instant twice, before and after
    assert np.array_equal(r["c"][away], (x[away] > 0).astype(float))


@pytest.mark.parametrize("interface", ["CS", "ME"])
def test_function_with_a_while_loop(test_fmu, interface):
    r = simulate(test_fmu("WhileLoop"), interface, 1.0, output=["y", "exact"])
    assert np.max(np.abs(r["y"] - np.sqrt(1 + 3 * r["time"]))) < 1e-12
    assert np.max(np.abs(r["exact"] - np.sqrt(1 + 3 * r["time"]))) < 1e-15


@pytest.mark.parametrize("interface", ["CS", "ME"])
def test_changed_parameter_changes_dependent_parameter_and_solution(test_fmu, interface):
    r = simulate(test_fmu("Decay"), interface, 1.0, start_values={"k": 0.5},
                 output=["x", "twice_k"])
    assert np.all(r["twice_k"] == 1.0)
    assert abs(r["x"][-1] - 3.0 * math.exp(-0.5)) < 1e-5


@pytest.mark.parametrize("interface", ["CS", "ME"])
def test_a_start_value_computed_from_parameters_is_refused_and_its_parameter_is_set(test_fmu,
                                                                                    interface):
    """Decay's x(start = x0): its start is computed from a parameter (initial = "calculated"),
    so the initialisation overwrites a value set for it; before, that set was accepted and
    silently lost (x started at x0 = 3 whatever was set).  It is refused naming x, and the
    parameter x0 sets it: x = x0 exp(-k t)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Model, FMU2Slave
    from test_runtime import Log
    fmu = test_fmu("Decay")
    d = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in d.modelVariables}
    log = Log()
    f = (FMU2Slave if interface == "CS" else FMU2Model)(
        guid=d.guid, unzipDirectory=extract(fmu), modelIdentifier=d.coSimulation.modelIdentifier)
    f.instantiate(callbacks=log.callbacks)
    status = f.dll.fmi2SetReal(f.component, (ctypes.c_uint * 1)(vr["x"]), ctypes.c_size_t(1),
                               (ctypes.c_double * 1)(5.0))
    assert status == 3   # fmi2Error (fmpy's simulate_fmu refuses such a start value itself)
    assert "cannot set x " in log.text() and 'initial = "calculated"' in log.text(), log.text()
    f.freeInstance()
    r = simulate(test_fmu("Decay"), interface, 1.0, start_values={"x0": 5.0}, output=["x"])
    assert r["x"][0] == 5.0 and abs(r["x"][-1] - 5.0 * math.exp(-2.0)) < 1e-5   # as for k above


def test_a_local_the_evaluation_computes_is_refused_and_newtons_guess_is_set(test_fmu):
    """NonlinearLoop: Newton is torn on p, whose start value is its guess, and computes q from
    it: before the initialisation p may be set (Newton starts there and finds the loop's
    unique root all the same, p = 1 at t = 0), q may not (the evaluation overwrote it)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from test_runtime import Log
    fmu = test_fmu("NonlinearLoop")
    d = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in d.modelVariables}
    log = Log()
    f = FMU2Slave(guid=d.guid, unzipDirectory=extract(fmu),
                  modelIdentifier=d.coSimulation.modelIdentifier)
    f.instantiate(callbacks=log.callbacks)

    def set_real(name, value):
        return f.dll.fmi2SetReal(f.component, (ctypes.c_uint * 1)(vr[name]), ctypes.c_size_t(1),
                                 (ctypes.c_double * 1)(value))
    assert set_real("p", 0.5) == 0
    assert set_real("q", 7.0) == 3 and "cannot set q " in log.text(), log.text()
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    assert f.getReal([vr["p"], vr["q"]]) == pytest.approx([1.0, 2.0], rel=1e-12)
    f.terminate()
    f.freeInstance()


@pytest.mark.parametrize("interface,solver", RUNS, ids=RUN_IDS)
def test_mass_spring_damper_from_connectors(test_fmu, interface, solver):
    r = simulate(test_fmu("MassSpringDamper"), interface, 10.0, solver=solver,
                 output=["position", "mass.v"])
    t = r["time"]
    zeta, w0 = 0.4 / (2 * math.sqrt(4.0 * 1.0)), 2.0   # d / (2 sqrt(c m)), sqrt(c / m)
    wd = w0 * math.sqrt(1 - zeta ** 2)
    exact = np.exp(-zeta * w0 * t) * (np.cos(wd * t) + zeta * w0 / wd * np.sin(wd * t))
    # BS3 at h = 0.01 on an oscillator with w0 h = 0.02 over 3 periods: error ~ 1e-5.
    assert np.max(np.abs(r["position"] - exact)) < 5e-5
    # Energy decays monotonically: the damper only dissipates.
    energy = 0.5 * r["mass.v"] ** 2 + 0.5 * 4.0 * r["position"] ** 2
    assert np.all(np.diff(energy) <= 1e-9)


@pytest.mark.parametrize("interface,solver", RUNS, ids=RUN_IDS)
def test_linear_algebraic_loop(test_fmu, interface, solver):
    r = simulate(test_fmu("LinearLoop"), interface, 5.0, solver=solver, output=["v", "a", "Fz"])
    m, g, F, mu, h = 2000.0, 9.81, 4000.0, 0.05, 0.2
    a = (F - mu * m * g) / (m * (1 + mu * h))
    assert np.allclose(r["a"], a, rtol=1e-12)
    assert np.allclose(r["Fz"], m * g + h * m * a, rtol=1e-12)
    assert np.allclose(r["v"], a * r["time"], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("interface,solver", RUNS, ids=RUN_IDS)
def test_nonlinear_algebraic_loop(test_fmu, interface, solver):
    r = simulate(test_fmu("NonlinearLoop"), interface, 2.0, solver=solver, output=["p", "q", "x"])
    t = r["time"]
    assert np.allclose(r["p"], 1 + t, rtol=0, atol=1e-9)
    assert np.allclose(r["q"], 2 + t, rtol=0, atol=1e-9)
    assert np.allclose(r["x"], t + t ** 2 / 2, rtol=0, atol=1e-6)


@pytest.mark.parametrize("interface", ["CS", "ME"])
@pytest.mark.parametrize("row,expected", [
    (1, lambda t: np.interp(t, [0, 1, 2, 3], [0, 10, 5, 5])),
    (2, lambda t: np.interp(t, [0, 1, 2, 3], [1, 2, 3, 4]))])
def test_table_function_and_row_of_parameter_table(test_fmu, interface, row, expected):
    r = simulate(test_fmu("Table"), interface, 4.0, step=0.05, start_values={"row": row},
                 output=["y"])
    assert np.allclose(r["y"], expected(r["time"]), rtol=0, atol=1e-12)


@pytest.mark.parametrize("interface,solver", RUNS, ids=RUN_IDS)
def test_when_counter_events_at_known_times(test_fmu, interface, solver):
    # Communication step 0.1: the events at 0.35, 0.7, 1.05, ... fall inside steps.
    r = simulate(test_fmu("Counter"), interface, 2.0, step=0.1, solver=solver,
                 output=["count", "last_event", "next"])
    # Model Exchange results hold the left limit at an event too (a repeated time): drop it.
    r = r[np.append(np.diff(r["time"]) > 0, True)]
    t = r["time"]
    assert np.array_equal(r["count"], np.floor(t / 0.35 + 1e-9).astype(int))
    k = r["count"]
    fired = k > 0
    # The event is located where x (= t) crosses pre(next): within 1e-8 s.
    assert np.max(np.abs(r["last_event"][fired] - 0.35 * k[fired])) < 1e-8
    assert np.allclose(r["next"], 0.35 * (k + 1), rtol=0, atol=1e-12)


@pytest.mark.parametrize("interface", ["CS", "ME"])
def test_input_drives_first_order_lag(test_fmu, interface):
    signal = np.array([(0.0, 2.0), (10.0, 2.0)], dtype=[("time", float), ("u", float)])
    r = simulate(test_fmu("Driven"), interface, 2.0, input=signal, output=["y"])
    assert np.max(np.abs(r["y"] - 2.0 * (1 - np.exp(-r["time"] / 0.5)))) < 1e-5


@pytest.mark.slow
@pytest.mark.parametrize("model,outputs,stop", [
    ("Decay", ["x"], 2.0), ("MassSpringDamper", ["position"], 5.0),
    ("LinearLoop", ["v", "a"], 2.0), ("NonlinearLoop", ["p", "q", "x"], 1.0)])
def test_agrees_with_rumoca_simulator(test_fmu, model, outputs, stop):
    """An independent simulator of the same Modelica source gives the same trajectory."""
    import rumoca
    from conftest import TEST_MODELS
    ours = simulate(test_fmu(model), "CS", stop, solver=1, output=outputs)
    theirs = rumoca.Session().load(TEST_MODELS, model="ExporterTests." + model).simulate(
        stop, dt=0.01)
    data = theirs.to_dict()["data"]
    for name in outputs:
        reference = np.interp(ours["time"], np.asarray(theirs.time), np.asarray(data[name]))
        scale = max(1.0, np.max(np.abs(reference)))
        assert np.max(np.abs(ours[name] - reference)) < 1e-4 * scale, name


@pytest.mark.slow
def test_model_c_of_both_standards_is_compiled_once(tmp_path, monkeypatch):
    """An FMU's FMI 2.0 and FMI 3.0 builds share model.c (the same preprocessed text, the same
    compiler and flags): the second build takes its object from the cache, so the cache holds
    model.c once and model_fmi3.c once, and both FMUs give the same numbers."""
    from fmus.build import build_fmu
    monkeypatch.setenv("FMUS_CACHE", str(tmp_path / "cache"))
    two, three = tmp_path / "Decay2.fmu", tmp_path / "Decay3.fmu"
    build_fmu(TEST_MODELS, "ExporterTests.Decay", str(two))
    build_fmu(TEST_MODELS, "ExporterTests.Decay", str(three), fmi_version=3)
    objects = sorted(name for entry in (tmp_path / "cache" / "model").iterdir()
                     for name in os.listdir(entry) if name.endswith(".o"))
    assert objects == ["model.o", "model_fmi3.o"]
    a = simulate_fmu(str(two), stop_time=1.0, output=["x"])
    b = simulate_fmu(str(three), stop_time=1.0, output=["x"])
    np.testing.assert_array_equal(a["x"], b["x"])


def test_a_cached_objects_warnings_name_the_sources_of_this_build(tmp_path, monkeypatch):
    """The compiler's warnings kept with a cached object are given again with the folder of the
    build that asked, not the one the object was first compiled from."""
    from fmus.backend.package import model_object
    monkeypatch.setenv("FMUS_CACHE", str(tmp_path / "cache"))
    folders = []
    for name in ("first", "second"):
        folder = tmp_path / name
        folder.mkdir()
        (folder / "model.c").write_text("int f(void) { int unused; return 0; }\n")
        folders.append(str(folder))
    objects = [model_object(folder, "model.c", ["-Wall"], str(tmp_path))
               for folder in folders]
    assert objects[0][0] == objects[1][0]            # one object, compiled once
    for folder, (_, warnings) in zip(folders, objects):
        assert "unused" in warnings and os.path.join(folder, "model.c") in warnings
