"""Sweep figures for `make bench`: cases per second of the speed-control test (150 s at 10 ms,
AT and CVT alternating, vehicle masses 2400 ... 3400 kg) on a local Dask cluster of 1 and of 2
worker processes, and the sweep machinery's cost per case against running the same cases one
after the other in this process (from FMUs unzipped once, as a worker has them).

The sweep's time is from the first case submitted to the last row written to the table (the
cluster's start is given apart); the machinery's cost per case is split into the time the
worker waits between cases (dispatch, result, table) and the case itself running slower in a
worker process than here.  Targets (issue 10): the machinery's cost
under 5 % of a case's time; 2 workers at least 1.8x the cases per second of one.  The machine's
load average is printed with the figures: on a machine shared with other work, the 2-worker
figure measures the cores left over.

    python -m benchmarks.sweep
"""
from __future__ import annotations

import os
import tempfile
import time

from fmpy import extract

from cosim.master import FMU_DIR
from cosim.sweep import load, run_study
from cosim.sweep.worker import simulate_case

POINTS = 10            # design points; each on AT and CVT: 20 cases


def make_study(directory: str):
    path = os.path.join(directory, "bench.toml")
    with open(path, "w") as f:
        f.write('scenario = "speed-control"\nsystems = ["at", "cvt"]\n[factors]\n'
                f'"vehicle.chassis.m" = {{ start = 2400.0, stop = 3400.0, num = {POINTS} }}\n')
    return load(path)


def in_process(study, directory) -> float:
    """Wall time of the study's cases run one by one here, the FMUs unzipped once before."""
    unzipped = os.path.join(directory, "unzipped")
    for stem, path in study.fmus.items():
        extract(path, os.path.join(unzipped, stem + ".fmu"))
    started = time.perf_counter()
    for case in study.cases:
        row = simulate_case(case.task, unzipped)
        if row["status"] != "ok":
            raise RuntimeError(row["error"])
    return time.perf_counter() - started


def swept(study, directory, workers) -> tuple:
    """(seconds for the cases, seconds to start the cluster, the cases' own wall times on the
    workers summed) of the study on `workers` local worker processes."""
    outcome = run_study(study, out=os.path.join(directory, f"results-{workers}"), workers=workers,
                        progress=False)
    if outcome.ok != len(study.cases):
        raise RuntimeError(f"{outcome.failed} cases failed")
    return (outcome.timing["cases_s"], outcome.timing["cluster_s"],
            sum(row["wall_time_s"] for row in outcome.rows))


def main():
    if not os.path.exists(os.path.join(FMU_DIR, "Vehicle.fmu")):
        print("no FMUs: run `make fmus` first")
        return
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as directory:
        study = make_study(directory)
        n = len(study.cases)
        alone = [in_process(study, directory)]
        one, start_one, busy_one = swept(study, directory, 1)
        two, start_two, _ = swept(study, directory, 2)
        alone.append(in_process(study, directory))
    per_case = sum(alone) / len(alone) / n
    overhead = one / n - per_case
    print(f"\nParameter sweep, {n} cases of the 150 s speed-control test (AT and CVT), "
          f"load average {load_before[0]:.1f} before, {os.getloadavg()[0]:.1f} after "
          f"({os.cpu_count()} cores):")
    print(f"  in this process, one after the other: {per_case * 1e3:.0f} ms per case "
          f"({1 / per_case:.2f} cases/s; runs {alone[0]:.2f} / {alone[1]:.2f} s)")
    print(f"  local cluster, 1 worker:  {n / one:.2f} cases/s (cluster start {start_one:.1f} s)")
    print(f"  local cluster, 2 workers: {n / two:.2f} cases/s (cluster start {start_two:.1f} s); "
          f"{one / two:.2f}x one worker (target >= 1.8)")
    print(f"  sweep machinery per case on 1 worker: {overhead * 1e3:+.1f} ms, "
          f"{100 * overhead / per_case:+.1f} % of a case (target < 5 %)")
    idle = one / n - busy_one / n
    print(f"    of which the worker idle between cases (dispatch, result, table): {idle * 1e3:.1f} ms "
          f"({100 * idle / per_case:.1f} %); the rest is the case itself running slower in the "
          f"worker ({busy_one / n * 1e3:.0f} ms there)")


if __name__ == "__main__":
    main()
