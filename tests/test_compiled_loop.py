"""The master's compiled loop (cosim/loop.c via cosim/compiled.py) against the Python loop, its
reference: the same results to the bit on every system, scenario and order; the same errors;
the fallback to the Python loop where the compiled one cannot run."""
import logging
import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import FMU_DIR, ROOT

from cosim import compiled, vehicles
from cosim import scenario as scenarios
from cosim.algorithm import LOOPS, CoSimulation
from cosim.controller import PID
from cosim.system import MasterError, System, load_systems
from fmus.cache import build_cached

COSIM_MODELS = os.path.join(ROOT, "tests", "models", "CosimTests.mo")
PROJECT_SYSTEMS = ["at", "cvt", "at-monolithic", "cvt-monolithic"]
HAVE_PROJECT_FMUS = all(os.path.exists(os.path.join(FMU_DIR, f"{n}.fmu"))
                        for n in ("EngineTC", "ATGearbox", "CVT", "Vehicle", "VehicleAT", "VehicleCVT"))
needs_fmus = pytest.mark.skipif(not HAVE_PROJECT_FMUS, reason="run `make fmus` first")
needs_loop = pytest.mark.skipif(compiled.library()[0] is None,
                                reason=f"{compiled.library()[1]}")

# A closed loop that uses what the shipped scenarios do not: ramps (linear interpolation), the
# derivative term, the brake channel, a grade and another surface.
RAMPS = scenarios.parse({"description": "ramps", "duration": 40.0, "surface": "wet", "grade": 0.03,
                         "speed": {"time": [0.0, 10.0, 25.0, 30.0], "kmh": [0.0, 70.0, 40.0, 40.0],
                                   "interpolation": "linear"},
                         "controller": {"kp": 25.0, "ki": 0.5, "kd": 0.8, "brake": True}},
                        "<test>", "ramps")
# Every shipped scenario, the drive cycles' first 120 s (standing, launches, braking), one of
# them on the hmmwv set; 200 s of UDDS over a hill (a grade profile read against the distance
# every step).
SCENARIOS = {name: scenarios.load(name) for name in scenarios.available()}
for name, scenario in SCENARIOS.items():
    if scenario.driven:
        SCENARIOS[name] = scenario.with_changes(duration=120.0)
SCENARIOS["ramps"] = RAMPS
SCENARIOS["hwfet-hmmwv"] = SCENARIOS["hwfet"].with_changes(vehicle="hmmwv")
SCENARIOS["udds-hill"] = SCENARIOS["udds"].with_changes(
    duration=200.0,
    grade_profile=((0.0, 300.0, 400.0, 700.0, 800.0, 5000.0), (0.0, 0.0, 6.0, 6.0, -4.0, 0.0)))


def open_loop(duration, time=(0.0,), percent=(0.0,)):
    return scenarios.parse({"duration": duration, "throttle": {"time": list(time),
                                                               "percent": list(percent)}},
                           "<test>", "test")


def assert_same_bits(a: dict, b: dict):
    assert a.keys() == b.keys()
    for name in a:
        assert np.array_equal(a[name].view(np.uint64), b[name].view(np.uint64)), name


def run(system, scenario, loop, **options):
    cosim = CoSimulation(system, loop=loop, **options)
    result = cosim.run(scenario)
    assert cosim.timing["loop"] == loop
    return result


# The check tier compares the ramps (PID with its derivative, brake channel, grade, surface) on
# every system; the hill (cycle driver, grade profile: 9 s a case) is in the slow tier.
FAST = {(system, "ramps") for system in PROJECT_SYSTEMS}


@needs_loop
@needs_fmus
@pytest.mark.parametrize("order", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("system,scenario", [
    (system, scenario) if (system, scenario) in FAST else
    pytest.param(system, scenario, marks=pytest.mark.slow)
    for system in PROJECT_SYSTEMS for scenario in SCENARIOS])
def test_compiled_loop_gives_the_python_loops_results_to_the_bit(system, scenario, order):
    system, scenario = load_systems()[system], SCENARIOS[scenario]
    parameters = vehicles.load(scenario.vehicle).parameters(system, FMU_DIR)
    python = run(system, scenario, "python", order=order, parameters=parameters)
    assert_same_bits(run(system, scenario, "compiled", order=order, parameters=parameters), python)
    # not trivially: the vehicle moves, and in closed loop the PID saturates at both ends
    assert python["v"].max() > 5.0
    if scenario.closed_loop:
        assert python["throttle"].max() == 100.0 and python["throttle"].min() == 0.0
    if scenario.brake_control or scenario.driven:
        assert python["brake"].max() > 0.0
    if scenario.grade_profile is not None:
        assert python["x"][-1] > 800.0     # over the hill and down again


@pytest.fixture(scope="module")
def test_fmus(tmp_path_factory):
    directory = tmp_path_factory.mktemp("compiled-loop")
    for name in ("MassA", "MassB", "PassThrough"):
        build_cached(COSIM_MODELS, f"CosimTests.{name}", str(directory / f"{name}.fmu"))
    return str(directory)


SPLIT = System(name="split", description="two masses, split at the coupling spring",
               instances=[("a", "MassA"), ("b", "MassB")],
               connections=[("a.x1", "b.x1"), ("b.f_coupling", "a.f_coupling")],
               signals={"x1": "a.x1", "x2": "b.x2", "f": "b.f_coupling"})
# The throttle (as a fraction) read back as the speed the controller follows.
LOOPBACK = System(name="loopback", description="", instances=[("a", "PassThrough")],
                  connections=[], signals={"y": "a.y"}, throttle=["a.u"], speed="a.y")
CHAIN = System(name="chain", description="the throttle through two pass-through FMUs",
               instances=[("a", "PassThrough"), ("b", "PassThrough")],
               connections=[("a.y", "b.u")], signals={"y_a": "a.y", "y_b": "b.y"},
               throttle=["a.u"])


@needs_loop
@pytest.mark.parametrize("order", ["gauss-seidel", "jacobi"])
def test_compiled_loop_on_a_system_of_two_coupled_fmus(test_fmus, order):
    python, compiled_ = (run(SPLIT, open_loop(2.0), loop, fmu_dir=test_fmus, step=0.01, order=order)
                         for loop in ("python", "compiled"))
    assert_same_bits(compiled_, python)
    assert np.ptp(python["x2"]) > 0.1


def converting(monkeypatch, copy=None, throttle=None, speed=None):
    """CoSimulation whose wiring has these (gain, offset) conversions on its first connection,
    its first throttle input and its speed (as the system's units would give them)."""
    wire = CoSimulation._wire

    def wire_with_conversions(self):
        wire(self)
        if copy:
            self.wiring.copies[0] = self.wiring.copies[0][:4] + copy
        if throttle:
            self.wiring.throttle[0] = self.wiring.throttle[0][:2] + throttle
        if speed:
            self.wiring.speed = self.wiring.speed[:2] + speed
    monkeypatch.setattr(CoSimulation, "_wire", wire_with_conversions)


@needs_loop
@pytest.mark.parametrize("order", ["gauss-seidel", "jacobi"])
def test_unit_conversions_are_gain_times_value_plus_offset(test_fmus, order, monkeypatch):
    """The (gain, offset) of a connection and of a throttle input (where the units of the two
    ends differ) applied by both loops: a.u = 100 (the throttle as a fraction) + 5 (a
    percentage with an offset), b.u = 2 a.y + 1."""
    converting(monkeypatch, copy=(2.0, 1.0), throttle=(100.0, 5.0))
    percent = [50.0, 20.0, 80.0]
    scenario = open_loop(0.3, time=[0.0, 0.1, 0.2], percent=percent)
    python, compiled_ = (run(CHAIN, scenario, loop, fmu_dir=test_fmus, step=0.01, order=order)
                         for loop in ("python", "compiled"))
    assert_same_bits(compiled_, python)
    throttle = python["throttle"][1:]
    assert set(throttle) == set(percent)
    assert np.array_equal(python["y_a"][1:], 100.0 * (0.01 * throttle) + 5.0)
    # Gauss-Seidel: b steps on a's output of the same step; Jacobi: of the step before
    expected = 2.0 * python["y_a"] + 1.0
    assert np.array_equal(python["y_b"][1:], expected[1:] if order == "gauss-seidel" else expected[:-1])


@needs_loop
def test_the_speed_the_controller_reads_is_converted_alike(test_fmus, monkeypatch):
    converting(monkeypatch, speed=(10.0, -0.5))
    scenario = scenarios.parse({"duration": 2.0, "speed": {"time": [0.0], "kmh": [2.0]}},
                               "<test>", "test")
    python, compiled_ = (run(LOOPBACK, scenario, loop, fmu_dir=test_fmus, step=0.01)
                         for loop in ("python", "compiled"))
    assert_same_bits(compiled_, python)
    assert 0.0 < python["throttle"][-1] < 100.0


@needs_loop
@pytest.mark.parametrize("order", ["gauss-seidel", "jacobi"])
def test_a_failing_fmu_gives_the_same_error_in_both_loops(test_fmu, tmp_path, order):
    os.link(test_fmu("Faults"), tmp_path / "Faults.fmu")
    system = System(name="faults", description="", instances=[("f", "Faults")],
                    connections=[], signals={"x": "f.x"})
    messages = {}
    for loop in LOOPS:
        cosim = CoSimulation(system, fmu_dir=str(tmp_path), step=0.1, order=order, loop=loop,
                             parameters={"f.fault": 1})
        with pytest.raises(MasterError) as info:
            cosim.run(open_loop(1.0))
        messages[loop] = str(info.value)
        assert cosim.slaves == {}    # freed
    assert messages["compiled"] == messages["python"]
    assert "FMU 'f' (Faults)" in messages["compiled"] and "fmi2DoStep at t = 0.5" in messages["compiled"]
    assert "der(x)" in messages["compiled"]


@pytest.mark.parametrize("loop", LOOPS)
def test_the_error_shows_the_log_of_the_fmu_that_failed(test_fmu, tmp_path, loop):
    """With several FMUs, each one's messages go to its own log (fmpy's logger proxy passes them
    all to the logger registered last)."""
    os.link(test_fmu("Faults"), tmp_path / "Faults.fmu")
    system = System(name="faults", description="", instances=[("f", "Faults"), ("g", "Faults")],
                    connections=[], signals={"x": "f.x"})
    cosim = CoSimulation(system, fmu_dir=str(tmp_path), step=0.1, loop=loop,
                         parameters={"f.fault": 1})
    with pytest.raises(MasterError) as info:
        cosim.run(open_loop(1.0))
    assert "FMU 'f' (Faults)" in str(info.value) and "der(x)" in str(info.value)


@needs_loop
def test_a_python_controller_runs_in_the_python_loop_with_a_note(test_fmus, caplog):
    class Mine(PID):
        """A user's controller (here the PID itself, so the results can be compared)."""

    scenario = scenarios.parse({"duration": 1.0, "speed": {"time": [0.0], "kmh": [2.0]}},
                               "<test>", "test")
    reference = run(LOOPBACK, scenario, "compiled", fmu_dir=test_fmus, step=0.01)
    cosim = CoSimulation(LOOPBACK, fmu_dir=test_fmus, step=0.01)
    with caplog.at_level(logging.WARNING, logger="cosim.algorithm"):
        result = cosim.run(scenario, controller=Mine(25.0, 0.5, 0.0, 0.01))
    assert cosim.timing["loop"] == "python"
    assert "the controller Mine is Python code; running the Python loop" in caplog.text
    assert_same_bits(result, reference)
    assert 0.0 < reference["throttle"][-1] < 100.0


def test_without_the_library_the_python_loop_runs_with_a_note(test_fmus, tmp_path, monkeypatch,
                                                               caplog):
    monkeypatch.setattr(compiled, "LIBRARY", str(tmp_path / "libcosimloop.so"))
    cosim = CoSimulation(SPLIT, fmu_dir=test_fmus, step=0.01)
    with caplog.at_level(logging.WARNING, logger="cosim.algorithm"):
        cosim.run(open_loop(0.1))
    assert cosim.timing["loop"] == "python"
    assert "libcosimloop.so is not built (run `make`); running the Python loop" in caplog.text


def test_a_library_built_from_another_loop_c_is_refused(tmp_path):
    source = tmp_path / "other.c"
    source.write_text("#include <stddef.h>\n"
                      "void cosim_layout(size_t s[7]) { for (int k = 0; k < 7; k++) s[k] = 8; }\n")
    library = tmp_path / "libother.so"
    subprocess.run(["cc", "-shared", "-fPIC", "-o", str(library), str(source)], check=True)
    lib, why = compiled.library(str(library))
    assert lib is None and "was built from another cosim/loop.c (run `make`)" in why


@needs_loop
def test_progress_is_reported_between_calls_into_the_compiled_loop(test_fmus, monkeypatch):
    monkeypatch.setattr(compiled, "CHUNK", 30)
    monkeypatch.setattr(compiled, "PROGRESS_EVERY", -1.0)
    seen = []
    CoSimulation(SPLIT, fmu_dir=test_fmus, step=0.01).run(open_loop(1.0),
                                                         lambda t, d: seen.append((t, d)))
    assert [d for _, d in seen] == [1.0] * 4
    assert np.allclose([t for t, _ in seen], [0.3, 0.6, 0.9, 1.0], rtol=0, atol=1e-12)


@pytest.mark.slow
@needs_loop
@needs_fmus
def test_the_command_line_runs_either_loop_with_the_same_results(tmp_path):
    scenario = tmp_path / "short.toml"
    scenario.write_text("duration = 12.0\n[speed]\ntime = [0.0, 8.0]\nkmh = [70.0, 50.0]\n")
    csv = {}
    for loop in LOOPS:
        out = tmp_path / loop
        result = subprocess.run([sys.executable, os.path.join(ROOT, "cosim", "run.py"),
                                 "--transmission", "cvt", "--scenario", str(scenario),
                                 "--loop", loop, "--out", str(out)],
                                capture_output=True, text=True, cwd=ROOT)
        assert result.returncode == 0 and "note:" not in result.stderr, result.stderr
        csv[loop] = (out / "short-cvt" / "short-cvt.csv").read_text()
    assert csv["compiled"] == csv["python"]


def test_target_and_throttle_schedules():
    ramp = scenarios.parse({"duration": 20.0, "speed": {"time": [0.0, 10.0], "kmh": [0.0, 50.0],
                                                        "interpolation": "linear"}}, "<t>", "t")
    assert list(ramp.target_schedule([0.0, 4.0, 10.0, 15.0])) == [0.0, 20.0, 50.0, 50.0]
    held = ramp.with_changes(interpolation="step")
    assert list(held.target_schedule([0.0, 9.99, 10.0, 15.0])) == [0.0, 0.0, 50.0, 50.0]
    throttle = open_loop(5.0, time=[0.0, 1.0], percent=[30.0, 60.0])
    assert list(throttle.throttle_schedule([0.0, 0.99, 1.0, 4.0])) == [30.0, 30.0, 60.0, 60.0]
    assert ramp.target_kmh(4.0) == 20.0 and throttle.throttle_percent(2.0) == 60.0
