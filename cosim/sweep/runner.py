"""Running a study's cases on Dask and writing them to its table as they finish.

`run_study(study)` opens the table (results/sweeps/<study>/cases.csv), skips the cases it
already holds when resuming, connects to a cluster (an embedded distributed.LocalCluster with
one single-threaded worker process per core, or a running scheduler), gives the workers the
FMU files once (worker.FMUFiles), and submits the cases in batches, one Dask task per batch
(worker.run_cases), keeping a few batches per worker thread in flight so that the scheduler
holds little and Ctrl-C has little to cancel.  A batch's size is chosen (batch_size) so that a
task holds about TASK_SECONDS of work, as Dask advises for short tasks: its cost per task
(dispatch, result, the table's write) is then shared by the batch's cases.  The rows of a
batch are appended to the table when it ends.  A case that fails is a row with its error and
the other cases of its batch run on; a worker that dies while running a batch is replaced (by
its nanny) and the scheduler gives the batch to another worker; a batch whose worker dies
again is run again one case per task, each alone on the cluster (the scheduler blames a death
on every task the worker held), and a case that kills its worker twice alone is a failed row
(KilledWorker).  Ctrl-C cancels what is in flight and keeps every finished row.
"""
from __future__ import annotations

import collections
import contextlib
import hashlib
import itertools
import logging
import os
import signal
import sys
import threading
import time
import urllib.parse
from dataclasses import dataclass, field

import dask
from distributed import Client, KilledWorker, LocalCluster, as_completed
from distributed.utils import CancelledError

from .table import RESULTS_DIR, Table, TableError
from .worker import HUNG, FMUFiles, code_digest, run_cases

IN_FLIGHT_PER_THREAD = 4    # batches in flight per worker thread
TASK_SECONDS = 1.0          # the work of a task the automatic batch size aims at
CONNECT_SECONDS = 10.0      # to reach a scheduler and finish its handshake
# A cluster without a worker this long while cases are in flight is given up (a local worker a
# crash killed may not come back when its nanny's restart times out on a loaded machine):
# the cases in flight are lost, the rest not run, and --resume runs them.
NO_WORKER_SECONDS = 120.0
SCHEDULER_SCHEMES = ("tcp", "tls")   # the comms a dask scheduler listens on across machines
# Dask's scheduler costs up to about 1 ms per task, and a task here costs the client and the
# worker some ms more (its result, the table's write and fsync, the worker's wait for its next
# task): against a second of work that is under 1 %.  Longer would gain little and keep more
# work in flight, lost when a worker dies and cancelled by Ctrl-C.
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
    tasks: int = 0             # Dask tasks submitted (batches of cases)
    timing: dict = field(default_factory=dict)    # cluster_s, cases_s
    rows: list = field(default_factory=list)      # the table's rows after the run
    dropped_torn_line: bool = False               # the table's last row was cut short: dropped
    hung_workers: set = field(default_factory=set)  # workers left with a case past its timeout
    stalled: bool = False                         # given up: no worker for NO_WORKER_SECONDS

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
        client = _connect(scheduler)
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


def check_scheduler_address(address: str) -> str:
    """address as SCHEME://HOST:PORT, SCHEME one of SCHEDULER_SCHEMES, or HOST:PORT for tcp
    (as dask reads it); returns it with its scheme.  Raises ClusterError naming what is wrong
    with it."""
    if "://" not in address:
        address = "tcp://" + address
    parts = urllib.parse.urlsplit(address)
    try:
        port = parts.port
    except ValueError:
        port = None
    if (parts.scheme not in SCHEDULER_SCHEMES or not parts.hostname or port is None
            or parts.path or parts.query or parts.fragment):
        raise ClusterError(f"the scheduler address {address!r} is not SCHEME://HOST:PORT with "
                           f"SCHEME one of {', '.join(SCHEDULER_SCHEMES)} (e.g. tcp://HOST:8786)")
    return address


def _connect(address: str, seconds: float = CONNECT_SECONDS) -> Client:
    """A Client of the scheduler at address, connected and past its handshake within seconds.
    distributed's own timeout covers the TCP connection, not the handshake after it: a silent
    peer held it for as long as the peer lived, and a peer that is not a scheduler made it
    read a length from the bytes it sent.  Raises ClusterError."""
    address = check_scheduler_address(address)
    answer = {}

    def connect():
        # not dask's default client: an attempt given up on (a silent peer) would otherwise stay
        # the process's default, and dask's compute() in the same process wait on it forever
        try:
            answer["client"] = Client(address, timeout=f"{seconds}s", set_as_default=False)
        except BaseException as exc:      # reported to the caller, whatever the peer sent
            answer["error"] = exc

    attempt = threading.Thread(target=connect, name="dask-connect", daemon=True)
    attempt.start()
    attempt.join(seconds + 1.0)
    if attempt.is_alive():
        raise ClusterError(f"the Dask scheduler at {address} did not complete its handshake "
                           f"within {seconds:.0f} s (is it a Dask scheduler?)")
    if "error" in answer:
        exc = answer["error"]
        if isinstance(exc, (OSError, TimeoutError)):
            raise ClusterError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
        raise ClusterError(f"{address} did not answer as a Dask scheduler does "
                           f"({type(exc).__name__}: {exc})") from None
    return answer["client"]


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


def batch_size(case_seconds: list, remaining: int, threads: int, target: float = TASK_SECONDS) -> int:
    """The number of cases of the next task: as many as make `target` seconds of work at the
    mean wall time of the finished cases (`case_seconds`; one case while none has finished),
    but no more than leave the `remaining` cases not yet submitted IN_FLIGHT_PER_THREAD tasks
    per worker thread (`threads`), so that the work stays spread over the workers to the end
    and the study does not end waiting for one long batch; at least 1."""
    if not case_seconds:
        return 1
    mean = sum(case_seconds) / len(case_seconds)
    by_time = int(target / mean) if mean > 0 else remaining
    by_tail = remaining // (IN_FLIGHT_PER_THREAD * max(threads, 1))
    return max(1, min(by_time, by_tail))


def _result(future, alone: bool) -> list:
    """The rows a finished task gives; None when it was lost (not the fault of its cases); when
    every worker that ran it died (allowed-failures + 1 times, KilledWorker): for a task that
    ran alone on the cluster, the row of its one case, failed with that error, else the
    KilledWorker itself (the scheduler blames a death on every task the worker held, and which
    case crashed the process, if any, is not known: its cases are run again alone)."""
    try:
        return future.result()
    except CancelledError:        # given up by the stall monitor (or by Ctrl-C)
        return None
    except KilledWorker as exc:
        if not alone:
            return exc
        return [{"status": "failed", "worker": "", "wall_time_s": None,
                 "error": f"every worker running this case died, {exc.allowed_failures + 1} times "
                          f"(does the case crash the process?): {exc}"}]
    except Exception:
        return None


def run_study(study, *, out: str = RESULTS_DIR, resume: bool = False, scheduler: str = None,
              workers: int = None, client=None, progress: bool = True, batch: int = None) -> Outcome:
    """Runs the study's cases that the table lacks; returns the Outcome.  client: an existing
    distributed.Client to use instead of starting or connecting to one; batch: cases per Dask
    task (default: the study's `batch`; None there too: chosen by batch_size).  Raises
    TableError (the table is another study's, or in use), ClusterError."""
    table = Table(table_path(study, out), study.factor_names(), resume)
    try:
        outcome = Outcome(table=table.path, total=len(study.cases),
                          dropped_torn_line=table.dropped_torn_line)
        outcome.skipped, todo = pending_cases(study, table)
        remaining = len(study.cases) - outcome.skipped
        if remaining:
            started = time.perf_counter()
            context = contextlib.nullcontext(client) if client else dask_client(scheduler, workers)
            with context as active:
                plugin = install_fmus(active, study)
                outcome.timing["cluster_s"] = time.perf_counter() - started
                table.begin()      # (not before: a study that cannot start replaces no table)
                _execute(active, todo, remaining, table, outcome, plugin,
                         Progress(remaining, enabled=progress), batch or study.batch)
                if outcome.hung_workers and scheduler:    # a local cluster ends with the study
                    _restart(active, outcome.hung_workers)
        outcome.rows = table.rows
        return outcome
    finally:
        table.close()


def pending_cases(study, table) -> tuple:
    """(skipped, cases): how many of the study's cases the table holds, and an iterator over the
    others in the study's order, each made as it is taken (study.cases is a sequence that makes
    them).  A row is a case of the study when its key is that of the case of its point and
    system (one case made per row); a row that is not is looked for among the keys of every
    case (all made once, as a table of the study with other point numbers needs).  Raises
    TableError: rows that are no case of the study."""
    cases = study.cases
    done = bytearray(len(cases))     # 1 where the case of that position is in the table
    others = set()
    for row in table.rows:
        point, system = row.get("point"), row.get("system")
        if (isinstance(point, int) and not isinstance(point, bool) and 0 <= point < len(study.points)
                and system in study.systems and cases.at(point, system).key == row["case"]):
            done[cases.position(point, system)] = 1
        else:
            others.add(row["case"])
    if others:
        planned = {case.key for case in cases}
        foreign = others - planned
        if foreign:
            raise TableError(f"{table.path}: {len(foreign)} rows are not cases of this study (the "
                             "study file, a base scenario, an FMU or the code changed since): run "
                             "without --resume to start afresh")
    skipped = sum(done)

    def todo():
        for i in range(len(cases)):
            if not done[i]:
                case = cases[i]
                if case.key not in others:
                    yield case

    if others:       # a row's key under another point: its case is skipped where it is
        skipped += sum(1 for i in range(len(cases)) if not done[i] and cases[i].key in others)
    return skipped, todo()


def _restart(client, workers):
    """Restarts the workers a case past its timeout left busy (their nannies start them anew);
    a worker that cannot be restarted is reported, the study's rows are already safe."""
    try:
        client.restart_workers(sorted(workers), timeout=30)
    except Exception as exc:        # the rows are written; only the cluster's state is at stake
        print(f"warning: could not restart the workers {', '.join(sorted(workers))} that a hung "
              f"case left busy: {exc}", file=sys.stderr)


def _execute(client, todo, remaining, table, outcome, plugin, progress, batch=None):
    """Runs the cases of the iterator `todo` (`remaining` of them), taking them from it as
    batches are submitted, so that no more are made than are in flight."""
    started = time.perf_counter()
    pending = iter(todo)
    left = [remaining]                # cases not yet taken from `pending`
    alone = collections.deque()       # cases of a task whose workers died: run one at a time
    case_seconds = []                 # wall times of the finished cases, for batch_size
    flight = {}
    futures = as_completed(loop=client.loop)      # the study's client, not dask's default

    def threads():          # at least one batch in flight: with no worker it waits for one
        return max(sum(client.nthreads().values()), 1)

    def submit(count):
        for _ in range(count):
            # a case to run by itself on the cluster (a worker's death counts against every task
            # the worker holds) waits for the others to end, and the others wait for it
            if alone and flight or any(isolated for _, _, isolated in flight.values()):
                return
            isolated = bool(alone)
            if isolated:
                cases = [alone.popleft()]
            elif left[0]:
                size = min(batch or batch_size(case_seconds, left[0], capacity), left[0])
                cases = list(itertools.islice(pending, size))
                left[0] -= size
                if len(cases) < size:
                    raise RuntimeError(f"the study gave {size - len(cases)} cases fewer than it counted")
            else:
                return
            # the key names the cases, so that the scheduler's view shows what runs where
            future = client.submit(run_cases, [case.task for case in cases], plugin,
                                   key="cases-" + "-".join(case.key for case in cases))
            flight[future.key] = (cases, future, isolated)
            outcome.tasks += 1
            futures.add(future)

    stalled = threading.Event()

    def watch():
        """Gives the cases in flight up once the cluster has had no worker for
        NO_WORKER_SECONDS; as_completed has no timeout of its own."""
        alone_since = None
        while not done.wait(1.0):
            try:
                workers = client.nthreads()
            except Exception:         # the client itself went away: the loop ends by itself
                return
            if workers or not flight:
                alone_since = None
                continue
            alone_since = alone_since or time.monotonic()
            if time.monotonic() - alone_since > NO_WORKER_SECONDS:
                with lock:           # nothing is submitted after this
                    stalled.set()
                    in_flight = [future for _, future, _ in flight.values()]
                client.cancel(in_flight)
                return

    done, lock = threading.Event(), threading.Lock()   # lock: flight, while a batch is handled
    capacity = threads()
    outcome.workers = len(client.nthreads())
    checked = time.perf_counter()
    monitor = threading.Thread(target=watch, name="sweep-stall-monitor", daemon=True)
    monitor.start()
    try:
        with lock:
            submit(IN_FLIGHT_PER_THREAD * capacity)
        for finished in futures.batches():
            with lock:
                rows = []
                for future in finished:
                    cases, _, isolated = flight.pop(future.key)
                    results = _result(future, isolated)
                    if isinstance(results, KilledWorker):
                        alone.extend(cases)
                        continue
                    if results is None:
                        outcome.lost += len(cases)
                        continue
                    for case, result in zip(cases, results):
                        if result.pop(HUNG, False):
                            outcome.hung_workers.add(result["worker"])
                        row = {"case": case.key, "point": case.point, "system": case.system}
                        row.update(case.factors)
                        row.update(result)
                        rows.append(row)
                        outcome.ok += row["status"] == "ok"
                        outcome.failed += row["status"] != "ok"
                        if result.get("wall_time_s"):
                            case_seconds.append(result["wall_time_s"])
                if rows:
                    table.append(rows)
                if time.perf_counter() - checked > 5.0:      # the cluster may grow or shrink
                    capacity, checked = threads(), time.perf_counter()
                    outcome.workers = len(client.nthreads())
                if not stalled.is_set():
                    submit(max(IN_FLIGHT_PER_THREAD * capacity - len(flight), 0))
            progress.show(outcome, outcome.workers)
    except KeyboardInterrupt:
        outcome.interrupted = True
        client.cancel([future for _, future, _ in flight.values()])
    except BaseException:      # e.g. a point checked as its case is made (StudyError): the
        client.cancel([future for _, future, _ in flight.values()])   # finished rows are kept
        raise
    finally:
        done.set()
    if stalled.is_set():
        outcome.stalled = True
        print(f"error: the cluster had no worker for {NO_WORKER_SECONDS:.0f} s with cases in "
              "flight: gave them up", file=sys.stderr)
    outcome.timing["cases_s"] = time.perf_counter() - started
    progress.show(outcome, outcome.workers, final=True)
