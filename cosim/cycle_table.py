"""The transmissions' fuel table on the standard drive cycles: every shipped cycle for both
vehicle sets, with the lock-up clutch on and off, for the HMMWV's own 4-speed (at4, the
baseline), the paper's 6-speed (at) and the CVT, co-simulated with the cycle driver, and where
the fuel's energy goes in each run (cosim/energy.py).  `make cycles` runs it.

    .venv/bin/python -m cosim.cycle_table [--cycles udds,hwfet,...] [--vehicles paper,hmmwv]
                                          [--step 0.01] [--out results]

Writes the result set `results/cycles/`: cycles.csv and cycles.json (one row per run: the
drive-cycle figures of cosim.summary.cycle_figures and the energy breakdown), cycles.md (the
table with the 6-speed's and the CVT's difference from the 4-speed per cycle, set and lock-up,
and the energy breakdowns), and per cycle and vehicle set with the set's own lock-up setting
a PNG of the runs (speed against the schedule, engine operating points, fuel) and one of
where the energy goes (a stacked bar per transmission).
Exit status as cosim/run.py's: 0 done, 1 a run failed, 2 bad arguments, 3 a result is not
physically plausible, 130 interrupted."""
from __future__ import annotations

import argparse
import csv
import os
import sys
import time

import numpy as np

from . import cycles, energy, vehicles
from . import scenario as scenarios
from .results import publish_as_command, write_json, write_text
from .system import FMU_DIR, ROOT, MasterError

SET_NAME = "cycles"
TRANSMISSIONS = ("at4", "at", "cvt")
BASELINE = "at4"      # the HMMWV's own driveline: the others are compared with it
# The relative tolerance the FMUs' integrators get in every cycle run.  The energy meters take
# no part in the step-size control, so the energy balance closes to about the integrator's
# error: at the FMUs' default of 1e-6 the co-simulated 6-speed with its converter locked closes
# to 1.1e-6 of the fuel energy on 150 s of UDDS (7.0e-7 on the whole cycle, the CVT 9.5e-7), at
# 1e-7 to 4.5e-7 (1.1e-7, 1.6e-7), at 1e-8 to 5e-8; the fuel moves by 1e-5 of itself
# (docs/energy.md).  1e-7 closes every run to 1e-6 at twice the CVT's run time.
TOLERANCE = 1e-7
STEP = 0.01   # s, the macro step of the runs (--step)
COLUMNS = ["cycle", "vehicle", "lockup", "transmission", "fuel_kg", "fuel_L_per_100km",
           "fuel_mpg_us", "co2_g_per_km", "braking_energy_kJ", "shifts", "shifts_per_km",
           "lockup_time_share", "epa_violations", "epa_violations_power_limited",
           "epa_seconds_outside", "j2951_ER", "j2951_DR", "j2951_EER", "j2951_ASCR",
           "j2951_IWR", "j2951_RMSSE_kmh", "distance_km", "wall_time_s", "fuel_switches",
           "fuel_switch_period_min_s", "fuel_resumes_pedal", "fuel_resumes_speed",
           "energy_fuel_MJ"] + \
    [f"energy_{key}_MJ" for key, _ in energy.TERMS] + ["energy_closure"]


def lockup_changes(on: bool) -> dict:
    """The vehicle-set changes that switch every transmission's lock-up clutch on or off."""
    return {section: {"lockUpControl.lockUp": on} for section in ("at", "at4", "cvt")}


def set_lockup(name: str) -> bool:
    """Whether a vehicle set locks up by itself (its AT section's lock-up setting)."""
    return bool(vehicles.load(name).values.get("at", {}).get("lockUpControl.lockUp", False))


def run_table(cycle_names, vehicle_names, step, fmu_dir, out, progress=print) -> list:
    """Runs every combination; returns the rows and writes the PNGs into `out`.
    Raises MasterError, VehicleSetError or simulation.Implausible from the first run that fails."""
    from .plots import plot_cycle
    from .simulation import Progress, require_plausible, simulate
    from .summary import summarize
    rows = []
    for cycle_name in cycle_names:
        base = scenarios.load(cycle_name)
        for vehicle in vehicle_names:
            scenario = base.with_changes(vehicle=vehicle)
            for lockup in (False, True):
                runs, balances = {}, {}
                for transmission in TRANSMISSIONS:
                    run = simulate(transmission, scenario, step=step, fmu_dir=fmu_dir,
                                   changes=lockup_changes(lockup), tolerance=TOLERANCE,
                                   progress=Progress(f"{scenario.name} {transmission}"))
                    result, wall, checks, figures = run.signals, run.wall_time, run.checks, run.cycle_figures
                    label = f"{cycle_name} {vehicle} lock-up {'on' if lockup else 'off'} {transmission}"
                    require_plausible(checks, label)
                    progress(f"  {label}: {wall:.1f} s")
                    summary = summarize(result, transmission)
                    rows.append({"cycle": cycle_name, "vehicle": vehicle, "lockup": lockup,
                                 "transmission": transmission, **figures,
                                 "fuel_kg": summary["fuel_kg"], "shifts": summary["shifts"],
                                 "distance_km": summary["distance_km"], "wall_time_s": wall,
                                 **fuel_switching(result, resume_threshold(vehicle)),
                                 **energy_columns(checks["energy"])})
                    runs[transmission] = result
                    balances[transmission] = checks["energy"]
                if lockup == set_lockup(vehicle):
                    setting = f"vehicle set {vehicle}, lock-up {'on' if lockup else 'off'}"
                    plot_cycle(runs, scenario.cycle, os.path.join(out, f"{cycle_name}-{vehicle}.png"),
                               f"{cycle_name}, {setting}: {', '.join(TRANSMISSIONS)}")
                    energy.plot(balances, os.path.join(out, f"{cycle_name}-{vehicle}-energy.png"),
                                f"{cycle_name}, {setting}: where the fuel's energy goes")
    return rows


def resume_threshold(name: str) -> float | None:
    """The throttle (0..1) above which vehicle set `name`'s engine counts a closed pedal as open
    again (its engine.u_resume, else its engine.u_closed, the model's law without pedal
    hysteresis); None for a set that sets neither (the paper's: no cut-off)."""
    engine = vehicles.load(name).values.get("engine", {})
    return engine.get("engine.u_resume", engine.get("engine.u_closed"))


def fuel_switching(result, u_resume: float | None = None) -> dict:
    """{"fuel_switches": how often the fuel was cut or resumed (the recorded fuel rate falling
    to 0 or rising from it), "fuel_switch_period_min_s": the shortest time from a switch to the
    next one in the same direction (cut to cut, resumed to resumed), None with fewer than three
    switches}: the fuel cut-off's hysteresis and dwell keep it above 1 s.  With the engine's
    u_resume (throttle 0..1) also "fuel_resumes_pedal", the resumes the pedal made (the recorded
    throttle, in %, above it over the step in which the fuel came back), and
    "fuel_resumes_speed", the others (the pedal still counted as closed: the engine speed fell
    below N_resume).
    Raises KeyError for a result without "time" and "fuel_rate" (and "throttle" with
    u_resume)."""
    t = np.asarray(result["time"])
    cut = np.asarray(result["fuel_rate"]) <= 0.0
    changed = np.flatnonzero(np.diff(cut.astype(np.int8))) + 1
    switches = t[changed]
    periods = switches[2:] - switches[:-2]
    out = {"fuel_switches": int(switches.size),
           "fuel_switch_period_min_s": float(periods.min()) if periods.size else None}
    if u_resume is not None:
        resumed = changed[~cut[changed]]
        pedal = int(np.count_nonzero(np.asarray(result["throttle"])[resumed] / 100.0 > u_resume))
        out.update(fuel_resumes_pedal=pedal, fuel_resumes_speed=int(resumed.size) - pedal)
    return out


def energy_columns(balance) -> dict:
    """The energy breakdown of a run (cosim.energy.breakdown) as the table's columns, in MJ."""
    if not balance:
        return {}
    return {"energy_fuel_MJ": balance["fuel_J"] / 1e6, "energy_closure": balance["closure"],
            **{f"energy_{key}_MJ": value / 1e6 for key, value in balance["terms"].items()}}


def markdown(rows: list) -> str:
    """The fuel table: per cycle, set and lock-up, the three transmissions side by side with the
    difference of the 6-speed and the CVT from the 4-speed, and the trace quality of each."""
    others = [t for t in TRANSMISSIONS if t != BASELINE]

    def each(runs, text):
        return " / ".join(text(r) for r in runs)
    names = " / ".join(TRANSMISSIONS)
    lines = [f"| cycle | vehicle | lock-up | fuel {names} [L/100 km] | "
             + " | ".join(f"{t} vs {BASELINE}" for t in others)
             + f" | CO2 {names} [g/km] | braking {names} [kJ] | shifts/km {BASELINE} / at | "
             f"lock-up time {names} | EPA excursions {names} (power-limited) | "
             f"J2951 IWR {names} [%] | RMSSE {names} [km/h] |",
             "|---|---|---|---|" + "---|" * len(others) + "---|---|---|---|---|---|---|"]
    by_key = {(r["cycle"], r["vehicle"], r["lockup"], r["transmission"]): r for r in rows}
    for cycle, vehicle, lockup in dict.fromkeys((r["cycle"], r["vehicle"], r["lockup"]) for r in rows):
        runs = [by_key[(cycle, vehicle, lockup, t)] for t in TRANSMISSIONS]
        base = by_key[(cycle, vehicle, lockup, BASELINE)]
        changes = [100 * (by_key[(cycle, vehicle, lockup, t)]["fuel_kg"] - base["fuel_kg"])
                   / base["fuel_kg"] for t in others]
        shifting = [by_key[(cycle, vehicle, lockup, t)] for t in TRANSMISSIONS if t != "cvt"]
        cells = [each(runs, lambda r: f"{r['fuel_L_per_100km']:.2f}"),
                 *(f"{c:+.1f} %" for c in changes),
                 each(runs, lambda r: f"{r['co2_g_per_km']:.0f}"),
                 each(runs, lambda r: f"{r['braking_energy_kJ']:.0f}"),
                 each(shifting, lambda r: f"{r['shifts_per_km']:.2f}"),
                 each(runs, lambda r: f"{r['lockup_time_share']:.2f}"),
                 each(runs, lambda r: f"{r['epa_violations']} ({r['epa_violations_power_limited']})"),
                 each(runs, lambda r: f"{r['j2951_IWR']:+.2f}"),
                 each(runs, lambda r: f"{r['j2951_RMSSE_kmh']:.2f}")]
        lines.append(f"| {cycle} | {vehicle} | {'on' if lockup else 'off'} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def energy_markdown(rows: list) -> str:
    """Where the fuel's energy goes, per cycle, set and lock-up: each term's share of the fuel
    energy [%] for each transmission, and how closely the terms add up to the fuel energy."""
    keys = [key for key, _ in energy.TERMS]
    lines = ["| cycle | vehicle | lock-up | transmission | fuel [MJ] | "
             + " | ".join(energy.LABELS[k] for k in keys) + " | not accounted for |",
             "|---|---|---|---|---|" + "---|" * (len(keys) + 1)]
    for r in rows:
        if "energy_fuel_MJ" not in r:
            continue
        fuel = r["energy_fuel_MJ"]
        lines.append(f"| {r['cycle']} | {r['vehicle']} | {'on' if r['lockup'] else 'off'} | "
                     f"{r['transmission']} | {fuel:.2f} | "
                     + " | ".join(f"{100 * r[f'energy_{k}_MJ'] / fuel:.2f}" for k in keys)
                     + f" | {r['energy_closure']:.1e} |")
    return "\n".join(lines) + "\n"


def write_rows(path: str, rows: list) -> None:
    from .results import atomic_write
    with atomic_write(path) as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (f"{v:.10g}" if isinstance(v, float) else v) for k, v in row.items()})


def main(argv=None, prog="python -m cosim.cycle_table") -> int:
    parser = argparse.ArgumentParser(prog=prog,
                                     description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cycles", default=",".join(cycles.available()),
                        help="comma-separated shipped cycles (default: all)")
    parser.add_argument("--vehicles", default="paper,hmmwv",
                        help="comma-separated vehicle sets (default: paper,hmmwv)")
    parser.add_argument("--step", type=float, default=STEP, help=f"macro step in s (default {STEP:g})")
    parser.add_argument("--out", default=os.path.join(ROOT, "results"),
                        help="directory for the result set cycles/ (default results/)")
    parser.add_argument("--fmu-dir", default=FMU_DIR, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    cycle_names = [c for c in args.cycles.split(",") if c]
    unknown = [c for c in cycle_names if c not in cycles.SHIPPED]
    if unknown or not cycle_names:
        parser.error(f"--cycles: {', '.join(unknown) or 'none given'} (shipped: "
                     f"{', '.join(cycles.available())})")
    vehicle_names = [v for v in args.vehicles.split(",") if v]
    try:
        for name in vehicle_names:
            vehicles.load(name)
    except vehicles.VehicleSetError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if not (args.step > 0 and args.step <= 0.2):
        parser.error(f"--step must be in (0, 0.2] s (got {args.step})")
    from .simulation import Implausible
    started, cpu = time.perf_counter(), time.process_time()

    def write(out):
        rows = run_table(cycle_names, vehicle_names, args.step, args.fmu_dir, out,
                         progress=lambda line: print(line, file=sys.stderr))
        write_rows(os.path.join(out, "cycles.csv"), rows)
        write_json(os.path.join(out, "cycles.json"), rows)
        table = markdown(rows)
        write_text(os.path.join(out, "cycles.md"),
                   "# The HMMWV's 4-speed, the paper's 6-speed and the CVT on the standard drive "
                   "cycles\n\n"
                   f"Co-simulation at {args.step} s with the cycle driver; fuel per distance, the "
                   "CVT's difference from the AT, CO2 (3.16 kg per kg of diesel), braking "
                   "energy, AT shifts per km, share of time with the converter locked, EPA "
                   "speed-tolerance excursions (those at full throttle, where the vehicle cannot "
                   "follow, in brackets) and two SAE J2951 metrics.\n\n" + table
                   + "\n## Where the fuel's energy goes\n\nEach term's share of the fuel energy "
                   "[%] (cosim/energy.py); the couplings' terms are the energy the co-simulation's "
                   "coupling between the FMUs destroyed (positive) or created (negative); the "
                   "last column is the fuel energy less all terms, of the fuel energy.\n\n"
                   + energy_markdown(rows))
        print(table)
    status = publish_as_command(args.out, SET_NAME, write,
                                {vehicles.VehicleSetError: 2, MasterError: 1, Implausible: 3})
    if status == 0:
        print(f"results in {os.path.join(args.out, SET_NAME)}/ ({time.perf_counter() - started:.0f} s "
              f"wall, {time.process_time() - cpu:.0f} s CPU)")
    return status


if __name__ == "__main__":
    sys.exit(main())
