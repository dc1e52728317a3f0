"""Co-simulation figures for `make bench`: the speed-control test's wall time and real-time
factor, the master's own overhead per macro step (trivial FMUs), and our master against
libcosim on the same FMUs and step, measured side by side in one run."""
from __future__ import annotations

import os
import tempfile
import time

from fmpy import read_model_description

from cosim import scenario as scenarios
from cosim.master import FMU_DIR, ROOT, CoSimulation, System, load_systems
from fmus.build import build_fmu


def speed_control():
    """Rows (transmission, step, wall s, real-time factor, loop s) of the 150 s test."""
    systems, sc = load_systems(), scenarios.load("speed-control")
    rows = []
    for transmission in ("at", "cvt"):
        for h in (0.01, 0.001):
            cosim = CoSimulation(systems[transmission], step=h)
            started = time.perf_counter()
            cosim.run(sc)
            wall = time.perf_counter() - started
            rows.append((transmission, h, wall, sc.duration / wall, cosim.timing["steps_s"]))
    return rows


def trivial_system(directory):
    models = os.path.join(ROOT, "tests", "models", "CosimTests.mo")
    path = os.path.join(directory, "PassThrough.fmu")
    build_fmu(models, "CosimTests.PassThrough", path)
    return System(name="trivial", description="three pass-through FMUs in a ring",
                  instances=[("a", "PassThrough"), ("b", "PassThrough"), ("c", "PassThrough")],
                  connections=[("a.y", "b.u"), ("b.y", "c.u"), ("c.y", "a.u")],
                  signals={"y": "c.y"})


def libcosim_run(fmu_dir, system, step, steps, initial_reals=()):
    """Wall time of libcosim stepping `system` (connections as in System)."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_step_size(step_size=int(round(step * 1e9)))
    index, vrs = {}, {}
    for instance, stem in system.instances:
        path = os.path.join(fmu_dir, stem + ".fmu")
        index[instance] = execution.add_local_slave(CosimLocalSlave(fmu_path=path, instance_name=instance))
        vrs[instance] = {v.name: v.valueReference for v in read_model_description(path).modelVariables}
    for source, destination in system.connections:
        (si, sv), (di, dv) = source.split(".", 1), destination.split(".", 1)
        execution.connect_real_variables(index[si], vrs[si][sv], index[di], vrs[di][dv])
    for port, value in initial_reals:
        instance, variable = port.split(".", 1)
        execution.real_initial_value(index[instance], vrs[instance][variable], value)
    started = time.perf_counter()
    execution.step(steps)
    return time.perf_counter() - started


def open_loop(duration, percent):
    return scenarios.parse({"duration": duration, "throttle": {"time": [0.0], "percent": [percent]}},
                           "<bench>", "bench")


def main():
    print("\nCo-simulation, 150 s speed-control test (wall time incl. loading the FMUs):")
    print(f"{'system':<8} {'step [s]':>8} {'wall [s]':>9} {'real time x':>12} {'loop [s]':>9}")
    for transmission, h, wall, factor, loop in speed_control():
        print(f"{transmission:<8} {h:8.3f} {wall:9.2f} {factor:12.0f} {loop:9.2f}")
    print("  target: >= 300x real time at 0.01 s")

    steps = 15000
    with tempfile.TemporaryDirectory() as work:
        system = trivial_system(work)
        cosim = CoSimulation(system, fmu_dir=work, step=0.01)
        cosim.run(open_loop(steps * 0.01, 0.0))
        ours = cosim.timing["steps_s"] / steps * 1e6
        theirs = libcosim_run(work, system, 0.01, steps) / steps * 1e6
    print(f"\nMaster overhead, three trivial FMUs, {steps} macro steps: "
          f"{ours:.1f} us per macro step (target <= 10); libcosim {theirs:.1f} us")

    systems = load_systems()
    at = systems["at"]
    duration, h = 100.0, 0.01
    cosim = CoSimulation(at, step=h)
    started = time.perf_counter()
    result = cosim.run(open_loop(duration, 100.0))
    ours_total = time.perf_counter() - started
    ours_loop = cosim.timing["steps_s"]
    theirs = libcosim_run(FMU_DIR, at, h, int(round(duration / h)),
                          [("engine.throttle", 1.0), ("transmission.throttle", 1.0)])
    print(f"\nFull-throttle test, AT co-simulation, 100 s at 10 ms, same FMUs, one run:")
    print(f"  our master: {ours_loop:.3f} s stepping ({ours_total:.3f} s with loading); "
          f"libcosim: {theirs:.3f} s stepping; ratio ours/libcosim = {ours_loop / theirs:.2f} "
          "(target <= 0.5)")
    print(f"  (top speed reached by our run: {result['v'].max() * 3.6:.1f} km/h)")
