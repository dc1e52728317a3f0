"""The co-simulation master, the speed controller and the scenario files."""
import csv
import json
import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import FMU_DIR, ROOT

from cosim import scenario as scenarios
from cosim.algorithm import CoSimulation
from cosim.controller import PID
from cosim.system import MasterError, System
from fmus.cache import build_cached

COSIM_MODELS = os.path.join(ROOT, "tests", "models", "CosimTests.mo")
HAVE_PROJECT_FMUS = all(os.path.exists(os.path.join(FMU_DIR, f"{n}.fmu"))
                        for n in ("EngineTC", "ATGearbox", "CVT", "Vehicle", "VehicleAT", "VehicleCVT"))
needs_fmus = pytest.mark.skipif(not HAVE_PROJECT_FMUS, reason="run `make fmus` first")


@pytest.fixture(scope="module")
def split_fmus(tmp_path_factory):
    directory = tmp_path_factory.mktemp("split")
    for name in ("MassA", "MassB"):
        build_cached(COSIM_MODELS, f"CosimTests.{name}", str(directory / f"{name}.fmu"))
    return str(directory)


SPLIT = System(name="split", description="two masses, split at the coupling spring",
               instances=[("a", "MassA"), ("b", "MassB")],
               connections=[("a.x1", "b.x1"), ("b.f_coupling", "a.f_coupling")],
               signals={"x1": "a.x1", "x2": "b.x2"})


def open_loop(duration):
    return scenarios.parse({"duration": duration, "throttle": {"time": [0.0], "percent": [0.0]}},
                           "<test>", "test")


def exact_split(t):
    """x1, x2 of the coupled oscillator from x1 = 1, everything else 0 (eigen-decomposition)."""
    m1, k1, m2, k2, kc = 1.0, 10.0, 2.0, 20.0, 15.0
    a = np.array([[0, 1, 0, 0], [-(k1 + kc) / m1, 0, kc / m1, 0],
                  [0, 0, 0, 1], [kc / m2, 0, -(k2 + kc) / m2, 0]])
    values, vectors = np.linalg.eig(a)
    c = np.linalg.solve(vectors, np.array([1.0, 0, 0, 0]))
    x = (vectors @ (c[:, None] * np.exp(values[:, None] * t[None, :]))).real
    return x[0], x[2]


@pytest.mark.slow
@pytest.mark.parametrize("order", ["gauss-seidel", "jacobi"])
def test_split_mass_spring_converges_at_first_order(split_fmus, order):
    errors = []
    steps = [0.02, 0.01, 0.005, 0.0025]
    for h in steps:
        r = CoSimulation(SPLIT, fmu_dir=split_fmus, step=h, order=order).run(open_loop(2.0))
        x1, x2 = exact_split(r["time"])
        errors.append(max(np.max(np.abs(r["x1"] - x1)), np.max(np.abs(r["x2"] - x2))))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    # Inputs held constant over a macro step (zero-order hold): a first-order method.
    assert np.all((orders > 0.85) & (orders < 1.2)), (errors, orders)


def test_gauss_seidel_is_more_accurate_than_jacobi(split_fmus):
    results = {}
    for order in ("gauss-seidel", "jacobi"):
        r = CoSimulation(SPLIT, fmu_dir=split_fmus, step=0.01, order=order).run(open_loop(2.0))
        x1, _ = exact_split(r["time"])
        results[order] = np.max(np.abs(r["x1"] - x1))
    assert results["gauss-seidel"] < results["jacobi"]


def test_initial_exchange_is_consistent(split_fmus):
    r = CoSimulation(SPLIT, fmu_dir=split_fmus, step=0.01).run(open_loop(0.01))
    assert r["x1"][0] == 1.0 and r["x2"][0] == 0.0


def test_missing_fmu_and_unknown_port_are_named(tmp_path, split_fmus):
    with pytest.raises(MasterError, match=r"MassA.fmu is missing: run `make fmus`"):
        CoSimulation(SPLIT, fmu_dir=str(tmp_path)).run(open_loop(1.0))
    bad = System(name="bad", description="", instances=SPLIT.instances,
                 connections=[("a.x1", "b.no_such_input")], signals={})
    with pytest.raises(MasterError, match="has no variable 'no_such_input'"):
        CoSimulation(bad, fmu_dir=split_fmus).run(open_loop(1.0))


def test_failing_fmu_is_reported_with_time_and_log(test_fmu, tmp_path):
    os.link(test_fmu("Faults"), tmp_path / "Faults.fmu")
    system = System(name="faults", description="", instances=[("f", "Faults")],
                    connections=[], signals={"x": "f.x"})
    cosim = CoSimulation(system, fmu_dir=str(tmp_path), step=0.1, parameters={"f.fault": 1})
    with pytest.raises(MasterError) as info:
        cosim.run(open_loop(1.0))
    message = str(info.value)
    assert "FMU 'f' (Faults)" in message and "fmi2DoStep at t = 0.5" in message
    assert "der(x)" in message
    assert cosim.slaves == {}    # freed


# ---- the controller ----

def test_proportional_step_response_on_an_integrator_matches_closed_form():
    kp, c, h, r = 2.0, 0.05, 0.01, 30.0     # plant dv/dt = c u
    pid = PID(kp, 0.0, 0.0, h, low=-1e9, high=1e9)
    v, trace = 0.0, []
    for _ in range(500):
        u = pid.update(r - v)
        v += h * c * u
        trace.append(v)
    k = np.arange(1, 501)
    assert np.allclose(trace, r * (1 - (1 - h * c * kp) ** k), rtol=1e-12)


def test_output_saturates_to_its_limits():
    pid = PID(25.0, 0.5, 0.0, 0.01)
    assert pid.update(100.0) == 100.0
    assert pid.update(-100.0) == 0.0


def test_anti_windup_leaves_saturation_as_soon_as_the_error_changes_sign():
    pid = PID(25.0, 0.5, 0.0, 0.01)
    for _ in range(10000):               # 100 s far below the target: saturated at 100 %
        assert pid.update(20.0) == 100.0
    # Without anti-windup the integral would hold 20 * 100 = 2000 km/h s (1000 % of output).
    assert pid.integral * pid.ki < 100.0
    assert pid.update(-1.0) < 100.0


@pytest.mark.slow
def test_integral_action_removes_the_steady_state_error_under_load():
    pid = PID(25.0, 0.5, 0.0, 0.01)
    v = 0.0
    for _ in range(200000):              # plant dv/dt = 0.01 u - 0.2 (a load needing u = 20 %)
        v += 0.01 * (0.01 * pid.update(50.0 - v) - 0.2)
    assert abs(v - 50.0) < 1e-3


# ---- scenario files ----

@pytest.mark.parametrize("text,named", [
    ("duration = 10\n[throttle]\ntime = [0]\npercent = [50]\nbrake = 1\n", "'throttle.brake'"),
    ("duration = 10\nwind = 3\n[throttle]\ntime = [0]\npercent = [50]\n", "'wind'"),
    ("[throttle]\ntime = [0]\npercent = [50]\n", "'duration'"),
    ("duration = 10\n[speed]\ntime = [0, 5, 5]\nkmh = [10, 20, 30]\n", "'speed.time'"),
    ("duration = 10\nsurface = 'gravel'\n[speed]\ntime = [0]\nkmh = [10]\n", "'surface'"),
    ("duration = 10\n[throttle]\ntime = [0]\npercent = [150]\n", "'throttle.percent'"),
    ("duration = 10\n[speed]\ntime = [0]\nkmh = [10]\n[throttle]\ntime = [0]\npercent = [1]\n",
     "'throttle/speed/cycle'"),
    ("duration = 10\n[speed\ntime = [0]\n", "not valid TOML"),
])
def test_bad_scenario_file_is_rejected_naming_the_key(tmp_path, text, named):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(scenarios.ScenarioError) as info:
        scenarios.load(str(path))
    assert str(path) in str(info.value) and named in str(info.value)


def test_shipped_scenarios_load():
    assert {"full-throttle", "speed-control"} <= set(scenarios.available())
    sc = scenarios.load("speed-control")
    assert sc.closed_loop and sc.target_kmh(59.99) == 90.0 and sc.target_kmh(60.0) == 60.0
    assert (sc.kp, sc.ki, sc.kd) == (25.0, 0.5, 0.0)
    assert scenarios.load("full-throttle").throttle_percent(50.0) == 100.0


# ---- the command line, end to end ----

def run_cli(*args):
    return subprocess.run([sys.executable, os.path.join(ROOT, "cosim", "run.py"), *args],
                          capture_output=True, text=True, cwd=ROOT)


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


SHORT = ("description = 'short speed-control test'\nduration = 12.0\n"
         "[speed]\ntime = [0.0, 8.0]\nkmh = [70.0, 50.0]\n")


@pytest.mark.slow
@needs_fmus
@pytest.mark.parametrize("transmission", ["at", "cvt"])
def test_short_run_writes_results_that_hold_what_the_summary_says(tmp_path, transmission):
    scenario = tmp_path / "short.toml"
    scenario.write_text(SHORT)
    out = tmp_path / "out"
    result = run_cli("--transmission", transmission, "--scenario", str(scenario), "--out", str(out))
    assert result.returncode == 0, result.stderr
    stem = out / f"short-{transmission}" / f"short-{transmission}"
    header, data = read_csv(f"{stem}.csv")
    assert header[:3] == ["time [s]", "throttle [%]", "v_ref [km/h]"]
    assert "v [m/s]" in header and "fuel_mass [kg]" in header
    column = {h.rsplit(" [", 1)[0]: data[:, k] for k, h in enumerate(header)}
    summary = json.loads((stem.parent / f"short-{transmission}.json").read_text())
    assert summary["fuel_kg"] == pytest.approx(column["fuel_mass"][-1] - column["fuel_mass"][0], rel=1e-8)
    assert summary["max_speed_kmh"] == pytest.approx(column["v"].max() * 3.6, rel=1e-8)
    t60 = summary["time_to_60_kmh_s"]
    kmh = column["v"] * 3.6
    assert kmh[column["time"] < t60 - 0.01].max() < 60.0 <= kmh[column["time"] <= t60 + 0.01].max()
    assert np.all((column["throttle"] >= 0) & (column["throttle"] <= 100))
    assert (stem.parent / f"short-{transmission}.png").stat().st_size > 10000
    assert "| fuel | kg |" in (stem.parent / f"short-{transmission}.md").read_text()


@pytest.mark.slow     # an end-to-end run (a whole run or a CLI process)
@needs_fmus
def test_compare_writes_both_runs_and_the_comparison(tmp_path):
    scenario = tmp_path / "short.toml"
    scenario.write_text(SHORT)
    result = run_cli("--compare", "--scenario", str(scenario), "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    out = tmp_path / "short-comparison"
    summaries = json.loads((out / "short-comparison.json").read_text())
    assert [s["run"] for s in summaries] == ["at", "cvt"]
    assert summaries[0]["shifts"] >= 1 and summaries[1]["shifts"] == 0
    for name in ("short-at.csv", "short-cvt.csv", "short-comparison.md", "short-comparison.png"):
        assert (out / name).exists()


@pytest.mark.slow
@needs_fmus
def test_monolithic_reference_agrees_with_cosimulation(tmp_path):
    scenario = tmp_path / "short.toml"
    scenario.write_text(SHORT)
    for flag in ([], ["--monolithic"]):
        assert run_cli("--transmission", "at", "--scenario", str(scenario), "--out",
                       str(tmp_path), *flag).returncode == 0
    _, cosim = read_csv(tmp_path / "short-at" / "short-at.csv")
    header, mono = read_csv(tmp_path / "short-at-monolithic" / "short-at-monolithic.csv")
    v = header.index("v [m/s]")
    # The coupling error at 10 ms: a few hundredths of a km/h (see --study steps).
    assert np.max(np.abs(cosim[:, v] - mono[:, v])) * 3.6 < 0.5


@pytest.mark.slow
@pytest.mark.parametrize("args,message", [
    (["--transmission", "manual"], "invalid choice"),
    (["--transmission", "at", "--step", "-0.01"], "--step must be a positive"),
    (["--transmission", "at", "--step", "0.007"], "does not divide"),
    (["--transmission", "at", "--order", "random"], "invalid choice"),
    (["--transmission", "at", "--loop", "fast"], "invalid choice"),
    (["--scenario", "speed-control"], "--transmission at|at4|cvt is required"),
    (["--transmission", "at", "--scenario", "no-such-scenario"], "no such scenario"),
])
def test_bad_arguments_are_rejected(args, message):
    result = run_cli(*args)
    assert result.returncode == 2 and message in result.stderr


@pytest.mark.slow
def test_missing_fmus_end_with_a_clear_message_and_no_results(tmp_path):
    result = run_cli("--transmission", "cvt", "--fmu-dir", str(tmp_path / "none"),
                     "--out", str(tmp_path / "out"))
    assert result.returncode == 1
    assert "run `make fmus`" in result.stderr
    assert not (tmp_path / "out").exists() or not list((tmp_path / "out").iterdir())


@pytest.mark.slow
@needs_fmus
@pytest.mark.parametrize("transmission", ["at", "cvt"])
def test_jacobi_master_reproduces_libcosim(transmission):
    """An independent master on the same coupled system: libcosim's fixed-step algorithm is
    Jacobi, so ours in Jacobi order, throttle held at 100 %, must give its numbers over 10 s
    (both exchange the same doubles; only the initial exchange is computed differently, which
    leaves rounding-level differences) - and Gauss-Seidel must not (it is a different method)."""
    import dataclasses

    from cosim import libcosim
    from cosim.system import load_systems
    system = load_systems()[transmission]
    scenario = dataclasses.replace(scenarios.load("full-throttle"), duration=10.0)
    _, theirs = libcosim.run(system, 1000, 0.01, throttle=1.0)
    jacobi = CoSimulation(system, step=0.01, order="jacobi").run(scenario)
    seidel = CoSimulation(system, step=0.01).run(scenario)
    for name, scale in (("v", 1e-8), ("w_engine", 1e-6), ("fuel_mass", 1e-10)):
        assert np.max(np.abs(jacobi[name][1:] - theirs[name])) < scale, name
    assert np.max(np.abs(seidel["v"][1:] - theirs["v"])) > 1e-3
