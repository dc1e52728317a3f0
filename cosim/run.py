"""Run the HMMWV co-simulation: python cosim/run.py --transmission cvt|at|at4 [options]

Examples:
  python cosim/run.py --transmission cvt                      # speed-control test, CVT
  python cosim/run.py --compare                               # AT vs CVT, table and plots
  python cosim/run.py --transmission at --scenario full-throttle --monolithic
  python cosim/run.py --study steps                           # macro-step study
  python cosim/run.py --transmission at --scenario my-profile.toml --surface wet
  python cosim/run.py --compare --vehicle hmmwv                # the realistic HMMWV set
  python cosim/run.py --system build/ssp/HMMWV-at.ssp                # a system file (SSP, TOML)
  python cosim/run.py --transmission at --fmu engine=TheirEngine.fmu \
      --map engine.tau=engine.tau_turbine                             # their engine, their names

Each run writes one result set, a directory in results/ (or --out): <scenario>-<run>/ (e.g.
speed-control-at/) with <scenario>-<run>.csv (time series, units in the header; .parquet with
--format parquet, units in the columns' metadata), .json and .md
(summary), .png (the panels of the paper's Figure 15); --compare writes
<scenario>-comparison/, --study steps <scenario>-step-study/.  With a vehicle set other than
the paper's, <scenario> is <scenario>-<vehicle set> (e.g. speed-control-hmmwv-comparison/).
A set is replaced whole or not at all: a run that fails, is interrupted or is not physically
plausible leaves the previous set as it was. Every run is checked against physics (the energy
residual at each power bond between FMUs, the vehicle's energy audit, the power-limited speed;
cosim/plausibility.py).

Exit status: 0 done, 1 the system cannot run (a port its FMU does not have, units that do not
convert: every problem listed), the simulation failed or the results could not be written,
2 bad arguments, scenario, system file or output directory (found before the run), 3 the
result is not physically plausible (nothing written), 4 the run did not finish within
--timeout (nothing written), 130 interrupted.
"""
from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import math
import os
import sys
import threading

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if __name__ == "__main__" and any(importlib.util.find_spec(m) is None
                                  for m in ("numpy", "fmpy", "matplotlib")):
    # Started by a Python without the project's packages: run again under the project's venv.
    venv = os.path.join(ROOT, ".venv")
    if os.path.exists(os.path.join(venv, "bin", "python")) and not os.environ.get("HMMWV_VENV_TRIED") \
            and os.path.realpath(sys.prefix) != os.path.realpath(venv):
        os.environ["HMMWV_VENV_TRIED"] = "1"
        os.execv(os.path.join(venv, "bin", "python"),
                 [os.path.join(venv, "bin", "python"), os.path.abspath(__file__), *sys.argv[1:]])
    print(f"error: {sys.executable} has no numpy, fmpy or matplotlib: run `make venv`, then "
          ".venv/bin/python cosim/run.py", file=sys.stderr)
    sys.exit(2)
if __package__ in (None, ""):          # run as a script: make the package importable
    sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402

from cosim import plausibility, vehicles  # noqa: E402
from cosim import scenario as scenarios  # noqa: E402
from cosim.algorithm import EXTRAPOLATIONS, LOOPS, MAX_MACRO_STEPS, ORDERS  # noqa: E402
from cosim.results import FORMATS, atomic_write, publish_as_command, write_columns, write_json, write_text  # noqa: E402
from cosim.simulation import Implausible, Progress, load_system, require_plausible, simulate, time_series  # noqa: E402
from cosim.summary import cycle_markdown, markdown, summarize  # noqa: E402
from cosim.system import FMU_DIR, MasterError, System, load_systems  # noqa: E402
from cosim.wiring import KMH  # noqa: E402

STUDY_STEPS = [0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5]
# The largest macro step a run takes (--allow-large-step lifts it): up to 0.2 s the step study
# (make study) finds the coupling error first order in the step (at most 4.8 km/h and 0.8 %
# fuel on the speed-control test) and every physical check passed; at 0.5 s the vehicle's
# energy audit fails, and at 10 s the vehicle reached 257 km/h, above its power-limited speed.
MAX_STEP = 0.2
# what the summary and the plots read: a system that records less gets its time series only
SUMMARY_SIGNALS = {"v", "a", "x", "w_front", "w_rear", "w_engine", "tau_engine", "fuel_mass", "ratio"}


def pairs(option):
    """argparse type of NAME=VALUE."""
    def parse(text):
        name, equals, value = text.partition("=")
        if not (name and equals and value):
            raise argparse.ArgumentTypeError(f"{option} takes NAME=VALUE (got '{text}')")
        return name, value
    return parse


def positive_seconds(text):
    """argparse type of a finite positive number of seconds."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0 < value < math.inf:
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, not '{text}'")
    return value


def start_watchdog(seconds: float, out_dir: str):
    """Ends this process with exit status 4 once `seconds` of wall-clock time have passed.  A
    thread, not a signal: an FMU call holds the main thread in C, where a Python signal handler
    never runs, but it releases the GIL (ctypes), so this thread runs; os._exit because the main
    thread cannot be unwound.  The run's staging folder is left to the next run, which removes
    it; published results are untouched."""
    def give_up():
        print(f"error: the run did not finish within --timeout {seconds:g} s (an FMU call that "
              f"does not return?); nothing written (the results in {out_dir} are as they were)",
              file=sys.stderr, flush=True)
        os._exit(4)
    watchdog = threading.Timer(seconds, give_up)
    watchdog.daemon = True
    watchdog.start()
    return watchdog


def parse_arguments(argv, prog="python cosim/run.py"):
    parser = argparse.ArgumentParser(
        prog=prog, description=__doc__.split("\n\n")[0],
        epilog=__doc__.split("\n\n", 2)[2] + "\nScenarios shipped: " +
               ", ".join(scenarios.available()) + ". A scenario file is TOML; see "
               "cosim/data/scenarios/*.toml.",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--transmission", choices=["at", "at4", "cvt"],
                        help="which vehicle to run: the paper's 6-speed AT, the HMMWV's own 4-speed "
                             "and transfer case, or the CVT (not needed with --compare, --study or "
                             "--system)")
    parser.add_argument("--system", metavar="FILE",
                        help="run the system of a system file instead: an SSP archive (.ssp) or a "
                             "TOML file in the format of cosim/data/systems.toml (FILE.toml#NAME picks "
                             "one of several); FMUs named by path are relative to the file")
    parser.add_argument("--fmu", metavar="INSTANCE=FILE", action="append", default=[],
                        type=pairs("--fmu"), help="run INSTANCE from this FMU file (repeatable)")
    parser.add_argument("--map", metavar="INST.THEIRS=INST.OURS", action="append", default=[],
                        type=pairs("--map"),
                        help="the FMU of INST calls our port OURS THEIRS (repeatable)")
    parser.add_argument("--driver", choices=["master", "fmu"], default="master",
                        help="an SSP with this project's driver FMU: the master's controller "
                             "runs in its place (master, default) or the FMU does (fmu)")
    parser.add_argument("--scenario",
                        help="a shipped scenario name or a TOML file (default: speed-control; for "
                             "a system without a speed controller, its own stop time)")
    parser.add_argument("--step", type=float,
                        help="macro step in s (default: the system file's, else 0.01, the paper's;"
                             f" at most {MAX_STEP})")
    parser.add_argument("--timeout", type=positive_seconds, metavar="SECONDS",
                        help="give up a run that takes longer than this wall-clock time, such as "
                             "one an FMU call that never returns holds (exit status 4)")
    parser.add_argument("--no-plot", action="store_true",
                        help="write no PNG (the time series, JSON and Markdown files as ever)")
    parser.add_argument("--format", choices=FORMATS, default="csv",
                        help="the time series' file: csv (default; units in the header) or "
                             "parquet (the same columns and float64 values, each column's unit "
                             "in its field metadata; for pandas, Dask, Arrow)")
    parser.add_argument("--allow-large-step", action="store_true",
                        help=f"allow a macro step above {MAX_STEP} s, for studying the coupling "
                             "itself (the physical checks still apply)")
    parser.add_argument("--tolerance", type=float,
                        help="relative tolerance of the FMUs' integrators (default: each FMU's "
                             "own, 1e-6; make cycles uses 1e-7 so that the energy breakdown "
                             "closes to 1e-6, docs/energy.md)")
    parser.add_argument("--order", choices=ORDERS, default="gauss-seidel",
                        help="coupling order of the macro step (default gauss-seidel)")
    parser.add_argument("--loop", choices=LOOPS, default="compiled",
                        help="the master's hot loop: compiled (default; the Python loop, with a "
                             "note, where it is not built) or python (the reference)")
    parser.add_argument("--extrapolation", choices=EXTRAPOLATIONS, default="none",
                        help="inputs over a macro step: none (held, default) or linear (each "
                             "connection ramps along its source's output derivative, where the "
                             "FMUs give and take them; docs/extrapolation.md)")
    parser.add_argument("--surface", choices=list(scenarios.SURFACES),
                        help="road surface of Table 1 (default: the scenario's)")
    parser.add_argument("--vehicle", help="vehicle parameter set: " + ", ".join(vehicles.available())
                        + " or a TOML file (default: the scenario's, else paper)")
    parser.add_argument("--out", default=os.path.join(ROOT, "results"),
                        help="directory for the result sets (default results/)")
    parser.add_argument("--fmu-dir", default=FMU_DIR, help=argparse.SUPPRESS)
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--compare", action="store_true", help="run AT and CVT and compare them")
    mode.add_argument("--monolithic", action="store_true",
                      help="run the whole-vehicle FMU (the reference) instead of co-simulating")
    mode.add_argument("--study", choices=["steps"],
                      help="steps: co-simulation against the monolithic reference for macro "
                           f"steps {STUDY_STEPS[0]}...{STUDY_STEPS[-1]} s")
    args = parser.parse_args(argv)
    if args.system and (args.transmission or args.compare or args.study or args.monolithic):
        parser.error("--system runs the system of its file: no --transmission, --compare, "
                     "--study or --monolithic with it")
    if not (args.compare or args.study or args.system) and args.transmission is None:
        parser.error("--transmission at|at4|cvt is required (or use --compare, --study or --system)")
    if (args.fmu or args.map) and (args.compare or args.study):
        parser.error("--fmu and --map change one system: use them with --transmission or --system")
    if args.step is not None:
        check_step(parser.error, args.step, args.allow_large_step)
    return args


def check_step(error, step, allow_large_step):
    """Calls error(message) for a macro step that is not positive, or above MAX_STEP."""
    if not (step > 0 and np.isfinite(step)):
        error(f"--step must be a positive number of seconds (got {step})")
    if step > MAX_STEP and not allow_large_step:
        error(f"--step {step:g} s is above {MAX_STEP} s, the largest macro step the "
              "coupling takes (see make study; --allow-large-step to run it anyway)")


def chosen_system(args) -> System:
    """The system of a single run: --system's or --transmission's, with --fmu and --map."""
    if args.system:
        system = load_system(args.system, driver=args.driver)
    else:
        system = load_systems()[run_name(args.transmission, args.monolithic)]
    for instance, path in args.fmu:    # the run is named after the FMUs swapped in
        system = dataclasses.replace(system.with_fmu(instance, path), name=system.name + "-"
                                     + os.path.splitext(os.path.basename(path))[0])
    return system.with_map(dict(args.map))


def run_one(system, scenario, args, step=None, changes=None):
    """cosim.simulation.simulate of a System or a system of systems.toml with the command's
    options (--step unless `step`, --order, --loop), its progress shown on stderr."""
    if isinstance(system, str):
        system = load_systems()[system]
    return simulate(system, scenario, step=step or args.step, order=args.order,
                    loop=getattr(args, "loop", "compiled"), fmu_dir=args.fmu_dir, changes=changes,
                    tolerance=getattr(args, "tolerance", None),
                    extrapolation=getattr(args, "extrapolation", "none"),
                    progress=Progress(f"{scenario.name} {system.name}"))


def csv_columns(result, units):
    """The time series a run writes, {name: (values, unit)} (cosim.simulation.time_series)."""
    return time_series(result, units)


def run_name(transmission, monolithic):
    return transmission + ("-monolithic" if monolithic else "")


def results_stem(scenario):
    """The scenario's name, with the vehicle set's unless it is the paper's (so that the runs
    of different vehicles do not overwrite each other)."""
    vehicle = vehicles.set_name(scenario.vehicle)
    return scenario.name if vehicle == "paper" else f"{scenario.name}-{vehicle}"


def study_name(args, scenario):
    """The step study's result set: <scenario>-step-study, -step-study-linear with linear
    extrapolation (so that `make study` keeps both)."""
    linear = getattr(args, "extrapolation", "none") == "linear"
    return f"{results_stem(scenario)}-step-study" + ("-linear" if linear else "")


def set_name(args, scenario, system):
    """The result set a command writes: <scenario>-<run>, -comparison or -step-study[-linear]."""
    if args.study:
        return study_name(args, scenario)
    if args.compare:
        return f"{results_stem(scenario)}-comparison"
    return f"{results_stem(scenario)}-{system.name}"


def single(args, scenario, chosen, out):
    run = run_one(chosen, scenario, args)
    result, wall, units, checks = run.signals, run.wall_time, run.units, run.checks
    figures = run.cycle_figures
    system = chosen.name
    require_plausible(checks, f"{results_stem(scenario)} {system}")
    if not SUMMARY_SIGNALS <= set(result):
        stem = os.path.join(out, f"{results_stem(scenario)}-{system}")
        series = write_columns(stem, csv_columns(result, units), args.format)
        print(f"{results_stem(scenario)} {system}: {scenario.duration:g} s simulated in {wall:.2f} s; "
              f"time series in {series} (no summary: the system does not record "
              f"{', '.join(sorted(SUMMARY_SIGNALS - set(result)))})")
        return
    summary = dict(summarize(result, system), **figures, vehicle=scenario.vehicle,
                   wall_time_s=wall)
    summary["plausibility"] = checks
    stem = os.path.join(out, f"{results_stem(scenario)}-{system}")
    write_columns(stem, csv_columns(result, units), args.format)
    write_json(stem + ".json", summary)
    table = table_of(scenario, [summary])
    write_text(stem + ".md", f"# {results_stem(scenario)}: {system}\n\n{scenario.description}\n\n"
               + table + "\n" + plausibility.markdown({system: checks}))
    if not args.no_plot:
        plot(scenario, {system: result}, stem + ".png", f"{results_stem(scenario)}: {system}")
    print(f"{results_stem(scenario)} {system}: {scenario.duration:.0f} s simulated in {wall:.2f} s "
          f"({scenario.duration / wall:.0f}x real time)")
    print(table)


def table_of(scenario, summaries) -> str:
    """The Markdown table of runs: the paper's figures, or a drive cycle's."""
    return (cycle_markdown if scenario.driven else markdown)(summaries)


def plot(scenario, runs, path, title):
    """The PNG of runs: the paper's Figure 15 panels, or a drive cycle's plot."""
    from cosim.plots import plot_cycle, plot_runs  # matplotlib: only when there is something to plot
    if scenario.driven:
        plot_cycle(runs, scenario.cycle, path, title)
    else:
        plot_runs(runs, path, title)


def compare(args, scenario, out):
    runs, summaries, units, checks = {}, [], {}, {}
    for transmission in ("at", "cvt"):
        system = run_name(transmission, args.monolithic)
        run = run_one(system, scenario, args)
        result, wall, units[system], checks[system] = run.signals, run.wall_time, run.units, run.checks
        figures = run.cycle_figures
        require_plausible(checks[system], f"{results_stem(scenario)} {system}")
        runs[system] = result
        summaries.append(dict(summarize(result, system), **figures, vehicle=scenario.vehicle,
                              wall_time_s=wall, plausibility=checks[system]))
    for system, result in runs.items():
        write_columns(os.path.join(out, f"{results_stem(scenario)}-{system}"),
                      csv_columns(result, units[system]), args.format)
    stem = os.path.join(out, f"{results_stem(scenario)}-comparison")
    write_json(stem + ".json", summaries)
    table = table_of(scenario, summaries)
    write_text(stem + ".md", f"# {results_stem(scenario)}: AT vs CVT\n\n{scenario.description}\n\n{table}"
               f"\n{plausibility.markdown(checks)}")
    if not args.no_plot:
        plot(scenario, runs, stem + ".png", f"{results_stem(scenario)}: AT vs CVT")
    print(f"{results_stem(scenario)}: AT vs CVT\n")
    print(table)


def study_steps(args, scenario, out):
    """Co-simulation error against the monolithic FMU at the same macro step (the coupling
    error alone: the controller samples at the macro step in both) and against the monolithic
    FMU at the finest step, with the physical checks of each co-simulation, and the observed
    order of the coupling error between neighbouring steps (log of the errors' ratio over the
    steps': 1 with the inputs held, about 2 with linear extrapolation)."""
    rows, lines = [], []
    for transmission in ("at", "cvt"):
        reference = run_one(run_name(transmission, True), scenario, args, STUDY_STEPS[0]).signals
        for h in STUDY_STEPS:
            if abs(round(scenario.duration / h) * h - scenario.duration) > 1e-9:
                continue
            co = run_one(transmission, scenario, args, h)
            cosim, wall, checks = co.signals, co.wall_time, co.checks
            mono_run = run_one(run_name(transmission, True), scenario, args, h)
            mono, mono_wall = mono_run.signals, mono_run.wall_time
            fine = np.interp(cosim["time"], reference["time"], reference["v"])
            row = {
                "transmission": transmission, "step_s": h, "wall_time_s": wall,
                "monolithic_wall_time_s": mono_wall,
                "real_time_factor": scenario.duration / wall,
                "speed_error_kmh": float(np.max(np.abs(cosim["v"] - mono["v"])) * KMH),
                "fuel_error_pct": float(100 * abs(cosim["fuel_mass"][-1] - mono["fuel_mass"][-1])
                                        / mono["fuel_mass"][-1]),
                "speed_error_vs_finest_kmh": float(np.max(np.abs(cosim["v"] - fine)) * KMH),
                "fuel_error_vs_finest_pct": float(
                    100 * abs(cosim["fuel_mass"][-1] - reference["fuel_mass"][-1])
                    / reference["fuel_mass"][-1]),
                "bond_residual": max(b["relative"] for b in checks["bonds"]),
                "audit_excess": checks["vehicle"]["audit_excess"] if checks["vehicle"] else None,
                "plausible": checks["passed"],
                "extrapolation": getattr(args, "extrapolation", "none"),
            }
            previous = rows[-1] if rows and rows[-1]["transmission"] == transmission else None
            for key in ("speed", "fuel"):
                error = row[f"{key}_error_kmh" if key == "speed" else f"{key}_error_pct"]
                before = previous and previous[f"{key}_error_kmh" if key == "speed" else
                                               f"{key}_error_pct"]
                row[f"{key}_order"] = (math.log(error / before) / math.log(h / previous["step_s"])
                                       if before and error > 0 else None)
            rows.append(row)
    stem = os.path.join(out, study_name(args, scenario))
    write_json(stem + ".json", rows)
    lines = [f"# Macro-step study: {results_stem(scenario)}", "",
             f"Inputs over a macro step: {getattr(args, 'extrapolation', 'none')} "
             "(--extrapolation). Co-simulation against the whole-vehicle FMU at the same macro step "
             "(the coupling error alone; order: observed from the step before) and at "
             f"{STUDY_STEPS[0]} s (coupling + controller sampling); the "
             "largest energy residual of the power bonds (relative to the energy carried), the "
             "vehicle's energy audit (the largest excess of the body's energy over the engine's "
             "work, relative to the work) and whether every physical check passed. Runs take at "
             f"most {MAX_STEP} s (cosim/run.py MAX_STEP).", "",
             "| transmission | step [s] | max speed error [km/h] | order | fuel error [%] | order | "
             f"vs {STUDY_STEPS[0]} s: speed [km/h] | fuel [%] | bond residual | audit | "
             "plausible | wall [s] | real-time factor |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]

    def order(value):
        return "" if value is None else f"{value:.2f}"
    lines += [f"| {r['transmission']} | {r['step_s']} | {r['speed_error_kmh']:.4f} | "
              f"{order(r['speed_order'])} | {r['fuel_error_pct']:.4f} | {order(r['fuel_order'])} | "
              f"{r['speed_error_vs_finest_kmh']:.4f} | "
              f"{r['fuel_error_vs_finest_pct']:.4f} | {r['bond_residual']:.1e} | "
              f"{r['audit_excess']:.1e} | {'yes' if r['plausible'] else 'no'} | "
              f"{r['wall_time_s']:.2f} | {r['real_time_factor']:.0f} |" for r in rows]
    write_text(stem + ".md", "\n".join(lines) + "\n")
    if not args.no_plot:
        _plot_study(rows, stem + ".png")
    print("\n".join(lines))


def _plot_study(rows, path):
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    for transmission, color in (("at", "tab:blue"), ("cvt", "tab:red")):
        rs = [r for r in rows if r["transmission"] == transmission]
        h = [r["step_s"] for r in rs]
        axes[0].loglog(h, [max(r["speed_error_kmh"], 1e-12) for r in rs], "o-", color=color, label=transmission)
        axes[1].loglog(h, [max(r["fuel_error_pct"], 1e-12) for r in rs], "o-", color=color, label=transmission)
        axes[2].loglog(h, [r["wall_time_s"] for r in rs], "o-", color=color, label=transmission)
    for ax, label in zip(axes, ["max speed error [km/h]", "fuel error [%]", "wall time [s]"]):
        ax.set_xlabel("macro step [s]")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.suptitle("Co-simulation vs the whole-vehicle FMU at the same step")
    fig.tight_layout()
    with atomic_write(path, "wb") as f:
        fig.savefig(f, format="png", dpi=110)
    plt.close(fig)


def experiment(system: System) -> scenarios.Scenario:
    """The run a system file asks for where the master has no controller to run in it: its
    stop time, the inputs its own FMUs give (no throttle profile).  Raises MasterError where
    the file gives no stop time."""
    if system.stop_time is None:
        raise MasterError(f"{system.name}: the master has no speed controller to run in it and "
                          "its file gives no stop time: give --scenario")
    return scenarios.parse({"description": f"the default experiment of {system.name}",
                            "duration": system.stop_time,
                            "throttle": {"time": [0.0], "percent": [0.0]}},
                           f"<the default experiment of {system.name}>", "experiment")


def main(argv=None, prog="python cosim/run.py") -> int:
    args = parse_arguments(argv, prog)
    try:
        system = chosen_system(args) if not (args.compare or args.study) else None
    except MasterError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.step is None:
        args.step = (system.step if system else None) or 0.01

        def refuse(message):
            raise scenarios.ScenarioError(message)
        try:
            check_step(refuse, args.step, args.allow_large_step)
        except scenarios.ScenarioError as exc:
            print(f"error: {system.name}: the system file's {exc}", file=sys.stderr)
            return 2
    try:
        if args.scenario is None and system is not None and not system.speed:
            scenario = experiment(system)
        else:
            scenario = scenarios.load(args.scenario or "speed-control")
    except (scenarios.ScenarioError, MasterError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.surface:
        scenario = scenario.with_changes(surface=args.surface)
    if args.vehicle:
        scenario = scenario.with_changes(vehicle=args.vehicle)
    try:
        vehicles.load(scenario.vehicle)
    except vehicles.VehicleSetError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    steps = scenario.duration / args.step
    if not args.study and not steps <= MAX_MACRO_STEPS:
        print(f"error: --step {args.step:g} s makes {steps:.3g} macro steps of the {scenario.duration:g} s "
              f"of {scenario.name}; at most {MAX_MACRO_STEPS} (every step is kept in memory)",
              file=sys.stderr)
        return 2
    if abs(round(steps) * args.step - scenario.duration) > 1e-9 * scenario.duration:
        print(f"error: --step {args.step} does not divide the scenario's duration "
              f"{scenario.duration} s", file=sys.stderr)
        return 2
    name = set_name(args, scenario, system)
    if args.timeout:
        start_watchdog(args.timeout, args.out)
    if args.study or args.compare:
        command = study_steps if args.study else compare

        def run(staging):
            command(args, scenario, staging)
    else:
        def run(staging):
            single(args, scenario, system, staging)
    status = publish_as_command(args.out, name, run,
                                {vehicles.VehicleSetError: 2, MasterError: 1, Implausible: 3})
    if status == 0:
        print(f"results in {os.path.join(args.out, name)}/")
    return status


if __name__ == "__main__":
    sys.exit(main())
