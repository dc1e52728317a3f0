"""python -m cosim.sweep STUDY.toml [--scheduler tcp://HOST:8786 | --workers N] [--resume] [--batch N]

Runs a parameter study (a TOML file or a name in studies/, see cosim/sweep/study.py) on Dask: by
default on an embedded cluster with one worker process per core, or on the cluster of a
running Dask scheduler (`dask scheduler`, then `dask worker tcp://HOST:8786` on each machine,
each with this project installed; the FMU files are sent to the workers).

Results go to results/sweeps/<study>/ (or --out DIR/<study>/): cases.csv (one row per case and
system, written as the cases finish; a Dask task runs a batch of cases, about 1 s of work,
unless --batch says how many) and the result set report/ (heatmap.png, pareto.png,
summary.md).  --resume skips the cases the table already holds.  Ctrl-C stops and keeps what
finished.

Exit status: 0 every case ran and succeeded; 1 the study ran, some cases failed or are not
physically plausible (cosim/plausibility.py; they are in the table with their error); 2 bad
arguments, study file, table or output directory; 3 no cluster to run on; 130 interrupted (--resume continues).
"""
from __future__ import annotations

import argparse
import os
import sys

from ..results import ResultsError
from ..system import FMU_DIR
from .table import RESULTS_DIR, TableError

# dask and distributed (runner, study) are imported by main() once the arguments are read, and
# matplotlib (report) when the study has run: --help and bad arguments need none of them


def parse_arguments(argv, prog="python -m cosim.sweep"):
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[1],
                                     epilog=__doc__.split("\n\n", 2)[2],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("study", help="the study file (TOML), or the name of one in studies/")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="a running Dask scheduler, e.g. tcp://HOST:8786 (default: a local cluster)")
    where.add_argument("--workers", type=int, metavar="N",
                       help="worker processes of the local cluster (default: one per core)")
    parser.add_argument("--batch", type=int, metavar="N",
                        help="cases per Dask task (default: the study's batch, or chosen for about "
                             "1 s of work per task)")
    parser.add_argument("--resume", action="store_true",
                        help="continue the study's table: run only the cases it lacks")
    parser.add_argument("--out", default=RESULTS_DIR,
                        help="directory of the studies' results (default results/sweeps)")
    parser.add_argument("--fmu-dir", default=FMU_DIR, help="where the FMU files are (default build/fmus)")
    parser.add_argument("--quiet", action="store_true", help="no progress line")
    args = parser.parse_args(argv)
    if args.workers is not None and not 1 <= args.workers <= 1024:
        parser.error(f"--workers must be 1 ... 1024 (got {args.workers})")
    if args.batch is not None and args.batch < 1:
        parser.error(f"--batch must be a positive number of cases (got {args.batch})")
    return args


def _no_report(when: str, outcome) -> int:
    """Says that a Ctrl-C `when` left every case in the table and no report; returns 130."""
    print(f"interrupted {when}: all {outcome.total} cases are in {outcome.table}; run the study "
          "again with --resume to write the report", file=sys.stderr)
    return 130


def main(argv=None, prog="python -m cosim.sweep") -> int:
    args = parse_arguments(argv, prog)
    from .runner import ClusterError, run_study
    from .study import StudyError, load
    try:
        study = load(args.study, fmu_dir=args.fmu_dir)
    except StudyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"{study.name}: {len(study.points)} design points × {len(study.systems)} systems = "
          f"{len(study.cases)} cases", file=sys.stderr)
    try:
        outcome = run_study(study, out=args.out, resume=args.resume, scheduler=args.scheduler,
                            workers=args.workers, progress=not args.quiet, batch=args.batch)
    except TableError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except ClusterError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    except StudyError as exc:    # a point checked as its cases are made (study.EAGER_SCENARIOS)
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted while starting: no case ran", file=sys.stderr)
        return 130
    if outcome.dropped_torn_line:
        print(f"{outcome.table}: its last row was cut short (a crash while writing): dropped",
              file=sys.stderr)
    if outcome.skipped:
        print(f"{outcome.skipped} cases were already in the table", file=sys.stderr)
    if outcome.interrupted and not outcome.not_run:   # after the last case, before the report
        return _no_report("after the last case", outcome)
    if outcome.interrupted or outcome.not_run:
        why = "interrupted" if outcome.interrupted else f"{outcome.lost} cases lost (the cluster went away)"
        print(f"{why}: {outcome.ok + outcome.failed + outcome.skipped} of {outcome.total} cases in "
              f"{outcome.table}; --resume runs the {outcome.not_run} others", file=sys.stderr)
        return 130 if outcome.interrupted else 3
    try:
        from .report import ReportError, write_report  # matplotlib: only for the report
        try:
            written = write_report(study, outcome.rows, os.path.dirname(outcome.table))
        except (ReportError, ResultsError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
    except KeyboardInterrupt:
        return _no_report("while writing the report", outcome)
    failed = sum(r["status"] != "ok" for r in outcome.rows)
    implausible = sum(r["status"] == "implausible" for r in outcome.rows)
    print(f"{study.name}: {len(outcome.rows)} cases in {outcome.table}"
          + (f", {failed} failed ({implausible} not physically plausible; the errors are in the "
             "table)" if failed else "")
          + f"; {os.path.dirname(written[0])}/: " + ", ".join(os.path.basename(p) for p in written))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
