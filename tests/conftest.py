"""Shared fixtures: the exporter's test models and the HMMWV library's probe models
(modelica/HMMWV/Tests) built once per session; the paper's tables; the whole-vehicle
full-throttle runs shared by several test files."""
import ctypes
import os
import sys
import warnings

import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import printLogMessage
from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.logging import addLoggerProxy

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from fmus.cache import build_cached  # noqa: E402
from fmus.errors import ModelWarning  # noqa: E402

_PRINTING_LOGGER = fmi2CallbackLoggerTYPE(printLogMessage)   # alive for the whole session

MODELS = os.path.join(ROOT, "tests", "models")
TEST_MODELS = os.path.join(MODELS, "ExporterTests.mo")
INDEX_MODELS = os.path.join(MODELS, "IndexReductionTests.mo")
FMU_DIR = os.path.join(ROOT, "build", "fmus")
LIBRARY = os.path.join(ROOT, "modelica", "HMMWV")
# The test material beside the repository (../shared): the paper's tables in SI units, the
# Modelica Standard Library and its reference results.  A test that needs it fails without it.
SHARED = os.path.normpath(os.path.join(ROOT, "..", "shared"))
PAPER_TABLES = os.path.join(SHARED, "data", "paper-tables.toml")


def _builder(tmp_path_factory, folder, source, package):
    """build(name) -> path of the FMU of <package>.<name> from `source`, built once."""
    built = {}
    directory = tmp_path_factory.mktemp(folder)

    def build(name):
        if name not in built:
            path = str(directory / f"{name}.fmu")
            build_cached(source, f"{package}.{name}", path)
            built[name] = path
        return built[name]
    return build


def restore_fmpy_logger():
    """fmpy's native logger proxy forwards the messages of every FMU to the logger registered
    last (one static pointer), also those of an FMU run with fmpy's default callbacks: after a
    run with a logger of one's own it points at a callback freed with that run, and the next FMU
    that logs crashes the process (a segmentation fault).  This points it at fmpy's printing
    logger again."""
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _PRINTING_LOGGER
    addLoggerProxy(ctypes.byref(callbacks))


@pytest.fixture(autouse=True)
def fmpy_logger_restored():
    """After every test, fmpy's logger proxy points at its printing logger (restore_fmpy_logger):
    for loggers that tests pass to fmpy other than through simulate_logged."""
    yield
    restore_fmpy_logger()


def simulate_logged(fmu, **kwargs):
    """(result, log text) of fmpy's simulate_fmu(fmu, **kwargs) with a logger that collects the
    FMU's messages; result None if the run failed (fmpy raises a bare Exception for an FMU
    error).  fmpy's logger proxy is restored before it returns (restore_fmpy_logger), so that
    an FMU run later in the same test can log."""
    messages = []

    def logger(component, instance, status, category, message):
        messages.append(message.decode() if isinstance(message, bytes) else message)
    try:
        result = simulate_fmu(fmu, logger=logger, **kwargs)
    except Exception:  # noqa: BLE001
        result = None
    finally:
        restore_fmpy_logger()
    return result, "\n".join(messages)


@pytest.fixture(scope="session")
def test_fmu(tmp_path_factory):
    """build(name) -> path of the FMU of ExporterTests.<name>, built once per session."""
    return _builder(tmp_path_factory, "fmus", TEST_MODELS, "ExporterTests")


# path of an FMU a fixture built -> (source, class name): what fmi3_twin rebuilds in FMI 3.0
_BUILT_FROM = {}


def fmi3_twin(path):
    """The FMI 3.0 FMU of the model that the FMI 2.0 FMU at path (built by corpus_fmu) was
    built from, beside it, built once."""
    twin = path[:-len(".fmu")] + "-fmi3.fmu"
    if not os.path.exists(twin):
        source, name = _BUILT_FROM[path]
        build_cached(source, name, twin, fmi_version=3)
    return twin


@pytest.fixture(scope="session")
def corpus_fmu(tmp_path_factory):
    """build("Package.Model") -> path of the FMU of a model of tests/models/<Package>.mo (the
    corpus of one package per construct family), built once per session."""
    built = {}
    directory = tmp_path_factory.mktemp("corpus")

    def build(name):
        if name not in built:
            package = name.split(".")[0]
            path = str(directory / f"{name}.fmu")
            build_cached(os.path.join(MODELS, f"{package}.mo"), name, path)
            _BUILT_FROM[path] = (os.path.join(MODELS, f"{package}.mo"), name)
            built[name] = path
        return built[name]
    return build


@pytest.fixture(scope="session")
def index_fmu(tmp_path_factory):
    """build(name) -> path of the FMU of IndexReductionTests.<name>, built once per session
    (the exporter's warnings about them are tested in test_index_reduction, not repeated)."""
    build = _builder(tmp_path_factory, "index", INDEX_MODELS, "IndexReductionTests")

    def quietly(name):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ModelWarning)
            return with_library(build, name)
    return quietly


def with_library(function, *args):
    """function(*args) with modelica/ on MODELICAPATH, where rumoca finds the HMMWV library
    (tests/models/IndexReductionTests.mo uses it)."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("MODELICAPATH", os.path.join(ROOT, "modelica"))
        return function(*args)


@pytest.fixture(scope="session")
def probe_fmu(tmp_path_factory):
    """build(name) -> path of the FMU of HMMWV.Tests.<name> (probe models), built once."""
    return _builder(tmp_path_factory, "probes", LIBRARY, "HMMWV.Tests")


def project_fmu(stem):
    """Path of build/fmus/<stem>.fmu; skips the test when `make fmus` has not been run."""
    path = os.path.join(FMU_DIR, stem + ".fmu")
    if not os.path.exists(path):
        pytest.skip(f"{path} missing: run `make fmus` first")
    return path


@pytest.fixture(scope="session")
def paper_tables():
    import tomllib
    with open(PAPER_TABLES, "rb") as f:
        return tomllib.load(f)


@pytest.fixture(scope="session")
def full_throttle():
    """run(stem) -> the 100 s full-throttle run (10 ms) of build/fmus/<stem>.fmu, a
    whole-vehicle FMU, run once per session (cosim.verification.run_full_throttle)."""
    from cosim.verification import TRANSMISSIONS, run_full_throttle
    runs = {}

    def run(stem):
        if stem not in runs:
            project_fmu(stem)
            transmission = next(k for k, v in TRANSMISSIONS.items() if v == stem)
            runs[stem] = run_full_throttle(transmission, fmu_dir=FMU_DIR)
        return runs[stem]
    return run


# The runs of `make cycles` (whole cycles at cosim/cycle_table.py's step and tolerance) that
# several test files check: each is made once per test process, and each test that checks one
# is put in its run's xdist group (cycle_run_params), so that under `--dist loadgroup` (make
# test) all of a run's checks land in the process that made it.  The signals the checks read
# are kept (11 MB for a WLTC), not the run's every signal.
CYCLE_RUN_SIGNALS = ("time", "v", "x", "throttle", "brake", "fuel_mass", "fuel_rate")


def cycle_run_params(runs):
    """pytest.param(cycle, system, vehicle, lockup) of each run of `runs` (lockup None: the
    set's own), in the xdist group of its run and with its id as cycle-system-vehicle[-open or
    -lock-up]."""
    def run_id(cycle, system, vehicle, lockup):
        return "-".join([cycle, system, vehicle] + ([] if lockup is None else
                                                    ["lock-up" if lockup else "open"]))
    return [pytest.param(*run, id=run_id(*run),
                         marks=pytest.mark.xdist_group(f"cycle-run-{_cycle_run_key(*run)}"))
            for run in runs]


def _cycle_run_key(cycle, system, vehicle, lockup):
    from cosim.cycle_table import set_lockup
    return "-".join([cycle, system, vehicle, "lock-up" if lockup or (
        lockup is None and set_lockup(vehicle)) else "open"])


@pytest.fixture(scope="session")
def cycle_run():
    """run(cycle, system, vehicle, lockup=None) -> the cosim.simulation.SimulationResult of the
    whole cycle as make cycles runs it (lockup None: the vehicle set's own setting), with the
    signals of CYCLE_RUN_SIGNALS; made once per test process."""
    from cosim import scenario as scenarios
    from cosim.cycle_table import STEP, TOLERANCE, lockup_changes, set_lockup
    from cosim.simulation import simulate
    runs = {}

    def run(cycle, system, vehicle, lockup=None):
        key = _cycle_run_key(cycle, system, vehicle, lockup)
        if key not in runs:
            for stem in ("EngineTC", "ATGearbox", "AT4Gearbox", "CVT", "Vehicle"):
                project_fmu(stem)
            on = set_lockup(vehicle) if lockup is None else lockup
            result = simulate(system, scenarios.load(cycle).with_changes(vehicle=vehicle),
                              step=STEP, fmu_dir=FMU_DIR, tolerance=TOLERANCE, changes=lockup_changes(on))
            # copies: the signals are columns of one table, which a view would keep alive
            result.signals = {name: result.signals[name].copy() for name in CYCLE_RUN_SIGNALS}
            runs[key] = result
        return runs[key]
    return run


def run_with_read_only(directory, command, **kwargs):
    """subprocess.run(command, capture_output=True, text=True) with `directory` read-only to
    it: mode 0555 for an ordinary user; for root, who may write there anyway, a read-only bind
    mount in a private mount namespace (the test is skipped where unshare is not allowed)."""
    import shutil
    import subprocess
    if os.geteuid() != 0:
        os.chmod(directory, 0o555)
        try:
            return subprocess.run(command, capture_output=True, text=True, **kwargs)
        finally:
            os.chmod(directory, 0o755)
    mount = ["unshare", "--mount", "--propagation", "private", "sh", "-c",
             'mount --bind "$0" "$0" && mount -o remount,bind,ro "$0" "$0" && exec "$@"',
             str(directory)]
    if not shutil.which("unshare") or subprocess.run(mount + ["true"], capture_output=True).returncode:
        pytest.skip("root needs a private mount namespace (unshare) for a read-only directory")
    return subprocess.run(mount + [str(c) for c in command], capture_output=True, text=True,
                          **kwargs)


@pytest.fixture
def study_file(tmp_path):
    """write(body) -> the path of a sweep study file with that TOML body in tmp_path (and its
    scenario short.toml beside it, tests/sweep_helpers.write_study); the Vehicle FMU built,
    whose model description the studies' checks read."""
    from sweep_helpers import write_study
    project_fmu("Vehicle")

    def write(body):
        return write_study(str(tmp_path), body)
    return write


# A test parametrized by the FMI interface ("CoSimulation", "ModelExchange") runs both cases on
# one FMU, built once through the FMU cache: the cases go to one xdist group, so to one worker,
# one after the other.  Given to two workers at once (xdist hands out neighbouring tests
# together), the second waited on the cache's lock for the whole build of the first.
@pytest.hookimpl(tryfirst=True)   # before xdist's own hook reads the groups
def pytest_collection_modifyitems(config, items):
    for item in items:
        callspec = getattr(item, "callspec", None)
        if callspec is None or "interface" not in callspec.params or item.get_closest_marker("xdist_group"):
            continue
        others = ",".join(f"{k}={i}" for k, i in sorted(callspec.indices.items()) if k != "interface")
        # no "]" in the name: xdist takes what follows the last "@" as the group only after it
        item.add_marker(pytest.mark.xdist_group(f"{item.module.__name__}.{item.originalname}:{others}"))


# The check tier (`make check`: every test not marked slow) is what a developer runs after each
# change, so it must stay short: a test outside the slow tier that takes longer than this is
# named at the end of the run, to be marked slow or made cheaper.  A note, not a failure:
# durations depend on the machine's load.
CHECK_TIER_LIMIT_S = 1.0
_LONG_CHECK_TESTS = []


def pytest_runtest_logreport(report):
    if report.when == "call" and report.duration > CHECK_TIER_LIMIT_S and "slow" not in report.keywords:
        _LONG_CHECK_TESTS.append((report.duration, report.nodeid))


def pytest_terminal_summary(terminalreporter):
    if _LONG_CHECK_TESTS:
        terminalreporter.section(f"tests outside the slow tier that took over {CHECK_TIER_LIMIT_S:g} s")
        for duration, nodeid in sorted(_LONG_CHECK_TESTS, reverse=True):
            terminalreporter.write_line(f"{duration:6.2f} s  {nodeid}")


def systems_with_old_gearbox_name(directory) -> str:
    """The path of a copy of cosim/data/systems.toml, written into `directory`, whose gearbox
    instance is called `transmission`, as ours was before it became `gearbox` (the name
    OMSimulator does not strip: docs/interop.md): a user's file may still call it that."""
    with open(os.path.join(ROOT, "cosim", "data", "systems.toml")) as f:
        text = f.read()
    old = text.replace('["gearbox", ', '["transmission", ').replace('"gearbox.', '"transmission.')
    assert '"gearbox' not in old, "a use of the instance left unrenamed"
    path = os.path.join(str(directory), "old-names.toml")
    with open(path, "w") as f:
        f.write(old)
    return path
