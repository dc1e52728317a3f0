"""cosim.sweep on a local Dask cluster: the rows are those of the same cases run one by one
in-process, to the last bit; a failing case is recorded with its message and the study goes
on; Ctrl-C keeps what finished and --resume completes the table without a duplicate; the
table survives a torn last line; each worker unzips the FMUs once, not per case."""
import os
import signal
import subprocess
import time
from types import SimpleNamespace

import pytest
from conftest import project_fmu
from sweep_helpers import (
    CRASHING_MASS,
    FMU_DIR,
    ROOT,
    data_rows,
    read_table,
    run_cases_crashing,
    run_sweep,
    sweep_command,
    write_cycle_scenario,
    write_study,
)

from cosim import scenario as scenarios
from cosim.cycle_table import lockup_changes
from cosim.simulation import simulate
from cosim.summary import summarize
from cosim.sweep import TableError, load, run_study, runner, table_path
from cosim.sweep.table import Table
from cosim.sweep.worker import FMUFiles, Task, code_digest, simulate_case


@pytest.fixture(autouse=True)
def fmus():
    for stem in ("EngineTC", "ATGearbox", "CVT", "Vehicle"):
        project_fmu(stem)


def expected_cell(value) -> str:
    return "" if value is None else repr(value)


@pytest.mark.slow
def test_local_cluster_rows_are_the_in_process_runs_to_the_bit(tmp_path):
    """8 cases (AT and CVT on a speed-control test and the start of the UDDS, each vehicle set,
    payload and lock-up setting somewhere) on 2 local workers, in batches of 3 cases per task,
    give the figures that cosim.simulation.simulate gives for the same runs here, to the last bit."""
    directory = str(tmp_path)
    write_cycle_scenario(directory)
    path = write_study(directory, 'systems = ["at", "cvt"]\n[design]\ntype = "table"\n' + "".join(
        f'[[design.cases]]\nscenario = "{s}"\nvehicle = "{v}"\npayload = {p}\nlockup = {str(lo).lower()}\n'
        for s, v, p, lo in (("short.toml", "paper", 0.0, False), ("short.toml", "hmmwv", 500.0, True),
                            ("udds-short.toml", "paper", 1000.0, True),
                            ("udds-short.toml", "hmmwv", 0.0, False))), scenario=None)
    study = load(path, fmu_dir=FMU_DIR)
    assert len(study.cases) == 8
    outcome = run_study(study, out=str(tmp_path / "results"), workers=2, progress=False, batch=3)
    assert (outcome.ok, outcome.failed, outcome.total) == (8, 0, 8)
    rows = read_table(table_path(study, str(tmp_path / "results")))
    assert len(rows) == 8 and len({r["case"] for r in rows}) == 8
    assert {r["case"] for r in rows} == {c.key for c in study.cases}
    assert all(r["worker"].startswith("tcp://127.0.0.1:") for r in rows)

    # the same runs, one by one in this process, as cosim/run.py makes them
    for row in rows:
        base = scenarios.load(os.path.join(directory, row["scenario"]))
        scenario = base.with_changes(vehicle=row["vehicle"], payload=float(row["payload"]))
        run = simulate(row["system"], scenario, fmu_dir=FMU_DIR, step=0.01, order="gauss-seidel",
                       changes=lockup_changes(row["lockup"] == "true"))
        result, checks, cycle = run.signals, run.checks, run.cycle_figures
        expected = {k: v for k, v in summarize(result, row["system"]).items()
                    if k not in ("run", "shift_events")}
        expected.update({k: v for k, v in cycle.items() if k not in ("cycle", "epa_excursions")})
        expected["bond_residual_max"] = max(b["relative"] for b in checks["bonds"])
        expected["energy_audit_excess"] = checks["vehicle"]["audit_excess"]
        assert set(expected) <= set(row)
        for key, value in expected.items():
            assert row[key] == expected_cell(value), (row["system"], row["scenario"], key)
        assert row["status"] == "ok" and row["error"] == ""
        assert float(row["bond_residual_max"]) < 0.01 and float(row["energy_audit_excess"]) <= 0.01
        driven = row["scenario"] == "udds-short.toml"
        assert (row["epa_violations"] != "") == driven and (row["j2951_RMSSE_kmh"] != "") == driven
        if driven:        # the driver keeps inside the EPA's speed tolerance on a dry flat road
            assert row["epa_violations"] == "0" and float(row["fuel_L_per_100km"]) > 0
        assert float(row["wall_time_s"]) > 0
    # each case's own wall time, not its batch's
    assert len({r["wall_time_s"] for r in rows}) == 8


@pytest.mark.slow
@pytest.mark.parametrize("batch", [[], ["--batch", "3"]], ids=["auto", "one-batch"])
def test_a_failing_case_is_recorded_with_its_message_and_the_study_goes_on(tmp_path, batch):
    # a zero wheel radius makes the Vehicle FMU's equations fail (not finite); with --batch 3
    # the failing case shares its task with the two others, which still run and are recorded
    path = write_study(str(tmp_path), 'systems = ["at"]\n[factors]\n"vehicle.chassis.R" = [0.465, 0.0, 0.5]\n')
    out = str(tmp_path / "results")
    done = run_sweep(path, "--out", out, "--workers", "2", "--quiet", *batch)
    assert done.returncode == 1, done.stderr
    assert "1 failed" in done.stdout
    rows = {r["vehicle.chassis.R"]: r for r in read_table(os.path.join(out, "study", "cases.csv"))}
    assert rows["0.0"]["status"] == "failed"
    assert "FMU 'vehicle' (Vehicle)" in rows["0.0"]["error"] and "not finite" in rows["0.0"]["error"]
    assert rows["0.0"]["fuel_kg"] == ""
    assert rows["0.465"]["status"] == rows["0.5"]["status"] == "ok"
    assert float(rows["0.5"]["fuel_kg"]) > 0
    if batch:
        assert len({r["worker"] for r in rows.values()}) == 1     # one task ran the three
    assert "## Cases that failed" in open(os.path.join(out, "study", "report", "summary.md")).read()


@pytest.mark.slow
def test_ctrl_c_keeps_what_finished_and_resume_completes_the_table(tmp_path):
    path = write_study(str(tmp_path), 'systems = ["at", "cvt"]\n[factors]\n'
                                      '"vehicle.chassis.m" = { start = 2400.0, stop = 3400.0, num = 12 }\n',
                       duration=600.0)   # 24 cases of 600 s (0.2-1 s each): the study outlasts
    # a client the machine's load starves (with 24 cases of 20 s, ms each, all could end before
    # Ctrl-C)
    out = str(tmp_path / "results")
    table = os.path.join(out, "study", "cases.csv")
    # a new session, as a terminal's foreground job: Ctrl-C reaches the whole process group,
    # and SIGINT is at its default as a shell sets it for a job (a process started with it
    # ignored keeps ignoring it, as a background job should; a test run started as a
    # background job of a shell without job control, `(make test &)`, ignores SIGINT in every
    # process, and the study ran to its end, exit status 0); one case a
    # task, so that rows come one by one (the automatic batch can make the whole study two
    # tasks, which then end together before Ctrl-C lands)
    process = subprocess.Popen(sweep_command(path, "--out", out, "--workers", "2", "--quiet",
                                             "--batch", "1"), cwd=ROOT,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True,
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 120
        while data_rows(table) < 3 and time.monotonic() < deadline and process.poll() is None:
            time.sleep(0.02)
        os.killpg(process.pid, signal.SIGINT)
        _, stderr = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    assert process.returncode == 130, stderr
    assert "interrupted" in stderr and "--resume" in stderr and "Traceback" not in stderr
    first = read_table(table)
    assert 3 <= len(first) < 24
    with open(table, "rb") as f:
        interrupted_content = f.read()

    done = run_sweep(path, "--out", out, "--workers", "2", "--resume", "--quiet")
    assert done.returncode == 0, done.stderr
    assert f"{len(first)} cases were already in the table" in done.stderr
    rows = read_table(table)
    study = load(path, fmu_dir=FMU_DIR)
    assert sorted(r["case"] for r in rows) == sorted(c.key for c in study.cases)   # all, once
    with open(table, "rb") as f:
        assert f.read().startswith(interrupted_content)     # the finished rows kept as they were

    # a changed study does not resume into the old table
    with open(path, "a") as f:
        f.write('"controller.kp" = [20.0]\n')
    refused = run_sweep(path, "--out", out, "--resume", "--quiet")
    assert refused.returncode == 2 and "are not those of this study" in refused.stderr


@pytest.mark.slow
def test_ctrl_c_while_the_report_is_written_says_so_and_keeps_the_table(tmp_path, monkeypatch,
                                                                        capsys):
    """A Ctrl-C after the last case, while the report is written (matplotlib: seconds): exit
    status 130 and a message that every case is in the table and --resume writes the report,
    no traceback (before: KeyboardInterrupt's traceback, killed by SIGINT)."""
    from cosim.sweep import __main__ as sweep_main
    from cosim.sweep import report

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr(report, "write_report", interrupted)
    path = write_study(str(tmp_path), 'systems = ["at"]\n[factors]\n'
                                      '"vehicle.chassis.m" = [2400.0, 3400.0]\n')
    out = str(tmp_path / "results")
    try:
        status = sweep_main.main([path, "--out", out, "--workers", "1", "--quiet"])
    except KeyboardInterrupt:
        pytest.fail("the KeyboardInterrupt escaped from the command line's main()")
    assert status == 130
    said = capsys.readouterr().err
    assert "interrupted while writing the report: all 2 cases are in" in said and "--resume" in said
    assert len(read_table(os.path.join(out, "study", "cases.csv"))) == 2


def test_ctrl_c_after_the_last_case_says_every_case_is_in_the_table(tmp_path, monkeypatch,
                                                                   capsys):
    """A Ctrl-C that the runner sees after its last case (nothing left to run): exit status
    130 and that every case is in the table, the report not written (before: "interrupted: 2 of
    2 cases ...; --resume runs the 0 others")."""
    from cosim.sweep import __main__ as sweep_main
    from cosim.sweep import runner
    table = str(tmp_path / "results" / "study" / "cases.csv")
    monkeypatch.setattr(runner, "run_study", lambda *args, **kwargs: runner.Outcome(
        table=table, total=2, ok=2, interrupted=True))
    path = write_study(str(tmp_path), 'systems = ["at"]\n[factors]\n'
                                      '"vehicle.chassis.m" = [2400.0, 3400.0]\n')
    assert sweep_main.main([path, "--out", str(tmp_path / "results"), "--quiet"]) == 130
    said = capsys.readouterr().err
    assert f"interrupted after the last case: all 2 cases are in {table}; run the study again " \
           "with --resume to write the report" in said and "the 0 others" not in said


def test_a_case_that_breaks_a_physical_law_is_implausible_with_its_figures(tmp_path):
    # at 0.5 s macro steps the coupling gives the body more energy than the engine gave
    scenario = scenarios.load(write_study(str(tmp_path), "") and os.path.join(str(tmp_path), "short.toml"))
    row = simulate_case(Task("at", scenario, {}, 0.5, "gauss-seidel"), FMU_DIR)
    assert row["status"] == "implausible"
    assert "more energy than the engine gave" in row["error"]
    assert row["energy_audit_excess"] > 0.01 and row["fuel_kg"] > 0
    assert simulate_case(Task("at", scenario, {}, 0.01, "gauss-seidel"), FMU_DIR)["status"] == "ok"


def test_table_drops_a_torn_last_line_and_keeps_exact_values(tmp_path):
    path = str(tmp_path / "cases.csv")
    table = Table(path, ["surface"], resume=False)
    table.begin()
    rows = [{"case": "a1", "point": 0, "system": "at", "surface": "dry", "status": "ok",
             "fuel_kg": 0.1 + 0.2, "time_to_90_kmh_s": None, "shifts": 4, "wall_time_s": 1e-300,
             "worker": "tcp://127.0.0.1:1", "error": ""},
            {"case": "b2", "point": 1, "system": "at", "surface": "wet", "status": "failed",
             "wall_time_s": 0.5, "worker": "tcp://127.0.0.1:1", "error": "line one\nline two"}]
    table.append(rows[:1])
    table.append(rows[1:])
    table.close()
    with open(path, "ab") as f:
        f.write(b"c3,2,at,snow,ok,0.2")              # a row cut short by a crash
    again = Table(path, ["surface"], resume=True)
    try:
        assert again.dropped_torn_line
        assert [r["case"] for r in again.rows] == ["a1", "b2"]
        assert again.rows[0]["fuel_kg"] == 0.1 + 0.2 and again.rows[0]["time_to_90_kmh_s"] is None
        assert again.rows[0]["shifts"] == 4 and again.rows[0]["wall_time_s"] == 1e-300
        assert again.rows[1]["error"] == "line one | line two"
    finally:
        again.close()
    with pytest.raises(TableError, match="are not those of this study"):
        Table(path, ["grade"], resume=True)
    with pytest.raises(TableError, match="another sweep"):
        first = Table(path, ["surface"], resume=True)
        try:
            Table(path, ["surface"], resume=True)
        finally:
            first.close()


def test_each_worker_unzips_the_fmus_once_and_cases_never_unzip(tmp_path, monkeypatch):
    stems = ("EngineTC", "ATGearbox", "Vehicle")
    files = {stem: open(os.path.join(FMU_DIR, stem + ".fmu"), "rb").read() for stem in stems}
    plugin = FMUFiles(files, "0123456789abcdef" * 4, code_digest())

    class Worker:        # what the plugin uses of a distributed.Worker
        address, local_directory = "tcp://127.0.0.1:1", str(tmp_path)
    plugin.setup(Worker())
    assert sorted(os.listdir(plugin.directory)) == sorted(s + ".fmu" for s in stems)
    assert all(os.path.isdir(os.path.join(plugin.directory, s + ".fmu", "binaries")) for s in stems)

    import cosim.archives

    def no_unzipping(*args, **kwargs):
        raise AssertionError("a case unzipped an FMU")
    monkeypatch.setattr(cosim.archives, "extract", no_unzipping)
    scenario = scenarios.load(write_study(str(tmp_path), "") and os.path.join(str(tmp_path), "short.toml"))
    for mass in (2400.0, 3000.0):
        row = simulate_case(Task("at", scenario, {"vehicle.chassis.m": mass}, 0.01, "gauss-seidel"),
                            plugin.directory)
        assert row["status"] == "ok", row["error"]
    plugin.teardown(Worker())
    assert not os.path.exists(plugin.directory)

    stale = FMUFiles(files, "f" * 64, "another version")
    with pytest.raises(RuntimeError, match="another version of the cosim package"):
        stale.setup(Worker())


@pytest.mark.slow
def test_a_case_that_kills_its_worker_twice_is_a_failed_row_and_a_lost_one_no_row():
    from distributed import KilledWorker

    from cosim.sweep.runner import _result

    class Future:
        def __init__(self, error):
            self.error = error

        def result(self):
            raise self.error
    killed = KilledWorker("cases-abc", SimpleNamespace(address="tcp://127.0.0.1:1"), 1)
    [row] = _result(Future(killed), alone=True)
    assert row["status"] == "failed" and "died, 2 times" in row["error"]
    assert _result(Future(killed), alone=False) is killed     # its cases: run again, each alone
    assert _result(Future(OSError("scheduler gone")), alone=False) is None    # rerun by --resume


def test_the_batch_size_grows_for_short_cases_and_stays_one_for_long_ones():
    from cosim.sweep.runner import IN_FLIGHT_PER_THREAD, TASK_SECONDS, batch_size
    assert TASK_SECONDS == 1.0 and IN_FLIGHT_PER_THREAD == 4
    assert batch_size([], 10000, 2) == 1                       # nothing finished: one case
    assert batch_size([0.01] * 5, 10000, 2) == 100             # 1 s of 10 ms cases
    assert batch_size([0.115, 0.125], 10000, 2) == 8           # the speed-control test
    assert batch_size([0.02, 0.18], 10000, 2) == 10            # the mean of mixed cases
    assert batch_size([0.6], 10000, 2) == 1 and batch_size([30.0], 10000, 64) == 1
    # the cases left make at least 4 tasks per worker thread: the tail is short tasks
    assert batch_size([0.01], 80, 2) == 10 and batch_size([0.01], 7, 2) == 1
    assert batch_size([0.01], 10000, 1000) == 2
    assert batch_size([0.0], 100, 1) == 25


def test_a_fresh_run_keeps_the_previous_table(tmp_path):
    path = str(tmp_path / "cases.csv")
    table = Table(path, ["surface"], resume=False)
    table.begin()
    table.append([{"case": "a1", "point": 0, "system": "at", "surface": "dry", "status": "ok",
                   "wall_time_s": 1.0, "worker": "w", "error": ""}])
    table.close()
    again = Table(path, ["surface"], resume=False)
    assert [r["case"] for r in read_table(path)] == ["a1"]          # untouched until it begins
    again.begin()
    again.close()
    assert [r["case"] for r in read_table(str(tmp_path / "cases.previous.csv"))] == ["a1"]
    assert read_table(path) == []


@pytest.mark.slow
def test_a_batch_that_kills_its_workers_runs_again_case_by_case(tmp_path, monkeypatch):
    """A batch whose worker dies twice (allowed-failures 1) is run again one case per task,
    each alone: the case that kills its worker is a failed row, the others of its batch are
    run (the scheduler blames a worker's death on every task the worker holds: run side by
    side, an innocent case would be failed too)."""
    monkeypatch.setattr(runner, "run_cases", run_cases_crashing)
    # the crashing case in the first batch of 3; 15 cases: some wait while it runs alone
    masses = [2400.0, CRASHING_MASS] + [2600.0 + 10.0 * k for k in range(13)]
    path = write_study(str(tmp_path), 'systems = ["at"]\n[factors]\n'
                                      f'"vehicle.chassis.m" = {masses}\n')
    study = load(path, fmu_dir=FMU_DIR)
    outcome = run_study(study, out=str(tmp_path / "results"), workers=1, progress=False, batch=3)
    rows = {r["vehicle.chassis.m"]: r for r in read_table(table_path(study, str(tmp_path / "results")))}
    assert (outcome.ok, outcome.failed, outcome.lost, len(rows)) == (14, 1, 0, 15)
    assert rows[repr(CRASHING_MASS)]["status"] == "failed"
    assert "died, 2 times" in rows[repr(CRASHING_MASS)]["error"]
    assert all(r["status"] == "ok" for m, r in rows.items() if m != repr(CRASHING_MASS))
