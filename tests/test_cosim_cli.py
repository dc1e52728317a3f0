"""Hostile input to the co-simulation command line (`cosim/run.py`): non-finite numbers in a
scenario, result sets that must stay whole (a failed, interrupted, killed or concurrent run),
arguments and files that used to end in a traceback, a macro step the coupling cannot take,
a Python without the project's packages, and the modes of the files written."""
import fcntl
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from conftest import ROOT, run_with_read_only
from test_cosim import needs_fmus, read_csv, run_cli

from cosim import plausibility
from cosim import scenario as scenarios
from cosim.algorithm import CoSimulation
from cosim.system import load_systems

RUN = os.path.join(ROOT, "cosim", "run.py")


def scenario_file(directory, target_kmh=70.0, duration=6.0, name="short"):
    os.makedirs(directory, exist_ok=True)
    path = os.path.join(directory, f"{name}.toml")
    with open(path, "w") as f:
        f.write(f"description = 'target {target_kmh:g} km/h'\nduration = {duration}\n"
                f"[speed]\ntime = [0.0]\nkmh = [{target_kmh}]\n")
    return path


def assert_error_line(result, code, *texts):
    """Exit status `code`, no traceback, an error line on stderr ('error: ...', or argparse's
    'prog: error: ...') and the texts in stderr."""
    assert result.returncode == code, result.stderr
    assert "Traceback" not in result.stderr
    assert any(line.startswith("error: ") or ": error: " in line
               for line in result.stderr.splitlines()), result.stderr
    for text in texts:
        assert text in result.stderr, result.stderr


def snapshot(out):
    """{relative path: bytes} of the visible files under out (hidden ones are the machinery's)."""
    found = {}
    for directory, dirs, files in os.walk(out):
        dirs[:] = [d for d in dirs if not d.startswith(".")]
        for f in files:
            if not f.startswith("."):
                path = os.path.join(directory, f)
                with open(path, "rb") as data:
                    found[os.path.relpath(path, out)] = data.read()
    return found


def hidden(out):
    return sorted(e for e in os.listdir(out) if e.startswith("."))


def start(*args):
    return subprocess.Popen([sys.executable, RUN, *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=ROOT)


def wait_for_new_file(out, name, since, process, timeout=120.0):
    """Waits until a file `name` newer than `since` exists anywhere under out (the run has
    written part of its set), or fails if the process ends first."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for directory, _, files in os.walk(out):
            if name in files and os.stat(os.path.join(directory, name)).st_mtime_ns > since:
                return
        assert process.poll() is None, "the run ended before writing " + name
        time.sleep(0.005)
    raise AssertionError(f"no new {name} in {out}")


# ---- item 12: non-finite numbers in a scenario ----

@pytest.mark.slow
@pytest.mark.parametrize("text,key", [
    ("duration = nan\n[speed]\ntime = [0]\nkmh = [50]\n", "'duration'"),
    ("duration = 10\ngrade = nan\n[speed]\ntime = [0]\nkmh = [50]\n", "'grade'"),
    ("duration = 10\n[speed]\ntime = [0, nan]\nkmh = [50, 60]\n", "'speed.time'"),
    ("duration = 10\n[speed]\ntime = [0]\nkmh = [nan]\n", "'speed.kmh'"),
    ("duration = 10\n[throttle]\ntime = [0]\npercent = [nan]\n", "'throttle.percent'"),
    ("duration = 10\n[speed]\ntime = [0]\nkmh = [50]\n[controller]\nkp = nan\n", "'controller.kp'"),
    ("duration = 10\n[speed]\ntime = [0]\nkmh = [50]\n[controller]\nki = -inf\n", "'controller.ki'"),
])
def test_a_non_finite_number_in_a_scenario_is_rejected_naming_file_and_key(tmp_path, text, key):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(scenarios.ScenarioError) as info:
        scenarios.load(str(path))
    assert f"{path}: {key}: must be a finite number" in str(info.value)
    if key == "'speed.kmh'":      # and the command line refuses to run it
        result = run_cli("--transmission", "at", "--scenario", str(path), "--out", str(tmp_path / "out"))
        assert_error_line(result, 2, f"{path}: {key}: must be a finite number")
        assert not (tmp_path / "out").exists()


# ---- item 13: result sets whole or not at all ----

@pytest.mark.slow
@needs_fmus
def test_a_run_that_fails_while_writing_leaves_the_previous_set(tmp_path, monkeypatch, capsys):
    from cosim import plots, run
    out = str(tmp_path / "out")
    assert run.main(["--transmission", "at", "--scenario", scenario_file(tmp_path / "a", 70.0),
                     "--out", out]) == 0
    before = snapshot(out)

    def disk_full(*args, **kwargs):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(plots, "plot_runs", disk_full)   # the last file of the set
    capsys.readouterr()
    assert run.main(["--transmission", "at", "--scenario", scenario_file(tmp_path / "b", 50.0),
                     "--out", out]) == 1
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        f"error: cannot write the results in {out}: No space left on device")
    assert snapshot(out) == before and hidden(out) == []


@pytest.mark.slow
@needs_fmus
@pytest.mark.parametrize("how", ["SIGINT", "SIGKILL"])
def test_a_run_interrupted_while_writing_leaves_the_previous_set(tmp_path, how):
    out = str(tmp_path / "out")
    assert run_cli("--transmission", "at", "--scenario", scenario_file(tmp_path / "a", 70.0),
                   "--out", out).returncode == 0
    before = snapshot(out)
    since = time.time_ns()
    process = start("--transmission", "at", "--scenario", scenario_file(tmp_path / "b", 50.0),
                    "--out", out)
    wait_for_new_file(out, "short-at.csv", since, process)
    process.send_signal(getattr(signal, how))
    _, stderr = process.communicate(timeout=60)
    assert snapshot(out) == before
    if how == "SIGINT":
        assert process.returncode == 130 and "Traceback" not in stderr, stderr
        assert stderr.strip().splitlines()[-1].startswith("error: interrupted; nothing written")
        assert hidden(out) == []
    else:   # the killed run's staging directory is left; the next run removes it
        assert process.returncode == -signal.SIGKILL and hidden(out)
        assert run_cli("--transmission", "at", "--scenario", scenario_file(tmp_path / "b", 50.0),
                       "--out", out).returncode == 0
        assert hidden(out) == [] and snapshot(out) != before


@pytest.mark.slow
@needs_fmus
def test_a_run_waits_for_the_lock_of_its_output_directory(tmp_path):
    """While another process holds the directory's lock the run neither cleans up nor publishes;
    it says it waits, and publishes once the lock is free."""
    out = tmp_path / "out"
    out.mkdir()
    lock = os.open(out, os.O_RDONLY)
    fcntl.flock(lock, fcntl.LOCK_EX)
    process = start("--transmission", "at", "--scenario", scenario_file(tmp_path / "a"),
                    "--out", str(out))
    try:
        line = process.stderr.readline()
        assert line.startswith(f"waiting for another run writing to {out}"), line
        assert snapshot(out) == {} and process.poll() is None
    finally:
        os.close(lock)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 0, stderr
    assert sorted(snapshot(out)) == [f"short-at/short-at.{e}" for e in ("csv", "json", "md", "png")]


@pytest.mark.slow
@needs_fmus
def test_concurrent_runs_into_one_directory_never_mix_their_files(tmp_path):
    out = str(tmp_path / "out")
    runs = [start("--transmission", "at", "--scenario", scenario_file(tmp_path / f"{k}", kmh),
                  "--out", out) for k, kmh in enumerate((70.0, 50.0))]
    for process in runs:
        _, stderr = process.communicate(timeout=180)
        assert process.returncode == 0, stderr
    header, data = read_csv(os.path.join(out, "short-at", "short-at.csv"))
    target = data[0, header.index("v_ref [km/h]")]
    summary = json.load(open(os.path.join(out, "short-at", "short-at.json")))
    text = open(os.path.join(out, "short-at", "short-at.md")).read()
    assert f"target {target:g} km/h" in text
    assert summary["max_speed_kmh"] == pytest.approx(np.max(data[:, header.index("v [m/s]")]) * 3.6,
                                                     rel=1e-8)
    assert hidden(out) == []


@pytest.mark.parametrize("exchange", ["renameat2", "two renames"])
def test_publish_replaces_a_set_whole_and_nothing_else(tmp_path, monkeypatch, exchange):
    """The result set API itself, with the atomic exchange and with the fallback where the
    system has none: the new set replaces the old one whole, a directory that is not a result
    set is never replaced, and a failing block leaves the old set."""
    from cosim import results
    if exchange == "two renames":
        def missing(a, b):
            raise OSError(results.errno.ENOSYS, "no renameat2")
        monkeypatch.setattr(results, "_exchange", missing)
    for run in ("first", "second"):
        with results.publish(str(tmp_path), "set") as staging:
            with open(os.path.join(staging, f"{run}.txt"), "w") as f:
                f.write(run)
    assert snapshot(tmp_path) == {"set/second.txt": b"second"} and hidden(tmp_path) == []
    with pytest.raises(RuntimeError), results.publish(str(tmp_path), "set") as staging:
        with open(os.path.join(staging, "third.txt"), "w") as f:
            f.write("third")
        raise RuntimeError("the run failed")
    assert snapshot(tmp_path) == {"set/second.txt": b"second"} and hidden(tmp_path) == []
    (tmp_path / "mine").mkdir()
    with pytest.raises(results.ResultsError, match="is not a result set"):
        with results.publish(str(tmp_path), "mine"):
            pass
    assert list((tmp_path / "mine").iterdir()) == []


# ---- item 14: no tracebacks ----

@pytest.mark.slow
@pytest.mark.parametrize("content,said", [
    (b"duration = inf\n[speed]\ntime = [0]\nkmh = [50]\n", "'duration': must be a finite number"),
    (b"duration = 1e400\n[speed]\ntime = [0]\nkmh = [50]\n", "'duration': must be a finite number"),
    (b"duration = 10\nsurface = ['dry']\n[speed]\ntime = [0]\nkmh = [50]\n",
     "'surface': ['dry'] is not one of dry, wet, snow, ice"),
    ("description = 'caf\xe9'\nduration = 10\n[speed]\ntime = [0]\nkmh = [50]\n".encode("latin-1"),
     "not UTF-8 text"),
    (None, "is a directory, not a scenario file"),
])
def test_a_bad_scenario_file_is_an_error_line(tmp_path, content, said):
    path = tmp_path / "bad.toml"
    if content is None:
        path.mkdir()
    else:
        path.write_bytes(content)
    result = run_cli("--transmission", "at", "--scenario", str(path), "--out", str(tmp_path / "out"))
    assert_error_line(result, 2, str(path), said)


@pytest.mark.slow
def test_a_step_too_small_for_memory_is_an_error_line(tmp_path):
    result = run_cli("--transmission", "at", "--step", "1e-300", "--out", str(tmp_path))
    assert_error_line(result, 2,
                      "--step 1e-300 s makes 1.5e+302 macro steps", "at most 1000000")


@pytest.mark.slow
@pytest.mark.parametrize("where", ["a file", "read-only"])
def test_an_output_that_cannot_be_written_is_found_before_the_run(tmp_path, where):
    """With no FMUs to load, a run that started would end in 'run make fmus' (exit 1); the
    output is looked at first (exit 2)."""
    fmu_dir = tmp_path / "no-fmus"
    arguments = [sys.executable, RUN, "--transmission", "at", "--fmu-dir", fmu_dir]
    if where == "a file":
        (tmp_path / "out").write_text("not a directory")
        result = run_cli(*map(str, arguments[2:]), "--out", str(tmp_path / "out"))
        assert_error_line(result, 2, f"{tmp_path / 'out'}: not a directory")
    else:
        out = tmp_path / "out"
        out.mkdir()
        result = run_with_read_only(out, arguments + ["--out", out], cwd=ROOT,
                                    env=dict(os.environ, MPLCONFIGDIR=str(tmp_path)))
        assert_error_line(result, 2, f"{out}: cannot write results there")
        assert os.listdir(out) == []
    assert "make fmus" not in result.stderr


@pytest.mark.slow   # an interrupted CLI run (the slow tier's definition, pyproject.toml)
@needs_fmus
def test_interrupting_a_run_is_one_error_line_and_exit_130(tmp_path):
    out = tmp_path / "out"
    # 900 000 macro steps: seconds of work, so that the signal lands while it runs
    process = start("--transmission", "at", "--scenario",
                    scenario_file(tmp_path / "a", duration=900.0), "--step", "0.001",
                    "--out", str(out))
    deadline = time.monotonic() + 120
    while not (out.exists() and hidden(out)) and time.monotonic() < deadline:   # staging made
        time.sleep(0.01)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130 and "Traceback" not in stderr
    errors = [line for line in stderr.splitlines() if line.startswith("error")]
    assert errors == [f"error: interrupted; nothing written (the results in {out} are as they were)"]
    assert os.listdir(out) == []


# ---- item 15: a macro step the coupling cannot take; the physical checks of every run ----

@pytest.mark.slow
def test_a_macro_step_above_the_limit_is_refused(tmp_path):
    result = run_cli("--transmission", "at", "--step", "10", "--out", str(tmp_path))
    assert_error_line(result, 2,
                      "--step 10 s is above 0.2 s, the largest macro step the coupling takes")


@pytest.mark.slow
@needs_fmus
def test_an_implausible_result_is_flagged_and_not_written(tmp_path):
    """At a 10 s macro step the vehicle reaches 257 km/h, above the speed at which drag alone
    takes the engine's power, and its body gets more energy than the engine gave."""
    out = tmp_path / "out"
    result = run_cli("--transmission", "at", "--step", "10", "--allow-large-step", "--out", str(out))
    assert_error_line(result, 3, "not physically plausible; nothing written",
                      "more energy than the engine gave", "at which drag and grade take the engine's")
    assert os.listdir(out) == []


@pytest.mark.slow     # an end-to-end run (a whole run or a CLI process)
@needs_fmus
def test_a_run_reports_its_physical_checks(tmp_path):
    result = run_cli("--transmission", "cvt", "--scenario", scenario_file(tmp_path / "a"),
                     "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    checks = json.load(open(tmp_path / "short-cvt" / "short-cvt.json"))["plausibility"]
    assert checks["passed"] and len(checks["bonds"]) == 2
    assert all(b["relative"] < 1e-3 for b in checks["bonds"])
    assert 0.3 < checks["vehicle"]["body_share"] < 1.0
    assert "| passed | yes |" in (tmp_path / "short-cvt" / "short-cvt.md").read_text()


@pytest.mark.slow
@needs_fmus
def test_the_energy_residual_of_the_coupling_is_first_order_in_the_step():
    """Inputs held over the macro step: the energy the coupling creates halves with the step."""
    scenario = scenarios.parse({"duration": 10.0, "throttle": {"time": [0.0], "percent": [100.0]}},
                     "<test>", "full")
    residuals = []
    for h in (0.02, 0.01):
        cosim = CoSimulation(load_systems()["at"], step=h)
        result = cosim.run(scenario)
        bonds = plausibility.bond_energies(result, cosim.bonds, cosim.system.instances, False, h)
        residuals.append([b["residual_J"] for b in bonds])
    ratios = np.array(residuals[0]) / np.array(residuals[1])
    assert np.all((ratios > 1.8) & (ratios < 2.2)), residuals


@pytest.mark.slow
def test_the_vehicle_checks_against_a_closed_form_run():
    """A body driven at constant power P against drag alone, m v dv/dt = P - c v^3: its energy
    is the engine's work (a share of 1, no excess), it stays below (P/c)^(1/3); the same run
    with the speed doubled breaks both."""
    body = {"mass": 2000.0, "area": 3.0, "drag_coefficient": 0.3, "air_density": 1.2,
            "gravity": 9.81}
    c = 0.5 * 1.2 * 0.3 * 3.0
    power = 80e3
    t = np.linspace(0.0, 200.0, 20001)
    v = np.empty_like(t)
    v[0] = 0.0
    for k in range(len(t) - 1):          # RK4 on the energy equation in terms of E = m v^2 / 2
        def f(e):
            speed = np.sqrt(2 * max(e, 0.0) / body["mass"])
            return power - c * speed ** 3
        e, dt = 0.5 * body["mass"] * v[k] ** 2, t[1] - t[0]
        k1 = f(e)
        k2 = f(e + 0.5 * dt * k1)
        k3 = f(e + 0.5 * dt * k2)
        k4 = f(e + dt * k3)
        v[k + 1] = np.sqrt(2 * (e + dt * (k1 + 2 * k2 + 2 * k3 + k4) / 6) / body["mass"])
    x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    run = {"time": t, "v": v, "x": x, "tau_engine": np.full_like(t, power / 100.0),
           "w_engine": np.full_like(t, 100.0)}
    audit = plausibility.vehicle_audit(run, body, 0.0)
    assert audit["body_share"] == pytest.approx(1.0, abs=1e-6)
    assert audit["audit_passed"] and audit["speed_passed"]
    assert audit["power_limited_speed_kmh"] == pytest.approx((power / c) ** (1 / 3) * 3.6, rel=1e-9)
    fast = dict(run, v=2 * v, x=2 * x)
    audit = plausibility.vehicle_audit(fast, body, 0.0)
    assert not audit["audit_passed"] and not audit["speed_passed"]


# ---- item 16: a Python without the project's packages ----

def python_without_packages():
    """The interpreter the venv was made from, without its site-packages (-S) or environment (-I)."""
    return [os.path.realpath(sys.executable), "-I", "-S"]


@pytest.mark.slow
def test_run_py_under_a_python_without_numpy_runs_again_under_the_venv():
    result = subprocess.run(python_without_packages() + [RUN, "--help"], capture_output=True,
                            text=True, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    assert "--transmission" in result.stdout


def test_run_py_without_a_venv_says_to_make_one(tmp_path):
    shutil.copytree(os.path.join(ROOT, "cosim"), tmp_path / "cosim")
    result = subprocess.run(python_without_packages() + [str(tmp_path / "cosim" / "run.py"), "--help"],
                            capture_output=True, text=True, cwd=tmp_path)
    assert_error_line(result, 2, "run `make venv`")
    assert len(result.stderr.strip().splitlines()) == 1


# ---- item 17: file modes ----

@pytest.mark.slow
@needs_fmus
@pytest.mark.parametrize("umask,mode,directory_mode", [(0o022, 0o644, 0o755), (0o027, 0o640, 0o750)])
def test_results_have_the_usual_mode(tmp_path, umask, mode, directory_mode):
    result = subprocess.run([sys.executable, RUN, "--transmission", "at", "--scenario",
                             scenario_file(tmp_path / "a"), "--out", str(tmp_path / "out")],
                            capture_output=True, text=True, cwd=ROOT, umask=umask)
    assert result.returncode == 0, result.stderr
    directory = tmp_path / "out" / "short-at"
    assert oct(os.stat(directory).st_mode & 0o777) == oct(directory_mode)
    for f in directory.iterdir():
        assert oct(os.stat(f).st_mode & 0o777) == oct(mode), f.name
