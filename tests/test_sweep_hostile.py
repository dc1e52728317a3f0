"""A sweep's table as a hostile or unlucky user leaves it: a table of random bytes or of
another study is refused with the file named and left as it was, and no run loses an earlier
table. (The case key covering the code's version is in test_sweep_study.py.)"""
import os

import pytest

from cosim.sweep import TableError
from cosim.sweep.table import Table

ROW = {"case": "a1", "point": 0, "system": "at", "surface": "dry", "status": "ok",
       "wall_time_s": 1.0, "worker": "w", "error": ""}


def written_table(path, factors=("surface",), rows=(ROW,)):
    table = Table(str(path), list(factors), resume=False)
    table.begin()
    table.append([dict(r) for r in rows])
    table.close()
    return path


def test_a_table_of_random_bytes_is_refused_naming_the_file(tmp_path):
    path = tmp_path / "cases.csv"
    path.write_bytes(os.urandom(4096).replace(b"\n", b"") + b"\xff\xfe")
    before = path.read_bytes()
    with pytest.raises(TableError, match=f"{path}: not a table of a sweep"):
        Table(str(path), ["surface"], resume=True)
    assert path.read_bytes() == before


def test_another_studys_table_with_a_torn_line_is_refused_and_left_whole(tmp_path):
    """The refusal used to come after the torn last line had been cut off."""
    path = written_table(tmp_path / "cases.csv", factors=("payload",),
                         rows=[{**ROW, "payload": 0}])
    with open(path, "ab") as f:
        f.write(b"b2,1,at,1000,o")          # a write cut short
    before = path.read_bytes()
    with pytest.raises(TableError, match="are not those of this study"):
        Table(str(path), ["surface"], resume=True)
    assert path.read_bytes() == before


def test_the_torn_line_of_this_studys_table_is_dropped_on_resume(tmp_path):
    path = written_table(tmp_path / "cases.csv")
    whole = path.read_bytes()
    with open(path, "ab") as f:
        f.write(b"b2,1,at,we")
    table = Table(str(path), ["surface"], resume=True)
    assert table.dropped_torn_line and [r["case"] for r in table.rows] == ["a1"]
    table.close()
    assert path.read_bytes() == whole


def test_runs_without_resume_keep_every_earlier_table(tmp_path):
    """Two fresh runs used to keep only the last table before them."""
    path = tmp_path / "cases.csv"
    for case in ("a1", "a2", "a3"):
        written_table(path, rows=[{**ROW, "case": case}])
    kept = {name: path.parent.joinpath(name).read_text().splitlines()[1].split(",")[0]
            for name in ("cases.previous.csv", "cases.previous-2.csv")}
    assert kept == {"cases.previous.csv": "a1", "cases.previous-2.csv": "a2"}
    assert path.read_text().splitlines()[1].startswith("a3,")


def test_a_file_too_large_for_a_table_is_refused_before_it_is_read(tmp_path, monkeypatch):
    from cosim.sweep import table
    path = written_table(tmp_path / "cases.csv")
    monkeypatch.setattr(table, "MAX_TABLE_BYTES", 10)
    with pytest.raises(TableError, match="more than a sweep's table can hold"):
        Table(str(path), ["surface"], resume=True)


# ---- every case bounded ----



@pytest.mark.parametrize("body, message", [
    ('systems = ["at"]\n[factors]\nduration = [1e7]\n',
     r"'factors\.duration': 1e\+07 s of short at the step 0\.01 s are 1e\+09 macro steps; a case takes at "
     r"most 1000000"),
    ('systems = ["at"]\ntimeout = 0\n[factors]\nsurface = ["dry"]\n', "'timeout': must be a positive number"),
    ('systems = ["at"]\ntimeout = inf\n[factors]\nsurface = ["dry"]\n', "'timeout': must be a positive number"),
    ('systems = ["at"]\n[factors]\npayload = [1000.0]\n"vehicle.chassis.payload" = [0.0]\n',
     r"'factors\.vehicle\.chassis\.payload': sets 'vehicle\.chassis\.payload', which 'payload' sets"),
])
def test_a_study_that_cannot_be_bounded_or_labelled_right_is_refused(study_file, body, message):
    from cosim.sweep import StudyError, load
    from cosim.system import FMU_DIR
    path = study_file(body)
    with pytest.raises(StudyError, match=message):
        load(path, fmu_dir=FMU_DIR)


@pytest.mark.slow
def test_a_case_that_hangs_in_an_fmu_call_is_given_up_at_its_timeout(monkeypatch):
    """A doStep that never returns (here: the C library's sleep, in foreign code as an FMU's
    call is) no longer holds the worker: the case is recorded as failed at its timeout."""
    import ctypes
    import time

    from cosim import scenario as scenarios
    from cosim.algorithm import CoSimulation
    from cosim.sweep import worker
    libc = ctypes.CDLL(None)
    monkeypatch.setattr(CoSimulation, "__init__", lambda self, *a, **k: None)
    monkeypatch.setattr(CoSimulation, "run", lambda self, scenario: libc.sleep(60))
    task = worker.Task(system="at", scenario=scenarios.load("speed-control"), parameters={},
                       step=0.01, order="gauss-seidel", timeout=0.5)
    started = time.perf_counter()
    row = worker.simulate_case(task, "unused")
    assert time.perf_counter() - started < 5.0
    assert row["status"] == "failed" and row[worker.HUNG]
    assert "did not finish within its timeout of 0.5 s" in row["error"]


def _peer(answer):
    """A TCP server on a free loopback port that answers every connection with `answer`
    (bytes, or None to say nothing); returns its address and the socket to close."""
    import socket
    import threading
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)

    def serve():
        while True:
            try:
                conn, _ = server.accept()
            except OSError:
                return
            if answer is not None:
                conn.sendall(answer)

    threading.Thread(target=serve, daemon=True).start()
    return f"tcp://127.0.0.1:{server.getsockname()[1]}", server


@pytest.mark.slow
@pytest.mark.parametrize("answer, message", [
    (None, "did not complete its handshake within 1 s"),
    (b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n" * 3, "did not answer as a Dask"),
    (b"\xff" * 64, "did not answer as a Dask"),
])
def test_a_peer_that_is_not_a_scheduler_is_refused_in_bounded_time(answer, message):
    """A silent peer held the connection for as long as it lived (the handshake is outside
    distributed's connect timeout); an HTTP server made it allocate 3.07 EiB."""
    import time

    from cosim.sweep.runner import ClusterError, _connect
    address, server = _peer(answer)
    started = time.monotonic()
    try:
        with pytest.raises(ClusterError, match=message):
            _connect(address, seconds=1.0)
    finally:
        server.close()
    assert time.monotonic() - started < 6.0


@pytest.mark.parametrize("address", ["foo://127.0.0.1:8786", "tcp://127.0.0.1", "127.0.0.1",
                                      "tcp://:8786", "tcp://127.0.0.1:99999", "tcp://h:1/x"])
def test_a_scheduler_address_that_is_not_scheme_host_port_is_refused(address):
    from cosim.sweep.runner import ClusterError, dask_client
    with pytest.raises(ClusterError, match="is not SCHEME://HOST:PORT"):
        with dask_client(scheduler=address):
            pass


def test_a_scheduler_address_without_a_scheme_is_tcp():
    from cosim.sweep.runner import check_scheduler_address
    assert check_scheduler_address("127.0.0.1:8786") == "tcp://127.0.0.1:8786"


@pytest.mark.slow
def test_a_cluster_without_a_worker_is_given_up_and_resume_can_finish(study_file, tmp_path,
                                                                      monkeypatch):
    """A local worker that a crash killed may not come back (its nanny's restart timed out on
    a loaded machine): the study waited in as_completed for ever. Now the cases in flight are
    given up after NO_WORKER_SECONDS without a worker, and nothing is written for them."""
    import dask
    from conftest import project_fmu
    from distributed import Client, LocalCluster

    from cosim.sweep import load, run_study, runner
    from cosim.system import FMU_DIR
    for stem in ("EngineTC", "ATGearbox"):
        project_fmu(stem)
    monkeypatch.setattr(runner, "NO_WORKER_SECONDS", 2.0)
    study = load(study_file('systems = ["at"]\n[factors]\n"vehicle.chassis.m" = [2400.0, 2500.0]\n'),
                 fmu_dir=FMU_DIR)
    with dask.config.set(runner.WORKER_CONFIG), \
            LocalCluster(n_workers=0, processes=True, dashboard_address=None,
                         host="127.0.0.1") as cluster, Client(cluster) as client:
        outcome = run_study(study, out=str(tmp_path / "results"), client=client, progress=False)
    assert outcome.stalled and outcome.ok == outcome.failed == 0
    assert outcome.not_run == len(study.cases)
