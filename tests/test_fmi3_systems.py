"""The systems' SSP archives and the parameter studies with the FMI 3.0 FMUs (build/fmus3, `make
fmus`) in place of the FMI 2.0 ones: an archive of FMI 3.0 FMUs is valid SSP 1.0 and says what
the FMI 2.0 archive says (connectors, types, units, parameter sets), and runs, as the sweeps'
cases do, with the FMI 2.0 system's numbers to the last bit: the twins are one model.c over one
runtime, so anything else would be a fault of the FMI 3.0 path."""
import os
import zipfile

import numpy as np
import pytest
from conftest import FMU_DIR, ROOT
from fmpy import read_model_description
from lxml import etree
from sweep_helpers import read_table, run_sweep, write_study

from cosim import scenario as scenarios
from cosim import ssp
from cosim.algorithm import CoSimulation
from cosim.sweep import load
from cosim.sweep.worker import simulate_case
from cosim.system import load_systems

FMU3_DIR = os.path.join(ROOT, "build", "fmus3")
SYSTEMS = load_systems()
STEMS = ("EngineTC", "ATGearbox", "AT4Gearbox", "CVT", "Vehicle", "VehicleAT", "VehicleAT4",
         "VehicleCVT", ssp.DRIVER_FMU)
pytestmark = pytest.mark.skipif(
    not all(os.path.exists(os.path.join(d, f"{s}.fmu")) for d in (FMU_DIR, FMU3_DIR)
            for s in STEMS), reason="run `make fmus` first (both standards)")
SHORT = scenarios.parse({"description": "short speed-control test", "duration": 20.0,
                         "speed": {"time": [0.0, 12.0], "kmh": [90.0, 60.0]}}, "<test>", "short")


@pytest.fixture(scope="module")
def archives(tmp_path_factory):
    """archive(name, fmu_dir) -> the system exported with the SHORT scenario from fmu_dir."""
    directory = tmp_path_factory.mktemp("ssp3")
    done = {}

    def archive(name, fmu_dir):
        if (name, fmu_dir) not in done:
            tag = "fmi3" if fmu_dir == FMU3_DIR else "fmi2"
            done[(name, fmu_dir)] = ssp.export(SYSTEMS[name], SHORT,
                                               str(directory / f"{name}-{tag}.ssp"),
                                               fmu_dir=fmu_dir)
        return done[(name, fmu_dir)]
    return archive


def members(path) -> dict:
    """{member: bytes} of an archive, the SSD without its generationDateAndTime."""
    with zipfile.ZipFile(path) as z:
        found = {name: z.read(name) for name in z.namelist()}
    root = etree.fromstring(found[ssp.SSD])
    del root.attrib["generationDateAndTime"]
    found[ssp.SSD] = etree.tostring(root)
    return found


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_an_archive_of_fmi3_fmus_is_valid_and_says_what_the_fmi2_one_says(archives, name,
                                                                           tmp_path):
    """SSP 1.0 connectors know Real, Integer, Boolean, String and Enumeration, not FMI 3.0's
    Float64 and Int32 (the export wrote ssc:Float64, which the schema refuses)."""
    three, two = archives(name, FMU3_DIR), archives(name, FMU_DIR)
    assert ssp.validate(three) == []
    a, b = members(three), members(two)
    assert sorted(a) == sorted(b)
    for member in a:
        if member.endswith(".fmu"):
            for found, version in ((a, "3.0"), (b, "2.0")):
                path = tmp_path / f"{version}-{os.path.basename(member)}"
                path.write_bytes(found[member])
                assert read_model_description(str(path)).fmiVersion == version, member
        else:
            assert a[member] == b[member], member


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_an_archive_of_fmi3_fmus_runs_with_the_fmi2_systems_numbers(archives, name):
    """export (FMI 3.0 FMUs) -> import -> run: the TOML system's numbers with the FMI 2.0 FMUs,
    bit for bit, every recorded signal."""
    system = ssp.load(archives(name, FMU3_DIR))
    theirs = CoSimulation(system, step=system.step).run(SHORT)
    ours = CoSimulation(SYSTEMS[name], step=0.01, fmu_dir=FMU_DIR).run(SHORT)
    assert list(theirs) == list(ours)
    for signal in ours:
        assert np.array_equal(theirs[signal], ours[signal], equal_nan=True), signal


@pytest.mark.slow
def test_the_driver_fmu_of_an_fmi3_archive_drives_as_the_fmi2_one(archives):
    """The speed controller FMU in FMI 3.0, stepped by our master (--driver fmu)."""
    open_loop = scenarios.parse({"duration": SHORT.duration,
                                 "throttle": {"time": [0.0], "percent": [0.0]}}, "<test>", "exp")
    runs = [CoSimulation(ssp.load(archives("cvt", d), driver="fmu")).run(open_loop)
            for d in (FMU3_DIR, FMU_DIR)]
    for signal in runs[1]:
        assert np.array_equal(runs[0][signal], runs[1][signal], equal_nan=True), signal
    assert runs[0]["v"].max() * 3.6 > 85.0      # the driver FMU drove it


STUDY = ('systems = ["at", "cvt"]\nstep = 0.01\n[factors]\n"vehicle.chassis.m" = [2400.0, 2650.5]\n'
         "lockup = [false, true]\n")


@pytest.mark.slow
def test_a_study_on_fmi3_fmus_takes_their_parameters_as_factors_and_gives_the_fmi2_rows(tmp_path):
    """A factor on an FMU parameter: an FMI 3.0 Float64 is the Real the study knows (it was
    refused as 'a Float64 ... only Real, Integer and Boolean parameters can be factors').  The
    cases are other cases (their key covers the FMU files) and give the same rows."""
    path = write_study(str(tmp_path), STUDY)
    three, two = load(path, fmu_dir=FMU3_DIR), load(path, fmu_dir=FMU_DIR)
    assert len(three.cases) == len(two.cases) == 8
    assert not {c.key for c in three.cases} & {c.key for c in two.cases}
    for a, b in zip(three.cases, two.cases):
        assert (a.system, a.factors) == (b.system, b.factors)
        rows = [simulate_case(c.task, d) for c, d in ((a, FMU3_DIR), (b, FMU_DIR))]
        for row in rows:
            assert row.pop("wall_time_s") > 0
        assert rows[0]["status"] == "ok", rows[0]["error"]
        assert rows[0] == rows[1], (a.system, a.factors)


@pytest.mark.slow     # a sweep on a local Dask cluster, twice
def test_the_sweep_command_on_fmi3_fmus_writes_the_fmi2_table(tmp_path):
    """`python -m cosim.sweep STUDY --fmu-dir build/fmus3` on two workers: the FMU files
    travel to the workers and are unzipped there, and every cell but the case key, the wall
    time and the worker is that of the FMI 2.0 study's table."""
    path = write_study(str(tmp_path), STUDY)
    tables = {}
    for tag, directory in (("fmi3", FMU3_DIR), ("fmi2", FMU_DIR)):
        out = tmp_path / tag
        done = run_sweep(path, "--fmu-dir", directory, "--out", str(out), "--workers", "2")
        assert done.returncode == 0, done.stderr
        rows = read_table(out / "study" / "cases.csv")
        tables[tag] = sorted(rows, key=lambda r: (int(r["point"]), r["system"]))
    assert len(tables["fmi3"]) == len(tables["fmi2"]) == 8
    skip = {"case", "wall_time_s", "worker"}
    for a, b in zip(tables["fmi3"], tables["fmi2"]):
        assert a["status"] == "ok" and a["case"] != b["case"]
        assert {k: v for k, v in a.items() if k not in skip} == \
            {k: v for k, v in b.items() if k not in skip}


@pytest.mark.slow     # the command line, every system
def test_the_export_command_writes_archives_of_fmi3_fmus(tmp_path):
    """`python -m cosim.ssp export --all --fmu-dir build/fmus3` (what `make ssp` runs for
    build/ssp3): an archive per system, each valid."""
    import subprocess
    import sys
    done = subprocess.run([sys.executable, "-m", "cosim.ssp", "export", "--all", "-o",
                           str(tmp_path), "--fmu-dir", FMU3_DIR], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    written = sorted(p for p in os.listdir(tmp_path) if p.endswith(".ssp"))
    assert len(written) == len(SYSTEMS)
    for name in written:
        assert ssp.validate(str(tmp_path / name)) == [], name
        with zipfile.ZipFile(tmp_path / name) as z:
            fmus = [m for m in z.namelist() if m.endswith(".fmu")]
            for member in fmus:
                (tmp_path / "x.fmu").write_bytes(z.read(member))
                assert read_model_description(str(tmp_path / "x.fmu")).fmiVersion == "3.0"
