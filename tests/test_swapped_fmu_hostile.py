"""An FMU swapped in (--fmu INSTANCE=FILE) that cannot run here is refused with one line naming
the file, the instance and why, instead of fmpy's traceback; what can run, runs: a ':' or a
byte that is not UTF-8 in a member name is a character of the name on this system."""
import os
import subprocess
import sys
import zipfile

import pytest
from conftest import ROOT, project_fmu

from cosim import archives


def variant(tmp_path, name, drop=None, edit=None, extra=None):
    """A copy of the project's EngineTC.fmu, members dropped, edited or added."""
    source, target = project_fmu("EngineTC"), str(tmp_path / name)
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w") as zout:
        for item in zin.infolist():
            if drop and drop(item.filename):
                continue
            data = zin.read(item.filename)
            zout.writestr(item, edit(item.filename, data) if edit else data)
        for member, data in (extra or {}).items():
            zout.writestr(member, data)
    return target


def run_with_engine(fmu, tmp_path):
    for stem in ("ATGearbox", "Vehicle"):
        project_fmu(stem)
    return subprocess.run([sys.executable, "cosim/run.py", "--transmission", "at", "--fmu",
                           f"engine={fmu}", "--out", str(tmp_path / "out")], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)


@pytest.mark.slow
@pytest.mark.parametrize("name, change, message", [
    ("nobin.fmu", {"drop": lambda n: n.startswith("binaries/")},
     "no binary for linux64 (it has no binaries): it cannot run here"),
    ("corrupt.fmu", {"edit": lambda n, d: d[:200] if n.endswith(".so") else d},
     "its binary cannot be loaded: "),
    ("wrongid.fmu", {"edit": lambda n, d: d.replace(b'modelIdentifier="EngineTC"',
                                                    b'modelIdentifier="Other"')
                     if n == "modelDescription.xml" else d},
     "no binaries/linux64/Other.so for its modelIdentifier 'Other' (that folder has EngineTC.so)"),
])
def test_an_fmu_whose_binary_cannot_run_here_is_refused_in_one_line(tmp_path, name, change,
                                                                     message):
    fmu = variant(tmp_path, name, **change)
    done = run_with_engine(fmu, tmp_path)
    assert done.returncode == 1, done.stderr
    assert "Traceback" not in done.stderr
    assert f"{fmu} (instance 'engine'): {message}" in done.stderr
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_member_names_with_a_colon_or_a_byte_that_is_not_utf8_are_unpacked(tmp_path):
    """fmpy's extract refused 'documentation/a:b.txt' with a traceback."""
    fmu = variant(tmp_path, "names.fmu", extra={"documentation/a:b.txt": b"colon",
                                                "documentation/x.txt": b"latin"})
    raw = open(fmu, "rb").read().replace(b"documentation/x.txt", b"documentation/\xff.txt")
    open(fmu, "wb").write(raw)
    folder = archives.extract(fmu, str(tmp_path / "unzipped"), archives.MAX_FMU_BYTES, "test")
    assert open(os.path.join(folder, "documentation", "a:b.txt"), "rb").read() == b"colon"
    names = os.listdir(os.path.join(folder, "documentation"))
    assert len([n for n in names if n.endswith(".txt") and n != "a:b.txt"]) == 1
    assert os.path.isfile(os.path.join(folder, "binaries", "linux64", "EngineTC.so"))


@pytest.mark.parametrize("member", ["/etc/x", "../x", "a/../../x", "C:/x", "a\\b"])
def test_a_member_that_would_land_outside_the_folder_is_refused(tmp_path, member):
    path = tmp_path / "evil.zip"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr(member, b"x")
    with pytest.raises(archives.ArchiveError, match="is not a relative path inside the archive"):
        archives.extract(str(path), str(tmp_path / "in"), 1 << 20, "test")
    assert not (tmp_path / "x").exists()


def test_extraction_stops_at_its_bound_whatever_the_headers_claim(tmp_path):
    path = tmp_path / "big.zip"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("a.bin", b"\0" * (3 << 20))
    with pytest.raises(archives.ArchiveError, match="unpacks to"):
        archives.extract(str(path), str(tmp_path / "in"), 1 << 20, "test")


FOREIGN = os.path.join(ROOT, "tests", "foreign_fmus")


@pytest.mark.slow     # builds an FMU with PythonFMU
@pytest.mark.parametrize("loop", ["compiled", "python"])
def test_a_run_held_by_an_fmu_call_that_never_returns_ends_at_its_timeout(tmp_path, loop):
    """HungEngine's doStep never returns once the run reaches 1 s (tests/foreign_fmus): the
    main thread sits in the FMU's call, where no Python signal handler runs."""
    for stem in ("ATGearbox", "Vehicle"):
        project_fmu(stem)
    built = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", "HungEngine.py",
                            "-d", str(tmp_path), "PyEngine.py", "engine_map.py",
                            "engine_slave.py"], cwd=FOREIGN, capture_output=True, text=True)
    assert built.returncode == 0, built.stderr
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "cosim/run.py", "--transmission", "at", "--fmu",
                           f"engine={tmp_path / 'HungEngine.fmu'}", "--loop", loop, "--timeout",
                           "3", "--out", str(out)], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 4, done.stderr
    assert "did not finish within --timeout 3 s" in done.stderr
    assert not out.exists() or not [p for p in out.iterdir() if not p.name.startswith(".")]


@pytest.mark.slow     # builds an FMU with PythonFMU
def test_a_foreign_fmu_that_fails_to_instantiate_is_reported_with_its_own_reason(tmp_path):
    """BrokenEngine's Python constructor raises (tests/foreign_fmus).  PythonFMU 0.7.0 logs the
    exception only to an instance made with loggingOn, which the master does not ask for: its
    report read "(no message)".  The master asks again with logging on, for the reason."""
    from cosim.slave import load_slave
    from cosim.system import MasterError
    built = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", "BrokenEngine.py",
                            "-d", str(tmp_path), "PyEngine.py", "engine_map.py",
                            "engine_slave.py"], cwd=FOREIGN, capture_output=True, text=True)
    assert built.returncode == 0, built.stderr
    fmu = tmp_path / "BrokenEngine.fmu"
    with pytest.raises(MasterError) as info:
        load_slave("engine", str(fmu), str(tmp_path / "work"))
    assert str(info.value) == (
        f"FMU 'engine' ({fmu}) could not be instantiated. Its log:\n"
        "    Fatal py exception encountered: [initialize] PyObject_Call\n"
        "    ValueError('the engine map is missing its full-load curve')")
    for stem in ("ATGearbox", "Vehicle"):
        project_fmu(stem)
    done = subprocess.run([sys.executable, "cosim/run.py", "--transmission", "at", "--fmu",
                           f"engine={fmu}", "--out", str(tmp_path / "out")], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 1, done.stderr
    assert "ValueError('the engine map is missing its full-load curve')" in done.stderr
    assert "(no message)" not in done.stderr


@pytest.mark.slow
@pytest.mark.parametrize("value", ["0", "-1", "inf", "nan", "ten"])
def test_a_timeout_that_is_not_a_positive_number_of_seconds_is_refused(value):
    done = subprocess.run([sys.executable, "cosim/run.py", "--transmission", "at", "--timeout",
                           value], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and "--timeout: must be a positive number of seconds" in done.stderr


def test_an_fmi3_fmu_without_a_binary_for_this_platform_is_refused_in_one_line(tmp_path):
    """The binary check is the loader's, for both standards."""
    import shutil

    from cosim.slave import load_slave
    from cosim.system import MasterError
    fmu = os.path.join(ROOT, "build", "fmus3", "EngineTC.fmu")
    assert os.path.isfile(fmu), f"{fmu}: run `make fmus` (it builds the FMI 3.0 FMUs too)"
    folder = tmp_path / "EngineTC.fmu"
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder)
    shutil.rmtree(folder / "binaries")
    with pytest.raises(MasterError, match="no binary for x86_64-linux .it has no binaries.: it cannot "
                                          "run here"):
        load_slave("engine", str(folder), str(tmp_path))
