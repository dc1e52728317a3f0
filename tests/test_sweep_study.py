"""Study files and designs of cosim.sweep: the points a design gives (against their
definitions), the case hash, and every kind of bad study file refused before any case runs
with the file, the key and the reason named."""
import dataclasses
import math
import os
from statistics import NormalDist

import pytest
from sweep_helpers import FMU_DIR, run_sweep

from cosim.sweep import StudyError, design, load
from cosim.sweep.design import Distribution, Levels, SpecificationError
from cosim.sweep.study import case_key

# ---- designs (pure) ----


def test_ranges_include_both_ends_and_keep_integers():
    assert design.parse({"start": 0, "stop": 6, "step": 3}) == Levels((0, 3, 6))
    assert design.parse({"start": 0.0, "stop": 0.3, "step": 0.1}).values == (0.0, 0.1, 0.2, 0.3)
    assert design.parse({"start": 2400, "stop": 3400, "num": 3}) == Levels((2400, 2900, 3400))
    assert design.parse({"start": 6, "stop": 0, "step": -3}).values == (6, 3, 0)
    assert design.parse({"start": 0, "stop": 1, "num": 3}).values == (0.0, 0.5, 1.0)


@pytest.mark.parametrize("spec, message", [
    ([], "empty"),
    ({"start": 0, "stop": 6, "step": 0}, "'step' must not be 0"),
    ({"start": 0, "stop": 6, "step": -1}, "empty"),
    ({"start": 0, "stop": 6}, "exactly one of 'step' and 'num'"),
    ({"start": 0, "stop": 6, "step": 1, "num": 3}, "exactly one of 'step' and 'num'"),
    ({"start": "a", "stop": 6, "step": 1}, "'start' must be a number"),
    ({"start": 0, "stop": 1e9, "step": 1e-3}, "more than"),
    ([1, "dry"], "mix number and string"),
    ([1.0, 2.0, 1.0], "given twice"),
    (2400.0, "single value"),
    ({"distribution": "uniform", "low": 2, "high": 1}, "must be below"),
    ({"distribution": "normal", "mean": 0, "sd": 0, "low": -1, "high": 1}, "'sd' must be positive"),
    ({"distribution": "normal", "mean": 0, "sd": 1}, "'low' missing"),
    ({"distribution": "lognormal", "low": 1, "high": 2}, "not one of"),
    ({"low": 1, "high": 2}, "a range"),
])
def test_bad_level_specifications(spec, message):
    with pytest.raises(SpecificationError, match=message):
        design.parse(spec)


def test_grid_is_every_combination_last_factor_fastest():
    points = design.grid({"a": Levels((1, 2)), "b": Levels(("x", "y", "z"))})
    assert points == [{"a": a, "b": b} for a in (1, 2) for b in ("x", "y", "z")]
    with pytest.raises(SpecificationError, match="latin-hypercube"):
        design.grid({"a": Distribution("uniform", 0.0, 1.0)})


def test_latin_hypercube_samples_each_stratum_once():
    n = 40
    uniform = Distribution("uniform", 2400.0, 3400.0)
    normal = Distribution("normal", -1.0, 3.0, mean=0.5, sd=1.0)
    points = design.latin_hypercube({"m": uniform, "g": normal, "s": Levels(("dry", "wet", "snow", "ice"))},
                                    n, seed=7)
    assert len(points) == n
    # uniform: one sample in each of the n equal slices of [low, high]
    strata = sorted(int((p["m"] - 2400.0) / 1000.0 * n) for p in points)
    assert strata == list(range(n))
    # truncated normal: one sample in each slice of equal probability between the bounds
    d = NormalDist(0.5, 1.0)
    a, b = d.cdf(-1.0), d.cdf(3.0)
    strata = sorted(int((d.cdf(p["g"]) - a) / (b - a) * n) for p in points)
    assert strata == list(range(n))
    assert all(-1.0 <= p["g"] <= 3.0 for p in points)
    # listed levels in equal shares
    assert sorted(sum(p["s"] == s for p in points) for s in ("dry", "wet", "snow", "ice")) == [10] * 4
    # reproducible with the seed, different with another
    assert design.latin_hypercube({"m": uniform}, n, seed=7) == [{"m": p["m"]} for p in points]
    assert design.latin_hypercube({"m": uniform}, n, seed=8) != [{"m": p["m"]} for p in points]


def test_case_key_changes_with_everything_that_determines_a_result(tmp_path):
    from cosim import scenario
    base = scenario.load("speed-control")
    args = ("at", {"surface": "wet"}, base, {"vehicle.chassis.m": 2400.0}, 0.01, "gauss-seidel",
            {"EngineTC": "1"}, "code-1")
    key = case_key(*args)
    assert case_key(*args) == key
    changed = [("cvt",) + args[1:], (args[0], {"surface": "snow"}) + args[2:],
               args[:2] + (base.with_changes(duration=20.0),) + args[3:],
               args[:3] + ({"vehicle.chassis.m": 2401.0},) + args[4:],
               args[:4] + (0.005,) + args[5:], args[:5] + ("jacobi",) + args[6:],
               args[:6] + ({"EngineTC": "2"},) + args[7:], args[:7] + ("code-2",)]
    assert len({case_key(*c) for c in changed} | {key}) == len(changed) + 1
    # where the files are is not what a case is: the same scenario elsewhere is the same case
    udds = scenario.load("udds")
    moved = udds.with_changes(path="/elsewhere/udds.toml",
                              cycle=dataclasses.replace(udds.cycle, path="/elsewhere/udds.csv"))
    assert case_key("at", {}, udds, {}, 0.01, "gauss-seidel", {}, "c") == \
        case_key("at", {}, moved, {}, 0.01, "gauss-seidel", {}, "c")


# ---- study files (need the FMUs' model descriptions) ----



@pytest.mark.slow
def test_grid_study_cases(study_file):
    path = study_file('systems = ["at", "cvt"]\n[factors]\nsurface = ["dry", "snow"]\n'
                      'grade_percent = [0, 6]\n"vehicle.chassis.m" = { start = 2400.0, stop = 3400.0, num = 3 }\n'
                      '"controller.kp" = [20.0]\n')
    study = load(path, fmu_dir=FMU_DIR)
    assert len(study.points) == 12 and len(study.cases) == 24
    assert len({c.key for c in study.cases}) == 24
    case = next(c for c in study.cases if c.factors == {"surface": "snow", "grade_percent": 6,
                                                        "vehicle.chassis.m": 2900.0, "controller.kp": 20.0}
                and c.system == "cvt")
    assert case.task.scenario.surface == "snow"
    assert case.task.scenario.grade == pytest.approx(math.atan(0.06), rel=1e-15)
    assert case.task.scenario.kp == 20.0 and case.task.scenario.duration == 10.0
    # the paper's vehicle set (the scenario's), with the factor over its 2400 kg
    assert case.task.all_parameters["vehicle.chassis.m"] == 2900.0
    assert case.task.all_parameters["vehicle.chassis.Cd"] == 0.29
    assert case.task.all_parameters["gearbox.transmission.lockUpControl.lockUp"] is False
    assert load(path, fmu_dir=FMU_DIR).cases[5].key == study.cases[5].key
    assert study.batch is None                       # cases per task: chosen as they run
    batched = study_file('systems = ["at", "cvt"]\nbatch = 5\n[factors]\nsurface = ["dry", "snow"]\n')
    assert load(batched, fmu_dir=FMU_DIR).batch == 5


def test_the_base_scenario_as_a_factor(study_file, tmp_path):
    study_file("")                       # writes short.toml beside the study
    path = tmp_path / "two.toml"
    path.write_text('systems = ["at"]\n[factors]\nscenario = ["short.toml", "full-throttle"]\n'
                    'surface = ["snow"]\n')
    study = load(str(path), fmu_dir=FMU_DIR)
    assert [(c.task.scenario.name, c.task.scenario.duration, c.task.scenario.closed_loop,
             c.task.scenario.surface) for c in study.cases] == [("short", 10.0, True, "snow"),
                                                                ("full-throttle", 100.0, False, "snow")]


def test_table_and_latin_hypercube_studies(study_file):
    study = load(study_file('systems = ["at"]\n[design]\ntype = "table"\n'
                            '[[design.cases]]\nsurface = "wet"\n"vehicle.chassis.m" = 2500.0\n'
                            '[[design.cases]]\nsurface = "ice"\n"vehicle.chassis.m" = 3000.0\n'), fmu_dir=FMU_DIR)
    assert [c.factors for c in study.cases] == [{"surface": "wet", "vehicle.chassis.m": 2500.0},
                                                {"surface": "ice", "vehicle.chassis.m": 3000.0}]
    mass = '{ distribution = "uniform", low = 2400.0, high = 3400.0 }'
    gain = '{ distribution = "normal", mean = 0.5, sd = 0.1, low = 0.3, high = 0.7 }'
    study = load(study_file('systems = ["at", "cvt"]\n[design]\ntype = "latin-hypercube"\nsamples = 5\nseed = 3\n'
                            f'[factors]\n"vehicle.chassis.m" = {mass}\n"controller.ki" = {gain}\n'), fmu_dir=FMU_DIR)
    assert len(study.cases) == 10
    assert all(2400.0 <= c.task.all_parameters["vehicle.chassis.m"] <= 3400.0 for c in study.cases)
    assert all(0.3 <= c.task.scenario.ki <= 0.7 for c in study.cases)


@pytest.mark.slow
def test_vehicle_payload_and_lockup_factors_set_the_fmu_start_values(study_file, tmp_path):
    """The values a case starts its FMUs with are the vehicle set's (cosim/data/vehicles/*.toml, as
    written there), the payload and lock-up of its factors, and an FMU parameter factor over
    them all."""
    study = load(study_file('systems = ["at", "cvt"]\n[factors]\nvehicle = ["paper", "hmmwv"]\n'
                            'payload = [0.0, 1000.0]\nlockup = [false, true]\n'), fmu_dir=FMU_DIR)
    assert len(study.cases) == 16 and len({c.key for c in study.cases}) == 16
    for case in study.cases:
        p, f = case.task.all_parameters, case.factors
        hmmwv = f["vehicle"] == "hmmwv"
        assert p["vehicle.chassis.m"] == (2676.0 if hmmwv else 2400.0)
        assert p["vehicle.chassis.Cd"] == (0.54 if hmmwv else 0.29)
        assert p["engine.engineTC.engine.T_rated"] == (393.0 if hmmwv else 320.0)
        assert p["vehicle.chassis.payload"] == f["payload"]       # not the hmmwv set's 200 kg
        assert p["gearbox.transmission.lockUpControl.lockUp"] is f["lockup"]
        assert (case.task.scenario.vehicle, case.task.scenario.payload) == (f["vehicle"], f["payload"])
    cvt_only = {k for c in study.cases if c.system == "cvt" for k in c.task.all_parameters} - \
        {k for c in study.cases if c.system == "at" for k in c.task.all_parameters}
    assert "gearbox.transmission.ratioLogic.N_coast" in cvt_only    # the set's [cvt] section

    # a set file beside the study, and an FMU parameter factor over the set's value
    (tmp_path / "truck.toml").write_text('description = "a heavier chassis"\n[chassis]\nm = 5000.0\n'
                                         'Cd = 0.7\n')
    study = load(study_file('systems = ["at"]\n[factors]\nvehicle = ["truck.toml", "hmmwv"]\n'
                            '"vehicle.chassis.Cd" = [0.6]\n'), fmu_dir=FMU_DIR)
    truck, hmmwv = (c.task.all_parameters for c in study.cases)
    assert (truck["vehicle.chassis.m"], truck["vehicle.chassis.Cd"]) == (5000.0, 0.6)
    assert (hmmwv["vehicle.chassis.m"], hmmwv["vehicle.chassis.Cd"]) == (2676.0, 0.6)
    assert "vehicle.chassis.payload" not in truck       # the set gives none, the scenario neither


def test_a_cycle_factor_changes_the_cycle_of_a_cycle_scenario(study_file, tmp_path):
    study_file("")
    path = tmp_path / "cycles.toml"
    path.write_text('scenario = "udds"\nsystems = ["cvt"]\n[factors]\ncycle = ["udds", "hwfet"]\n')
    study = load(str(path), fmu_dir=FMU_DIR)
    assert [(c.task.scenario.cycle.name, c.task.scenario.duration) for c in study.cases] == \
        [("udds", 1369.0), ("hwfet", 765.0)]
    assert all(c.task.scenario.driven and not c.task.scenario.closed_loop for c in study.cases)
    path.write_text('scenario = "udds"\nsystems = ["cvt"]\n[factors]\ncycle = ["udds", "moon.csv"]\n')
    with pytest.raises(StudyError, match=r"'factors\.cycle': with cycle = 'moon\.csv' the scenario "
                                         r"'udds' cannot be used: .*moon\.csv"):
        load(str(path), fmu_dir=FMU_DIR)


@pytest.mark.parametrize("body, message", [
    # unknown names: the file, the key and the closest existing FMU variables
    ('systems = ["at"]\n[factors]\n"vehicle.body.m" = [2400.0]\n',
     r"'factors\.vehicle\.body\.m': Vehicle\.fmu .* has no variable 'body\.m'; closest: vehicle\.chassis\.m"),
    ('systems = ["at"]\n[factors]\n"engine.Ie" = [0.2]\n', "closest: engine.engineTC.Ie"),
    ('systems = ["at"]\n[factors]\nmass = [2400.0]\n', "unknown factor.*closest: vehicle.chassis.m"),
    ('systems = ["at"]\n[factors]\nsurfaces = ["dry"]\n', "unknown factor.*closest: surface"),
    ('systems = ["at"]\nfactor = 1\n[factors]\nsurface = ["dry"]\n', "'factor': unknown key.*did you mean factors"),
    ('systems = ["at", "at-monolithic"]\n[factors]\n"engine.engineTC.Ie" = [0.2]\n',
     "system 'at-monolithic' has no instance 'engine'"),
    ('systems = ["at"]\n[factors]\n"vehicle.v" = [1.0]\n', "causality 'output'"),
    ('systems = ["at"]\n[factors]\n"vehicle.surface" = [2]\n', "use the factor 'surface'"),
    ('systems = ["bus"]\n[factors]\nsurface = ["dry"]\n', "unknown system 'bus'"),
    # empty list, range with step 0, wrong types
    ('systems = ["at"]\n[factors]\nsurface = []\n', "'factors.surface': the list of levels is empty"),
    ('systems = ["at"]\n[factors]\ngrade_percent = { start = 0, stop = 6, step = 0 }\n',
     "'factors.grade_percent': 'step' must not be 0"),
    ('systems = ["at"]\n[factors]\n"vehicle.chassis.m" = ["heavy"]\n', "'heavy' is not a value of the Real parameter"),
    ('systems = ["at"]\n[factors]\n"engine.solver.method" = [1.5]\n', "not a value of the Integer parameter"),
    ('systems = ["at"]\n[factors]\n"engine.solver.method" = { distribution = "uniform", low = 1, high = 3 }\n'
     '[design]\ntype = "latin-hypercube"\nsamples = 3\nseed = 1\n', "Integer: give it as a list or a range"),
    ('systems = ["at"]\n[factors]\nsurface = ["mud"]\n', r"'factors\.surface': with surface = 'mud'.*not one of dry"),
    ('systems = ["at"]\n[factors]\ngrade_percent = ["steep"]\n', "must be a number"),
    ('systems = ["at"]\n[factors]\n"controller.kp" = [true]\n', "'controller.kp': must be a number"),
    ('systems = ["at"]\n[factors]\nsurface = "dry"\n', "single value"),
    ('systems = "at"\n[factors]\nsurface = ["dry"]\n', "'systems': must be a non-empty list"),
    ('systems = ["at"]\nstep = 0.03\n[factors]\nsurface = ["dry"]\n', "does not divide the duration"),
    ('systems = ["at"]\nbatch = 0\n[factors]\nsurface = ["dry"]\n', "'batch': must be a positive number"),
    ('systems = ["at"]\nbatch = "big"\n[factors]\nsurface = ["dry"]\n', "'batch': .* or \"auto\""),
    ('systems = ["at"]\n[factors]\nsurface = { distribution = "uniform", low = 0, high = 1 }\n',
     "a grid needs levels"),
    ('systems = ["at"]\n[design]\ntype = "latin-hypercube"\nsamples = 4\n[factors]\nsurface = ["dry"]\n',
     "needs an integer 'seed'"),
    ('systems = ["at"]\n[design]\ntype = "spiral"\n[factors]\nsurface = ["dry"]\n', "'spiral' is not one of"),
    ('systems = ["at"]\n[design]\ntype = "table"\n[[design.cases]]\nsurface = "wet"\n[[design.cases]]\n'
     'surface = "wet"\n', "design points 0 and 1 are the same case"),
    ('systems = ["at"]\n[factors]\nsurface = ["dry"]\n[plots]\nheatmap = ["grade"]\n', "'plots.heatmap'"),
    # the vehicle, payload, lock-up and cycle factors
    ('systems = ["at"]\n[factors]\nvehicle = ["bus"]\n',
     r"'factors\.vehicle': with vehicle = 'bus' .*bus\.toml: no such vehicle set \(shipped: hmmwv, paper\)"),
    ('systems = ["at"]\n[factors]\npayload = [-5.0]\n', "'factors.payload': .*must not be negative"),
    ('systems = ["at"]\n[factors]\nlockup = ["on"]\n', "'factors.lockup': must be true .* or false"),
    ('systems = ["at"]\n[factors]\nlockup = { distribution = "uniform", low = 0, high = 1 }\n',
     "'lockup' takes a list of levels"),
    ('systems = ["at"]\n[factors]\ncycle = ["udds"]\n', "'factors.cycle': the base scenario 'short' drives no cycle"),
    ('systems = ["at"]\n[factors]\ncontroller = [{ kp = 1.0 }]\n"controller.kp" = [2.0]\n',
     "'factors.controller.kp': sets 'controller.kp', which 'controller' sets"),
])
def test_bad_study_files_are_refused_naming_the_key(study_file, body, message):
    path = study_file(body)
    with pytest.raises(StudyError, match=message) as error:
        load(path, fmu_dir=FMU_DIR)
    assert str(error.value).startswith(path + ": ")


@pytest.mark.slow     # an end-to-end run (a whole run or a CLI process)
def test_cli_refuses_a_bad_study_before_any_case_runs(study_file, tmp_path):
    path = study_file('systems = ["at"]\n[factors]\n"vehicle.body.m" = [2400.0, 2900.0]\n')
    out = tmp_path / "results"
    done = run_sweep(path, "--out", str(out))
    assert done.returncode == 2
    assert done.stderr.startswith(f"error: {path}: 'factors.vehicle.body.m'")
    assert "Traceback" not in done.stderr
    assert not os.path.exists(out)       # no table, nothing started
    done = run_sweep(path, "--out", str(out), "--batch", "0")
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "--batch must be a positive number of cases (got 0)" in done.stderr


@pytest.mark.slow     # an end-to-end run (a whole run or a CLI process)
def test_cli_names_an_output_it_cannot_write_and_a_study_it_cannot_find(study_file, tmp_path):
    path = study_file('systems = ["at"]\n[factors]\nsurface = ["dry"]\n')
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    done = run_sweep(path, "--out", str(blocker), "--quiet")
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert f"error: {blocker}/study/cases.csv: cannot write the table there" in done.stderr
    done = run_sweep("no-such-study")
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "no-such-study.toml: no such study (shipped: where-cvt-wins, where-cvt-wins-udds)" in done.stderr
