"""The Co-Simulation integrators side by side, for `make bench` (docs/integrators.md):

- on the closed forms of tests/models/ConvergenceTests.mo (tests/test_convergence.py): the
  largest error of each adaptive solver.method at rtol 1e-4, 1e-6, 1e-8 and its slope per
  decade, the fixed-step ones at solver.step 10, 5, 2.5 ms and their order;
- on the CVT FMU in the 150 s speed-control run at 10 ms (the cvt system, everything else as
  `make run` has it): Rosenbrock23 at the default tolerance 1e-6 against Rodas4 at 1e-6 ... 1e-3,
  per macro step the CVT's integration steps (and rejected ones), model evaluations and
  Jacobians (its logInfo work counters), the CVT's fmi2DoStep time (a profiled run, best of
  REPEATS) and the system's stepping time, and the error of the vehicle speed, fuel and ratio
  against a reference run whose CVT integrates at rtol 1e-10 (Rodas4) - the same macro steps and
  the same other FMUs, so that the difference is the CVT integrator's alone.  A second
  reference, Rosenbrock23 at 1e-9, shows how far the reference itself is from the limit.
"""
from __future__ import annotations

import importlib.util
import math
import os
import tempfile

import numpy as np

from benchmarks.cosim import COUNTERS, REPEATS, WORK, CountingCoSimulation
from cosim import scenario as scenarios
from cosim.algorithm import CoSimulation
from cosim.system import ROOT, load_systems
from fmus.cache import build_cached
from fmus.settings import SOLVER_METHODS

METHOD = {m.short: m.number for m in SOLVER_METHODS}
# the CVT's instance in the cvt system
CVT = next(name for name, source in load_systems()["cvt"].instances if source == "CVT")
SIGNALS = ("v", "fuel_mass", "ratio")
CASES = [("Rosenbrock23", 1e-6), ("Rodas4", 1e-6), ("Rodas4", 1e-5), ("Rodas4", 1e-4),
         ("Rodas4", 1e-3)]
REFERENCES = [("Rodas4", 1e-10), ("Rosenbrock23", 1e-9)]


class _Tolerance:
    """A co-simulation whose CVT gets the relative tolerance `tolerance` in
    fmi2SetupExperiment (the master passes none: the FMU's default, 1e-6)."""

    def __init__(self, system, tolerance=None, **options):
        super().__init__(system, **options)
        self.tolerance = tolerance

    def _load(self):
        super()._load()
        if self.tolerance is not None:
            fmu = self.slaves[CVT].fmu
            setup = fmu.setupExperiment
            fmu.setupExperiment = lambda **kw: setup(tolerance=self.tolerance, **kw)


class TolerantCoSimulation(_Tolerance, CoSimulation):
    pass


class TolerantCountingCoSimulation(_Tolerance, CountingCoSimulation):
    pass


def _options(method):
    return dict(step=0.01, parameters={f"{CVT}.solver.method": METHOD[method]})


def cvt_case(system, sc, method, tolerance):
    """{figure: value} of one integrator setting of the CVT (see the module's docstring)."""
    options = _options(method)
    stepping, do_step, result = [], [], None
    for _ in range(REPEATS):
        run = TolerantCoSimulation(system, tolerance, **options)
        result = run.run(sc)
        stepping.append(run.timing["steps_s"])
        profiled = TolerantCoSimulation(system, tolerance, profile=True, **options)
        profiled.run(sc)
        n = profiled.timing["macro_steps"]
        do_step.append(profiled.timing["calls_s"][(CVT, "fmi2DoStep")] / n * 1e6)
    counting = TolerantCountingCoSimulation(system, tolerance, **options)
    counting.run(sc)
    last = next(m for m in map(WORK.search, reversed(counting.logs[CVT])) if m)
    n = counting.timing["macro_steps"]
    work = {k: int(v) / n for k, v in zip(COUNTERS, last.groups())}
    return {"result": result, "stepping": min(stepping), "doStep": min(do_step), **work}


def cvt_speed_control():
    systems, sc = load_systems(), scenarios.load("speed-control")
    system = systems["cvt"]
    print("\nIntegrators on the CVT FMU, 150 s speed-control run at 10 ms (cvt system), per "
          "macro step: the CVT's steps (+ rejected), model evaluations and Jacobians,\nits "
          f"fmi2DoStep time and the system's stepping time (best of {REPEATS}); the largest "
          "error of v [m/s], fuel_mass [kg] and ratio against the run whose CVT\nintegrates "
          "with Rodas4 at rtol 1e-10 (all else equal).")
    references = [TolerantCoSimulation(system, tol, **_options(m)).run(sc) for m, tol in REFERENCES]
    reference = references[0]

    def errors(result):
        return [float(np.max(np.abs(result[k] - reference[k]))) for k in SIGNALS]

    print(f"  reference check: {REFERENCES[1][0]} at {REFERENCES[1][1]:g} differs by "
          + ", ".join(f"{k} {e:.1e}" for k, e in zip(SIGNALS, errors(references[1]))))
    print(f"  {'method':<13} {'rtol':>6} {'steps':>7} {'rejected':>8} {'evals':>7} "
          f"{'Jacobians':>9} {'doStep [us]':>11} {'stepping [s]':>12} "
          + " ".join(f"{'err ' + k:>12}" for k in SIGNALS))
    rows = []
    for method, tolerance in CASES:
        case = cvt_case(system, sc, method, tolerance)
        rows.append((method, tolerance, case))
        print(f"  {method:<13} {tolerance:6.0e} {case['steps']:7.2f} {case['rejected']:8.3f} "
              f"{case['evaluations']:7.2f} {case['Jacobians']:9.3f} {case['doStep']:11.2f} "
              f"{case['stepping']:12.3f} "
              + " ".join(f"{e:12.2e}" for e in errors(case["result"])))
    base = rows[0][2]
    as_accurate = [(case["doStep"], tolerance) for _, tolerance, case in rows[1:]
                   if all(e <= b for e, b in zip(errors(case["result"]), errors(base["result"])))]
    if as_accurate:
        cost, tolerance = min(as_accurate)
        print(f"  the cheapest Rodas4 as accurate as Rosenbrock23 at 1e-6 in all three: rtol "
              f"{tolerance:g}, its doStep {cost / base['doStep']:.2f}x Rosenbrock23's")
    else:
        print("  no Rodas4 setting here is as accurate as Rosenbrock23 at 1e-6 in all three")
    return rows


def _convergence_module():
    path = os.path.join(ROOT, "tests", "test_convergence.py")
    spec = importlib.util.spec_from_file_location("convergence", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def convergence():
    c = _convergence_module()
    source = os.path.join(ROOT, "tests", "models", "ConvergenceTests.mo")
    print("\nIntegrators on closed forms (tests/models/ConvergenceTests.mo, 5 s, communication "
          "step 0.25 s): largest error at rtol 1e-4, 1e-6, 1e-8 (fixed-step: at solver.step\n"
          "10, 5, 2.5 ms) and the slope per decade (per halving), expected in brackets.")
    with tempfile.TemporaryDirectory() as work:
        for name in ("Smooth", "Backlash", "BacklashKink", "ShaftBacklash", "ShaftBacklashKink"):
            fmu = build_cached(source, f"ConvergenceTests.{name}", os.path.join(work, name + ".fmu"))
            for m in SOLVER_METHODS:
                if m.fixed_step:
                    errors = c.cs_errors(fmu, name, m.number, steps=c.STEPS)
                    slopes, expected = c.slopes(errors, 2), c.STEP_ORDER[m.number]
                else:
                    errors = c.cs_errors(fmu, name, m.number, tolerances=c.TOLERANCES)
                    slopes, expected = c.slopes(errors, 100), c.TOLERANCE_SLOPE[m.number]
                print(f"  {name:<17} {m.short:<28} "
                      + " ".join(f"{e:9.2e}" for e in errors) + "   slopes "
                      + " ".join(f"{s:5.2f}" for s in slopes) + f"  ({expected:.2f})"
                      + ("" if all(math.isfinite(s) for s in slopes) else "  (not finite)"))


def main():
    convergence()
    cvt_speed_control()


if __name__ == "__main__":
    main()
