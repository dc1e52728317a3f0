"""Helpers of the sweep tests: short scenarios and study files written to a directory, the
sweep CLI run as a subprocess, a results table read back with the csv module alone."""
from __future__ import annotations

import csv
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FMU_DIR = os.path.join(ROOT, "build", "fmus")


def write_scenario(directory, duration=10.0, name="short") -> str:
    """A speed-control scenario of `duration` s (60 km/h, then 40 km/h from 6 s); its path."""
    path = os.path.join(directory, f"{name}.toml")
    with open(path, "w") as f:
        f.write(f'description = "short speed-control test"\nduration = {duration}\n'
                'surface = "dry"\ngrade = 0.0\n\n[speed]\ntime = [0.0, 6.0]\nkmh = [60.0, 40.0]\n\n'
                "[controller]\nkp = 25.0\nki = 0.5\nkd = 0.0\n")
    return path


def write_cycle_scenario(directory, duration=120.0, name="udds-short") -> str:
    """The first `duration` s of the UDDS, driven by the cycle driver on a dry flat road; its
    path."""
    path = os.path.join(directory, f"{name}.toml")
    with open(path, "w") as f:
        f.write(f'description = "the start of the UDDS"\nduration = {duration}\nsurface = "dry"\n'
                'grade = 0.0\n\n[cycle]\nname = "udds"\n')
    return path


def write_study(directory, body: str, name="study", duration=10.0, scenario="short.toml") -> str:
    """A study file of the short scenario (written beside it) as its base scenario (none
    named with scenario=None); body: the rest of the file (systems, [factors], ...).  Returns
    its path."""
    write_scenario(directory, duration)
    path = os.path.join(directory, f"{name}.toml")
    with open(path, "w") as f:
        f.write((f'scenario = "{scenario}"\n' if scenario else "") + body)
    return path


def sweep_command(*args) -> list:
    return [sys.executable, "-m", "cosim.sweep", *args]


def run_sweep(*args, timeout=240) -> subprocess.CompletedProcess:
    return subprocess.run(sweep_command(*args), capture_output=True, text=True, timeout=timeout,
                          cwd=ROOT)


def read_table(path) -> list:
    """The rows of a results table as {column: text}."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def data_rows(path) -> int:
    """Complete data lines of a table being written (0 while it has no header)."""
    try:
        with open(path, "rb") as f:
            content = f.read()
    except FileNotFoundError:
        return 0
    return max(content.count(b"\n") - 1, 0)


CRASHING_MASS = 2500.0


def run_cases_crashing(tasks, plugin):
    """cosim.sweep.worker.run_cases, but the worker process dies (os._exit) in a batch holding a
    case of vehicle.chassis.m = CRASHING_MASS, as in a case that crashes its FMU."""
    from cosim.sweep.worker import run_cases
    if any(task.parameters.get("vehicle.chassis.m") == CRASHING_MASS for task in tasks):
        os._exit(70)
    return run_cases(tasks, plugin)
