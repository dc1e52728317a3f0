"""Loading a study of a million design points (issue 18: "the 1e6-point study loads in <= 30 s
and <= 500 MB"): the load time and the peak memory of `cosim.sweep.load` on a grid of
100 x 100 x 100 levels and on a Latin hypercube of 1e6 samples, over three FMU parameters of
the AT system (one scenario: every point checked at load), and the same two over scenario
fields (a million scenarios: the points of each factor's extremes checked at load, the others
as their cases are made); then the first and the last case, and the rate at which the cases
are made (what a run pays per case, on the client, as it submits them).

Each study is loaded in a subprocess of its own, so that its peak resident memory
(getrusage ru_maxrss, the whole process: the interpreter and the imports included, printed
apart as "imports") is the load's alone.

    python -m benchmarks.sweep_load
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile

from cosim.system import FMU_DIR

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TARGET_S, TARGET_MB = 30.0, 500.0
STUDIES = {
    "grid 100 x 100 x 100, FMU parameters": (
        'systems = ["at"]\n[factors]\n'
        '"vehicle.chassis.m" = { start = 2000.0, stop = 3000.0, num = 100 }\n'
        '"vehicle.chassis.Cd" = { start = 0.3, stop = 0.6, num = 100 }\n'
        '"vehicle.chassis.payload" = { start = 0.0, stop = 990.0, num = 100 }\n'),
    "latin hypercube 1e6, FMU parameters": (
        'systems = ["at"]\n[design]\ntype = "latin-hypercube"\nsamples = 1000000\nseed = 1\n[factors]\n'
        '"vehicle.chassis.m" = { distribution = "uniform", low = 2000.0, high = 3000.0 }\n'
        '"vehicle.chassis.Cd" = { distribution = "normal", mean = 0.45, sd = 0.05, low = 0.3, high = 0.6 }\n'
        '"vehicle.chassis.payload" = { distribution = "uniform", low = 0.0, high = 1000.0 }\n'),
    "grid 100 x 100 x 100, scenario fields": (
        'systems = ["at"]\n[factors]\n'
        '"controller.kp" = { start = 10.0, stop = 40.0, num = 100 }\n'
        '"controller.ki" = { start = 0.1, stop = 1.0, num = 100 }\n'
        'payload = { start = 0.0, stop = 990.0, num = 100 }\n'),
    "latin hypercube 1e6, scenario fields": (
        'systems = ["at"]\n[design]\ntype = "latin-hypercube"\nsamples = 1000000\nseed = 1\n[factors]\n'
        '"controller.kp" = { distribution = "uniform", low = 10.0, high = 40.0 }\n'
        'surface = ["dry", "wet", "snow", "ice"]\n'
        '"vehicle.chassis.m" = { distribution = "uniform", low = 2000.0, high = 3000.0 }\n'),
}

# run in the subprocess: argv[1] the study file; prints one line of JSON
MEASURE = r"""
import json, resource, sys, time
from cosim.sweep import load
def rss():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
imports = rss()
started = time.perf_counter()
study = load(sys.argv[1])
load_s = time.perf_counter() - started
load_mb = rss()
started = time.perf_counter()
first, last = study.cases[0], study.cases[len(study.cases) - 1]
ends_s = time.perf_counter() - started
middle = len(study.cases) // 2
started = time.perf_counter()
made = study.cases[middle:middle + 2000]
rate = len(made) / (time.perf_counter() - started)
print(json.dumps({"cases": len(study.cases), "points": len(study.points), "load_s": load_s,
                  "imports_mb": imports, "load_mb": load_mb, "peak_mb": rss(), "ends_s": ends_s,
                  "rate": rate, "last": last.factors, "first": first.factors}))
"""


def measure(body: str, directory: str) -> dict:
    """The figures of loading the study `body` in a subprocess (MEASURE).  Raises
    RuntimeError with the subprocess's error when it fails."""
    path = os.path.join(directory, "million.toml")
    with open(path, "w") as f:
        f.write(body)
    done = subprocess.run([sys.executable, "-c", MEASURE, path], capture_output=True, text=True,
                          cwd=ROOT, timeout=600)
    if done.returncode != 0:
        raise RuntimeError(done.stderr.strip().splitlines()[-1] if done.stderr.strip() else "failed")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main():
    if not os.path.exists(os.path.join(FMU_DIR, "Vehicle.fmu")):
        print("no FMUs: run `make fmus` first")
        return
    print(f"\nLoading a study of 1e6 design points (target <= {TARGET_S:.0f} s, <= {TARGET_MB:.0f} MB "
          "peak resident memory of the process):")
    with tempfile.TemporaryDirectory() as directory:
        for name, body in STUDIES.items():
            try:
                m = measure(body, directory)
            except (RuntimeError, subprocess.TimeoutExpired) as exc:
                print(f"  {name}: failed: {exc}")
                continue
            verdict = "ok" if m["load_s"] <= TARGET_S and m["peak_mb"] <= TARGET_MB else "OVER TARGET"
            print(f"  {name}: {m['cases']} cases, load {m['load_s']:.2f} s, peak {m['peak_mb']:.0f} MB "
                  f"(imports {m['imports_mb']:.0f} MB) [{verdict}]; first and last case "
                  f"{m['ends_s'] * 1e3:.1f} ms; cases made at {m['rate']:.0f}/s")
            print(f"    last case: {m['last']}")


if __name__ == "__main__":
    main()
