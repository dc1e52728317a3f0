"""Streamed study designs (issue 18): a grid's and a Latin hypercube's points made when asked
for are the points by their definitions (each checked against an expectation computed here
without cosim.sweep.design, and against points the list-building implementation gave); a study
of a million points loads holding a small fraction of what its points as a list would take;
the checks a load makes per point are still made (a table's duplicate, a Latin hypercube's
repeated point, a scenario that only a combination of levels makes invalid); and resuming a
streamed study skips exactly the cases the table holds."""
import itertools
import json
import math
import sys
import tracemalloc
from statistics import NormalDist

import numpy as np
import pytest
from sweep_helpers import FMU_DIR, write_cycle_scenario, write_study

from cosim.sweep import StudyError, TableError, design, load, run_study, study
from cosim.sweep.design import Distribution, Levels
from cosim.sweep.runner import pending_cases
from cosim.sweep.table import Table

# ---- the points against their definitions ----


def expected_u(n: int, seed: int, factors: int) -> list:
    """Per factor, the n numbers u in [0, 1) of a Latin hypercube as its definition draws them:
    from numpy's default_rng(seed), per factor in order a permutation of the n strata, then n
    uniforms within them; u = (stratum + uniform) / n, here in Python's float arithmetic."""
    rng = np.random.default_rng(seed)
    columns = []
    for _ in range(factors):
        strata, within = rng.permutation(n), rng.random(n)
        columns.append([(int(s) + float(w)) / n for s, w in zip(strata, within)])
    return columns


def value_at(spec, u: float):
    """A factor's value at u, by the definitions: levels in equal shares of [0, 1); a uniform
    low + u (high - low); a normal truncated to [low, high] by its inverse CDF between the
    CDFs at the bounds (kept off 0 and 1, where the inverse is undefined)."""
    if isinstance(spec, Levels):
        return spec.values[min(int(u * len(spec.values)), len(spec.values) - 1)]
    if spec.kind == "uniform":
        return spec.low + u * (spec.high - spec.low)
    normal = NormalDist(spec.mean, spec.sd)
    a, b = normal.cdf(spec.low), normal.cdf(spec.high)
    p = min(max(a + u * (b - a), 1e-300), 1.0 - 1e-16)
    return min(max(normal.inv_cdf(p), spec.low), spec.high)


def test_grid_points_are_every_combination_in_order_made_by_index():
    factors = {"a": Levels((1, 2)), "b": Levels(("x", "y", "z")), "c": Levels((0.5, -1.0, 2.0, 7.5)),
               "d": Levels((True,))}
    points = design.grid(factors)
    expected = [dict(zip("abcd", values)) for values in itertools.product(*(f.values for f in factors.values()))]
    assert len(points) == len(expected) == 24
    for k, point in enumerate(expected):
        assert points[k] == point and points[k - 24] == point
    assert points[5:11] == expected[5:11] and list(points) == expected
    assert points[4] == {"a": 1, "b": "y", "c": 0.5, "d": True}
    with pytest.raises(IndexError):
        points[24]


# five points of this design as the implementation that built the list gave them (10d6a08)
BEFORE = [{"m": 2955.1371380490386, "g": 0.9526962241554693, "s": "dry"},
          {"m": 2445.0414379981185, "g": 0.46202151088393595, "s": "ice"},
          {"m": 3260.033256982245, "g": -0.5393420303948733, "s": "snow"},
          {"m": 2774.7106890792525, "g": 1.792657642823941, "s": "dry"},
          {"m": 3001.0530609131147, "g": 0.1276613693247305, "s": "snow"}]


@pytest.mark.parametrize("n, seed", [(5, 7), (40, 7), (97, 123)])
def test_latin_hypercube_points_are_the_definitions_to_the_bit(n, seed):
    factors = {"m": Distribution("uniform", 2400.0, 3400.0),
               "g": Distribution("normal", -1.0, 3.0, mean=0.5, sd=1.0),
               "s": Levels(("dry", "wet", "snow", "ice"))}
    points = design.latin_hypercube(factors, n, seed=seed)
    columns = expected_u(n, seed, len(factors))
    assert len(points) == n
    for k in range(n):
        expected = {name: value_at(spec, column[k]) for (name, spec), column in zip(factors.items(), columns)}
        assert points[k] == expected, k         # == on floats: the same bits
    if (n, seed) == (5, 7):
        assert list(points) == BEFORE


def test_a_table_design_is_its_points_as_written(study_file):
    rows = [{"surface": "wet", "vehicle.chassis.m": 2500.0}, {"surface": "ice", "vehicle.chassis.m": 3000.0},
            {"surface": "dry", "vehicle.chassis.m": 2500.0}]
    s = load(study_file('systems = ["at", "cvt"]\n[design]\ntype = "table"\n' + "".join(
        f'[[design.cases]]\nsurface = "{r["surface"]}"\n"vehicle.chassis.m" = {r["vehicle.chassis.m"]}\n'
        for r in rows)), fmu_dir=FMU_DIR)
    assert list(s.points) == rows
    assert [(c.point, c.system, c.factors) for c in s.cases] == \
        [(k, system, row) for k, row in enumerate(rows) for system in ("at", "cvt")]


# ---- a million points ----


def loaded_with_peak(path) -> tuple:
    """(study, peak bytes tracemalloc saw while loading it)."""
    tracemalloc.start()
    try:
        loaded = load(path, fmu_dir=FMU_DIR)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return loaded, peak


def materialised_bytes(point: dict, n: int) -> int:
    """A floor of what n such points take as a list of dicts: the dicts and their values alone
    (no Case, no scenario, no key)."""
    return n * (sys.getsizeof(point) + sum(sys.getsizeof(v) for v in point.values()))


# The bound: a tenth of a GB, under half of the points alone as a list of dicts (about 230 MB
# for three factors; the Cases with their keys and Tasks were GBs), and above the Latin
# hypercube's arrays (one u array of 8 MB per factor, and for the duplicate check one code
# column per factor, one sort order and flags: about 65 MB at the peak).
PEAK_BOUND = 100 * 2**20


@pytest.mark.slow     # over half a second (CONTRIBUTING.md)
def test_a_million_point_grid_loads_without_its_points(study_file):
    path = study_file('systems = ["at"]\n[factors]\n'
                      '"vehicle.chassis.m" = { start = 2000.0, stop = 2990.0, step = 10.0 }\n'
                      '"vehicle.chassis.Cd" = { start = 0.01, stop = 1.0, step = 0.01 }\n'
                      '"controller.kp" = { start = 10.0, stop = 39.7, step = 0.3 }\n')
    loaded, peak = loaded_with_peak(path)
    assert len(loaded.points) == len(loaded.cases) == 1_000_000
    # point 999 999 = 99 * 100^2 + 99 * 100 + 99: the last level of each factor
    last = loaded.cases[999_999]
    assert (last.point, last.factors) == (999_999, {"vehicle.chassis.m": 2990.0, "vehicle.chassis.Cd": 1.0,
                                                    "controller.kp": 39.7})
    assert last.task.all_parameters["vehicle.chassis.m"] == 2990.0 and last.task.scenario.kp == 39.7
    # 123 456 = 12 * 100^2 + 34 * 100 + 56
    assert loaded.points[123_456] == {"vehicle.chassis.m": 2120.0, "vehicle.chassis.Cd": 0.35,
                                      "controller.kp": 26.8}
    assert peak < PEAK_BOUND < materialised_bytes(last.factors, 1_000_000) / 2, peak


@pytest.mark.slow     # over half a second (CONTRIBUTING.md)
def test_a_million_point_latin_hypercube_loads_without_its_points(study_file):
    path = study_file('systems = ["at"]\n[design]\ntype = "latin-hypercube"\nsamples = 1000000\nseed = 5\n'
                      '[factors]\n"vehicle.chassis.m" = { distribution = "uniform", low = 2000.0, high = 3000.0 }\n'
                      'surface = ["dry", "wet", "snow", "ice"]\n'
                      '"vehicle.chassis.Cd" = { distribution = "uniform", low = 0.3, high = 0.6 }\n')
    loaded, peak = loaded_with_peak(path)
    assert len(loaded.points) == len(loaded.cases) == 1_000_000
    specs = [Distribution("uniform", 2000.0, 3000.0), Levels(("dry", "wet", "snow", "ice")),
             Distribution("uniform", 0.3, 0.6)]
    rng = np.random.default_rng(5)
    expected = {}
    for name, spec in zip(("vehicle.chassis.m", "surface", "vehicle.chassis.Cd"), specs):
        strata, within = rng.permutation(1_000_000), rng.random(1_000_000)
        expected[name] = value_at(spec, (int(strata[999_999]) + float(within[999_999])) / 1_000_000)
    last = loaded.cases[999_999]
    assert last.factors == expected and last.task.scenario.surface == expected["surface"]
    assert peak < PEAK_BOUND < materialised_bytes(last.factors, 1_000_000) / 2, peak


# ---- the checks a load makes per point ----


def test_a_table_design_duplicate_is_refused_at_its_first_repeat(study_file):
    body = ('systems = ["at"]\n[design]\ntype = "table"\n[[design.cases]]\nsurface = "wet"\n'
            '[[design.cases]]\nsurface = "dry"\n[[design.cases]]\nsurface = "wet"\n')
    path = study_file(body)
    with pytest.raises(StudyError) as error:
        load(path, fmu_dir=FMU_DIR)
    assert str(error.value) == (f"{path}: 'design.cases[2]': design points 0 and 2 are the same case "
                                "{'surface': 'wet'}")
    # an earlier point that cannot be used is named first, a later one after the duplicate
    with pytest.raises(StudyError, match=r"'design\.cases\[1\]\.surface': with surface = 'mud'"):
        load(study_file(body.replace('surface = "dry"', 'surface = "mud"')), fmu_dir=FMU_DIR)
    with pytest.raises(StudyError, match="design points 0 and 1 are the same case"):
        load(study_file((body + '[[design.cases]]\nsurface = "mud"\n').replace('"dry"', '"wet"')),
             fmu_dir=FMU_DIR)


def test_a_latin_hypercube_repeating_a_point_is_refused_at_the_first_repeat(study_file):
    path = study_file('systems = ["at"]\n[design]\ntype = "latin-hypercube"\nsamples = 12\nseed = 4\n'
                      '[factors]\nsurface = ["dry", "wet", "snow"]\nlockup = [false, true]\n')
    columns = expected_u(12, 4, 2)
    points = [{"surface": value_at(Levels(("dry", "wet", "snow")), columns[0][k]),
               "lockup": value_at(Levels((False, True)), columns[1][k])} for k in range(12)]
    seen, repeat = {}, None
    for k, point in enumerate(points):
        text = json.dumps(point, sort_keys=True)
        if text in seen:
            repeat = seen[text], k
            break
        seen[text] = k
    assert repeat        # 12 samples of 6 combinations
    with pytest.raises(StudyError) as error:
        load(path, fmu_dir=FMU_DIR)
    assert str(error.value) == (f"{path}: 'factors': design points {repeat[0]} and {repeat[1]} are the same "
                                f"case {points[repeat[1]]} (a latin hypercube over few levels repeats them: "
                                "use fewer samples or a grid)")


@pytest.mark.slow     # over half a second (CONTRIBUTING.md)
def test_a_combination_of_valid_levels_that_makes_no_scenario_is_refused(tmp_path, monkeypatch):
    """duration 1000 s is valid on the UDDS (1369 s) and 100 s on the HWFET (765 s); together,
    1000 s of the HWFET is not.  At load, as every combination is checked; with fewer
    combinations checked at load than the study has (EAGER_SCENARIOS), when the case of that
    combination is made, with the same message."""
    write_cycle_scenario(str(tmp_path))
    path = write_study(str(tmp_path), 'systems = ["at"]\n[factors]\ncycle = ["udds", "hwfet"]\n'
                                      'duration = [100.0, 1000.0]\n', scenario="udds-short.toml")
    message = (r"'factors': with cycle = 'hwfet', duration = 1000\.0 the scenario 'udds-short' cannot be "
               r"used: .*'duration': 1000 s is longer than the cycle hwfet \(765 s\)")
    with pytest.raises(StudyError, match=message):
        load(path, fmu_dir=FMU_DIR)
    monkeypatch.setattr(study, "EAGER_SCENARIOS", 3)
    loaded = load(path, fmu_dir=FMU_DIR)     # checked: each factor's first and last level
    assert [c.factors for c in loaded.cases[:3]] == [{"cycle": "udds", "duration": d} for d in (100.0, 1000.0)] + \
        [{"cycle": "hwfet", "duration": 100.0}]
    with pytest.raises(StudyError, match=message):
        loaded.cases[3]


# ---- resuming a streamed study ----


def row_of(case) -> dict:
    return {"case": case.key, "point": case.point, "system": case.system, **case.factors, "status": "ok",
            "fuel_kg": 0.1, "wall_time_s": 1.0, "worker": "tcp://here", "error": None}


def table_with(path, loaded, cases) -> Table:
    table = Table(str(path), loaded.factor_names(), resume=False)
    table.begin()
    table.append([row_of(c) for c in cases])
    table.close()
    return Table(str(path), loaded.factor_names(), resume=True)


def test_resume_skips_exactly_the_cases_the_table_holds(study_file, tmp_path):
    loaded = load(study_file('systems = ["at", "cvt"]\n[factors]\nsurface = ["dry", "wet", "snow"]\n'
                             'grade_percent = [0, 3]\n'), fmu_dir=FMU_DIR)
    every = list(loaded.cases)
    assert len(every) == 12
    done = (0, 3, 4, 11)
    table = table_with(tmp_path / "cases.csv", loaded, [every[k] for k in done])
    try:
        skipped, todo = pending_cases(loaded, table)
        assert skipped == 4
        assert [c.key for c in todo] == [c.key for k, c in enumerate(every) if k not in done]
    finally:
        table.close()
    # a row of a case under another point number (a table design reordered): skipped by its key
    moved = dict(row_of(every[5]), point=0)
    table = Table(str(tmp_path / "cases.csv"), loaded.factor_names(), resume=True)
    table.begin()
    table.append([moved])
    table.close()
    table = Table(str(tmp_path / "cases.csv"), loaded.factor_names(), resume=True)
    try:
        skipped, todo = pending_cases(loaded, table)
        assert skipped == 5
        assert [c.key for c in todo] == [c.key for k, c in enumerate(every) if k not in done + (5,)]
    finally:
        table.close()
    # a row of no case of the study
    table = table_with(tmp_path / "other.csv", loaded, [every[1]])
    table.rows.append(dict(row_of(every[2]), case="0" * 20))
    try:
        with pytest.raises(TableError, match="1 rows are not cases of this study"):
            pending_cases(loaded, table)
    finally:
        table.close()


def test_resume_of_a_finished_study_runs_nothing(study_file, tmp_path):
    """run_study with --resume on a table of every case: no cluster, every case skipped."""
    loaded = load(study_file('systems = ["at", "cvt"]\n[factors]\nsurface = ["dry", "wet"]\n'),
                  fmu_dir=FMU_DIR)
    out = tmp_path / "results"
    table_with(out / loaded.name / "cases.csv", loaded, list(loaded.cases)).close()
    outcome = run_study(loaded, out=str(out), resume=True, scheduler="tcp://127.0.0.1:1", progress=False)
    assert (outcome.total, outcome.skipped, outcome.not_run, outcome.tasks) == (4, 4, 0, 0)
    assert sorted(r["case"] for r in outcome.rows) == sorted(c.key for c in loaded.cases)


def test_a_million_point_study_resumes_taking_its_cases_one_by_one(study_file, tmp_path):
    """pending_cases of a 1e6-case study with a few rows done: the first cases to run come
    without the others being made."""
    loaded = load(study_file('systems = ["at"]\n[factors]\n'
                             '"vehicle.chassis.m" = { start = 2000.0, stop = 2999.0, num = 1000 }\n'
                             '"vehicle.chassis.Cd" = { start = 0.3, stop = 0.6, num = 1000 }\n'), fmu_dir=FMU_DIR)
    assert len(loaded.cases) == 1_000_000
    table = table_with(tmp_path / "cases.csv", loaded, [loaded.cases[k] for k in (0, 2, 999_999)])
    try:
        skipped, todo = pending_cases(loaded, table)
        assert skipped == 3
        assert [c.point for c in itertools.islice(todo, 3)] == [1, 3, 4]
    finally:
        table.close()
    assert math.isclose(loaded.points[999_999]["vehicle.chassis.Cd"], 0.6)


@pytest.mark.slow     # over half a second (CONTRIBUTING.md)
def test_start_values_are_the_vehicle_sets_with_the_payload_put_over(study_file):
    """The set's values are resolved once per set and lock-up and the payload put over them:
    each case's start values are cosim.vehicles.scenario_parameters of its scenario, entry for
    entry and in its order (the hmmwv set has a payload of its own, replaced in place)."""
    from cosim import vehicles
    from cosim.cycle_table import lockup_changes
    from cosim.system import load_systems
    loaded = load(study_file('systems = ["at", "cvt"]\n[factors]\nvehicle = ["paper", "hmmwv"]\n'
                             'payload = [0.0, 250.0, 1000.0]\nlockup = [false, true]\n'), fmu_dir=FMU_DIR)
    systems = load_systems()
    assert len(loaded.cases) == 24
    for case in loaded.cases:
        expected = vehicles.scenario_parameters(case.task.scenario, systems[case.system], FMU_DIR,
                                                lockup_changes(case.factors["lockup"]))
        assert list(case.task.base_parameters.items()) == list(expected.items())


@pytest.mark.slow     # an end-to-end run (a local cluster)
def test_a_point_that_fails_as_its_case_is_made_stops_the_study_with_exit_2(tmp_path, monkeypatch, capsys):
    """The study of test_a_combination_... with its fourth point left to its case: the CLI
    stops with the point's error and exit status 2, the table holds no row of that point."""
    from cosim.sweep.__main__ import main
    write_cycle_scenario(str(tmp_path), duration=20.0)
    path = write_study(str(tmp_path), 'systems = ["at"]\n[factors]\ncycle = ["udds", "hwfet"]\n'
                                      'duration = [10.0, 1000.0]\n', scenario="udds-short.toml")
    monkeypatch.setattr(study, "EAGER_SCENARIOS", 3)
    out = tmp_path / "results"
    assert main([path, "--out", str(out), "--workers", "1", "--quiet", "--batch", "1"]) == 2
    error = capsys.readouterr().err
    assert "error: " + path + ": 'factors': with cycle = 'hwfet', duration = 1000.0" in error
    assert "Traceback" not in error
    with open(out / "study" / "cases.csv") as f:
        assert all(",3,at," not in line for line in f)


@pytest.mark.slow     # an end-to-end run (a local cluster)
def test_the_runner_makes_a_case_only_when_it_submits_it(study_file, tmp_path):
    """30 cases on one local worker, one case a task: when each case is made, the table holds
    all but at most IN_FLIGHT_PER_THREAD of the cases made before it (those in flight): the
    cases are taken from the sequence as they are submitted, not all at the start."""
    import dataclasses
    from collections.abc import Sequence

    from sweep_helpers import data_rows

    from cosim.sweep import runner, table_path
    loaded = load(study_file('systems = ["at"]\n[factors]\n'
                             '"vehicle.chassis.m" = { start = 2000.0, stop = 2290.0, step = 10.0 }\n'), fmu_dir=FMU_DIR)
    out = tmp_path / "results"
    path = table_path(loaded, str(out))

    class Counting(Sequence):
        def __init__(self, cases):
            self.cases, self.ahead = cases, []

        def __len__(self):
            return len(self.cases)

        def __getitem__(self, i):
            self.ahead.append(len(self.ahead) - data_rows(path))     # made before it, not in the table
            return self.cases[i]

    counting = Counting(loaded.cases)
    outcome = run_study(dataclasses.replace(loaded, cases=counting), out=str(out), workers=1, progress=False,
                        batch=1)
    assert (outcome.ok, outcome.total, outcome.tasks) == (30, 30, 30)
    assert len(counting.ahead) == 30
    assert max(counting.ahead) <= runner.IN_FLIGHT_PER_THREAD
