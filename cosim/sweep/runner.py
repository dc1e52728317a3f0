"""Running a study's cases on Dask and writing them to its table as they finish.

`run_study(study)` opens the table (results/sweeps/<study>/cases.csv), skips the cases it
already holds when resuming, connects to a cluster (an embedded distributed.LocalCluster with
one single-threaded worker process per core, or a running scheduler), gives the workers the
FMU files once (worker.FMUFiles), and submits the cases, keeping a few per worker thread in
flight so that the scheduler holds little and Ctrl-C has little to cancel.  Each batch of
finished cases is appended to the table at once.  A case that fails is a row with its error;
a worker that dies while running a case is replaced (by its nanny) and the scheduler gives the
case to another worker; a case that kills its worker again is a failed row (KilledWorker).
Ctrl-C cancels what is in flight and keeps every finished row.
"""
from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import signal
import sys
import time
from dataclasses import dataclass, field

import dask
from distributed import Client, KilledWorker, LocalCluster, as_completed

from ..master import ROOT
from .table import Table, TableError
from .worker import FMUFiles, code_digest, run_case

RESULTS_DIR = os.path.join(ROOT, "results", "sweeps")
IN_FLIGHT_PER_THREAD = 4
# The local cluster's settings (a cluster of machines takes them from its environment, e.g.
# DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False): a case whose worker dies is retried once,
# dying a second time it is recorded as failed; no statistical profiler in the workers (it
# samples the stack every 10 ms, holding the GIL the co-simulation needs: cases ran about 8 %
# slower with it); the event loops' diagnostic tick, the memory monitor and the system monitor
# once a second instead of every 20, 100 and 500 ms (idle, they cost the client and scheduler
# 3 % of a core and each worker 2 %; 0.7 % and 0.4 % so).
WORKER_CONFIG = {"distributed.scheduler.allowed-failures": 1,
                 "distributed.worker.profile.enabled": False,
                 "distributed.admin.tick.interval": "1s",
                 "distributed.worker.memory.monitor-interval": "1s",
                 "distributed.admin.system-monitor.interval": "1s"}


class ClusterError(Exception):
    """No cluster to run on: the scheduler cannot be reached, has no workers, or a worker
    cannot take the study (a different version of the code)."""


@dataclass
class Outcome:
    """What a run of a study did."""
    table: str                 # path of the table
    total: int                 # cases of the study
    skipped: int = 0           # already in the table (--resume)
    ok: int = 0
    failed: int = 0
    lost: int = 0              # not finished through no fault of the case (scheduler gone)
    interrupted: bool = False
    workers: int = 0
    timing: dict = field(default_factory=dict)    # cluster_s, cases_s
    rows: list = field(default_factory=list)      # the table's rows after the run
    dropped_torn_line: bool = False               # the table's last row was cut short: dropped

    @property
    def not_run(self) -> int:
        return self.total - self.skipped - self.ok - self.failed


class Progress:
    """Cases done/failed, rate and time left, on stderr: one line rewritten on a terminal,
    a line every 10 s in a log."""

    def __init__(self, total: int, stream=None, enabled: bool = True):
        self.total, self.stream, self.enabled = total, stream or sys.stderr, enabled
        self.tty = self.stream.isatty()
        self.started = time.perf_counter()
        self.last = 0.0

    def show(self, outcome: Outcome, workers: int, final: bool = False):
        if not self.enabled:
            return
        now = time.perf_counter()
        if not (final or self.tty or now - self.last >= 10.0):
            return
        self.last = now
        done = outcome.ok + outcome.failed
        elapsed = now - self.started
        rate = done / elapsed if elapsed > 0 else 0.0
        left = self.total - done
        eta = f"{left / rate:.0f} s left" if rate > 0 and left else ("done" if not left else "")
        line = (f"{done}/{self.total} cases ({outcome.ok} ok, {outcome.failed} failed), "
                f"{rate:.2f} cases/s, {eta}, {workers} workers")
        end = "\n" if final or not self.tty else "\r"
        print(line.ljust(78) if self.tty else line, end=end, file=self.stream, flush=True)


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored while the local workers start, so that they inherit it ignored and a
    Ctrl-C reaches only this process, which then stops them in order."""
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@contextlib.contextmanager
def dask_client(scheduler: str = None, workers: int = None, wait_s: float = 60.0):
    """A distributed.Client: of the scheduler at `scheduler` (waiting up to wait_s for a
    worker), or of a LocalCluster with `workers` single-threaded worker processes (default:
    one per core of this process).  Raises ClusterError."""
    if scheduler:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise ClusterError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
        try:
            client.wait_for_workers(1, timeout=wait_s)
        except TimeoutError:
            client.close()
            raise ClusterError(f"the Dask scheduler at {scheduler} has no worker after "
                               f"{wait_s:.0f} s") from None
        try:
            yield client
        finally:
            client.close()
        return
    n = workers or len(os.sched_getaffinity(0))
    with dask.config.set(WORKER_CONFIG), _sigint_ignored():
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


def fmu_set_digest(fmu_hashes: dict) -> str:
    return hashlib.sha256(repr(sorted(fmu_hashes.items())).encode()).hexdigest()


def install_fmus(client, study) -> str:
    """Registers the FMUFiles plugin with the study's FMU files; returns its name.  Raises
    ClusterError when a worker cannot take it."""
    files = {}
    for stem, path in study.fmus.items():
        with open(path, "rb") as f:
            files[stem] = f.read()
    plugin = FMUFiles(files, fmu_set_digest(study.fmu_hashes), code_digest())
    try:
        client.register_plugin(plugin, name=plugin.name)
    except Exception as exc:     # raised on a worker and passed on by the scheduler
        raise ClusterError(f"a worker cannot take the study: {exc}") from None
    return plugin.name


def table_path(study, out: str = RESULTS_DIR) -> str:
    return os.path.join(out, study.name, "cases.csv")


def _result(future) -> dict:
    """The row a finished future gives, or None when the case was lost (not its fault)."""
    try:
        return future.result()
    except KilledWorker as exc:
        return {"status": "failed", "worker": "", "wall_time_s": None,
                "error": f"every worker running this case died, {exc.allowed_failures + 1} times "
                         f"(does the case crash the process?): {exc}"}
    except Exception:
        return None


def run_study(study, *, out: str = RESULTS_DIR, resume: bool = False, scheduler: str = None,
              workers: int = None, client=None, progress: bool = True) -> Outcome:
    """Runs the study's cases that the table lacks; returns the Outcome.  client: an existing
    distributed.Client to use instead of starting or connecting to one.  Raises TableError
    (the table is another study's, or in use), ClusterError."""
    table = Table(table_path(study, out), study.factor_names(), resume)
    try:
        outcome = Outcome(table=table.path, total=len(study.cases),
                          dropped_torn_line=table.dropped_torn_line)
        planned = {case.key for case in study.cases}
        foreign = table.keys() - planned
        if foreign:
            raise TableError(f"{table.path}: {len(foreign)} rows are not cases of this study (the "
                             "study file, a base scenario or an FMU changed since): run without "
                             "--resume to start afresh")
        done = table.keys()
        todo = [case for case in study.cases if case.key not in done]
        outcome.skipped = len(study.cases) - len(todo)
        if todo:
            started = time.perf_counter()
            context = contextlib.nullcontext(client) if client else dask_client(scheduler, workers)
            with context as active:
                plugin = install_fmus(active, study)
                outcome.timing["cluster_s"] = time.perf_counter() - started
                table.begin()      # (not before: a study that cannot start replaces no table)
                _execute(active, todo, table, outcome, plugin,
                         Progress(len(todo), enabled=progress))
        outcome.rows = table.rows
        return outcome
    finally:
        table.close()


def _execute(client, todo, table, outcome, plugin, progress):
    started = time.perf_counter()
    pending = iter(todo)
    flight = {}
    futures = as_completed()

    def threads():          # at least one case in flight: with no worker it waits for one
        return max(sum(client.nthreads().values()), 1)

    def submit(count):
        for case in (next(pending, None) for _ in range(count)):
            if case is None:
                return
            future = client.submit(run_case, case.task, plugin, key=f"case-{case.key}")
            flight[future.key] = (case, future)
            futures.add(future)

    capacity = threads()
    outcome.workers = len(client.nthreads())
    submit(IN_FLIGHT_PER_THREAD * capacity)
    checked = time.perf_counter()
    try:
        for batch in futures.batches():
            rows = []
            for future in batch:
                case, _ = flight.pop(future.key)
                result = _result(future)
                if result is None:
                    outcome.lost += 1
                    continue
                row = {"case": case.key, "point": case.point, "system": case.system}
                row.update(case.factors)
                row.update(result)
                rows.append(row)
                outcome.ok += row["status"] == "ok"
                outcome.failed += row["status"] != "ok"
            if rows:
                table.append(rows)
            if time.perf_counter() - checked > 5.0:      # the cluster may grow or shrink
                capacity, checked = threads(), time.perf_counter()
                outcome.workers = len(client.nthreads())
            submit(max(IN_FLIGHT_PER_THREAD * capacity - len(flight), 0))
            progress.show(outcome, outcome.workers)
    except KeyboardInterrupt:
        outcome.interrupted = True
        client.cancel([future for _, future in flight.values()])
    outcome.timing["cases_s"] = time.perf_counter() - started
    progress.show(outcome, outcome.workers, final=True)
