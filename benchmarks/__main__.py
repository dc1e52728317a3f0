"""make bench: timing figures of the FMUs `make fmus` built (and of the exporter building them).

Per FMU: the exporter's build time, the cost of one derivative evaluation (Model Exchange:
fmi2SetContinuousStates + fmi2GetDerivatives, timed in C by benchmarks/fmu_timing.c so that
no importer's overhead is counted) and of one fmi2DoStep at 10 ms (Co-Simulation, default
solver).  Targets from the exporter issue: build < 5 s, derivative evaluation < 2 us.
Then (benchmarks/vehicle.py) the wall time of the 100 s full-throttle test with each
whole-vehicle FMU, in Co-Simulation at 10 ms and in Model Exchange with CVode; the
co-simulation figures (benchmarks/cosim.py); the coupling error with the inputs held and
with linear extrapolation (benchmarks/extrapolation.py); a long run's output (benchmarks/output.py); the
integrators side by side on closed forms and on the CVT (benchmarks/integrators.py); and the
parameter sweep on 1 and 2 Dask workers (benchmarks/sweep.py); and the load time and peak memory
of a study of a million design points (benchmarks/sweep_load.py).
"""
from __future__ import annotations

import glob
import os
import subprocess
import sys
import tempfile
import time
import zipfile

from fmpy import read_model_description

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FMU_DIR = os.path.join(ROOT, "build", "fmus")
HEADERS = os.path.join(ROOT, "fmus", "runtime", "fmi2")


def fmu_classes() -> dict:
    """{file stem: Modelica class} from the Makefile's FMU_MODELS list."""
    text = open(os.path.join(ROOT, "Makefile")).read()
    block = text.split("FMU_MODELS :=", 1)[1].split("\n\n", 1)[0]
    pairs = [w for w in block.replace("\\", " ").split() if "=" in w]
    return dict(p.split("=", 1) for p in pairs)


def timing_driver(work: str) -> str:
    exe = os.path.join(work, "fmu_timing")
    subprocess.run(["cc", "-O2", "-std=c99", "-I", HEADERS, "-o", exe,
                    os.path.join(ROOT, "benchmarks", "fmu_timing.c"), "-ldl"], check=True)
    return exe


def time_fmu(exe: str, fmu: str, work: str) -> tuple:
    """(ns per derivative evaluation, us per doStep at 10 ms)."""
    description = read_model_description(fmu)
    unzipped = os.path.join(work, os.path.basename(fmu) + ".unzipped")
    with zipfile.ZipFile(fmu) as z:
        z.extractall(unzipped)
    n_states = len(description.derivatives)
    out = subprocess.run([exe, unzipped, description.modelExchange.modelIdentifier,
                          description.guid, str(n_states), "200000", "10000", "0.01"],
                         capture_output=True, text=True)
    if out.returncode != 0:
        return None, None, out.stderr.strip().splitlines()[-1:] or ["failed"]
    figures = dict(line.split() for line in out.stdout.splitlines())
    return float(figures["derivatives"]), float(figures["dostep"]), None


def main() -> int:
    classes = fmu_classes()
    fmus = sorted(glob.glob(os.path.join(FMU_DIR, "*.fmu")))
    if not fmus:
        print("no FMUs: run `make fmus` first", file=sys.stderr)
        return 1
    with tempfile.TemporaryDirectory() as work:
        exe = timing_driver(work)
        print(f"{'FMU':<12} {'build [s]':>9} {'derivatives [us]':>17} {'doStep 10 ms [us]':>18}")
        for fmu in fmus:
            stem = os.path.splitext(os.path.basename(fmu))[0]
            started = time.perf_counter()
            package = os.path.join("modelica", classes[stem].split(".")[0])   # as the Makefile
            subprocess.run([sys.executable, "-m", "fmus", "build", package,
                            classes[stem], "-o", os.path.join(work, stem + ".fmu")],
                           cwd=ROOT, check=True, capture_output=True)
            build = time.perf_counter() - started
            ns, us, error = time_fmu(exe, fmu, work)
            if error:
                print(f"{stem:<12} {build:9.2f}   timing failed: {error[0]}")
                continue
            evaluation = "no states" if ns != ns else f"{ns / 1000:.3f}"
            print(f"{stem:<12} {build:9.2f} {evaluation:>17} {us:18.2f}")
    from benchmarks import cosim, extrapolation, integrators, output, sweep, sweep_load, vehicle
    vehicle.main()
    cosim.main()
    extrapolation.main()
    output.main()
    integrators.main()
    sweep.main()
    sweep_load.main()
    return 0


if __name__ == "__main__":
    sys.exit(main())
