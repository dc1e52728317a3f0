"""The systems in the FMI ecosystem's formats: SSP 1.0 export (valid against the standard's
schemas, run by libcosim and fmpy with the numbers of our master), import (a round trip gives
the TOML system's numbers), FMUs of another producer swapped in, and the master's check of every
connection (variable, causality, type, unit) before a run."""
import csv
import dataclasses
import functools
import os
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from conftest import FMU_DIR, ROOT, systems_with_old_gearbox_name
from lxml import etree

from cosim import fmi3, libcosim, ssp, vehicles, wiring
from cosim import scenario as scenarios
from cosim.algorithm import CoSimulation
from cosim.simulation import load_system
from cosim.system import MasterError, load_systems

SYSTEMS = load_systems()
FOREIGN = os.path.join(ROOT, "tests", "foreign_fmus")
HAVE_FMUS = all(os.path.exists(os.path.join(FMU_DIR, f"{stem}.fmu")) for stem in (
    "EngineTC", "ATGearbox", "CVT", "Vehicle", "VehicleAT", "VehicleCVT", ssp.DRIVER_FMU))
pytestmark = pytest.mark.skipif(not HAVE_FMUS, reason="run `make fmus` first")
# 20 s: the launch at full throttle (the integral held by the anti-windup), 90 km/h, the step
# down to 60 km/h at 12 s (the throttle saturated at 0 %)
SHORT = scenarios.parse({"description": "short speed-control test", "duration": 20.0,
                         "speed": {"time": [0.0, 12.0], "kmh": [90.0, 60.0]}}, "<test>", "short")
SUPPLIER_MAP = {"engine.pedal": "engine.throttle", "engine.turbine_speed": "engine.w_turbine",
                "engine.turbine_torque": "engine.tau_turbine",
                "engine.engine_speed": "engine.w_engine",
                "engine.engine_torque": "engine.tau_engine", "engine.fuel_flow": "engine.fuel_rate",
                "engine.fuel_used": "engine.fuel_mass"}


# the open-loop scenario under which a system's own driver FMU does the driving
OWN_DRIVER = scenarios.parse({"duration": SHORT.duration, "throttle": {"time": [0.0], "percent": [0.0]}},
                             "<test>", "experiment")


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """export(name, step=0.01) -> path of the system exported with the SHORT scenario."""
    directory = tmp_path_factory.mktemp("ssp")
    done = {}

    def export(name, step=0.01):
        if (name, step) not in done:
            done[(name, step)] = ssp.export(SYSTEMS[name], SHORT, str(directory / f"{name}-{step}.ssp"),
                                            step=step)
        return done[(name, step)]
    return export


@pytest.fixture(scope="module")
def foreign_fmus(tmp_path_factory):
    """{name: path} of PyEngine.fmu and SupplierEngine.fmu, built by PythonFMU from
    tests/foreign_fmus (an FMU producer other than ours)."""
    directory = tmp_path_factory.mktemp("foreign")
    for model in ("PyEngine", "SupplierEngine"):
        built = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", f"{model}.py",
                                "-d", str(directory), "engine_map.py", "engine_slave.py"],
                               cwd=FOREIGN, capture_output=True, text=True)
        assert built.returncode == 0, built.stderr
    return {model: str(directory / f"{model}.fmu") for model in ("PyEngine", "SupplierEngine")}


# ---- export ----

@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_every_exported_archive_is_valid_ssp(exported, name):
    from fmpy.ssp.ssd import read_ssd
    path = exported(name)
    assert ssp.validate(path) == []
    read_ssd(path, validate=True)   # fmpy's reader, with the schemas of the .ssd and .ssv
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
    stems = {source for _, source in SYSTEMS[name].instances} | {ssp.DRIVER_FMU}
    assert {f"resources/{s}.fmu" for s in stems} <= names
    assert {"SystemStructure.ssd", "resources/driver.ssv", "resources/vehicle.ssv"} <= names


def test_validation_reports_what_is_wrong(exported, tmp_path):
    """A connector of a kind SSP does not have and a component whose FMU is missing."""
    with zipfile.ZipFile(exported("at")) as z:
        ssd = z.read("SystemStructure.ssd").decode()
    broken = tmp_path / "broken.ssp"
    with zipfile.ZipFile(broken, "w") as z:
        z.writestr("SystemStructure.ssd", ssd.replace('kind="output"', 'kind="sideways"', 1))
    problems = ssp.validate(str(broken))
    assert any("sideways" in p for p in problems)
    assert any("resources/EngineTC.fmu' is not in the archive" in p for p in problems)
    with pytest.raises(MasterError, match="is not a valid SSP archive"):
        ssp.load(str(broken))


def test_exported_system_says_what_it_is(exported):
    """Connectors with causality, type and unit; the scenario's parameters bound; the stop time
    and the macro step (OSP's annotation, which libcosim reads)."""
    with zipfile.ZipFile(exported("at", 0.005)) as z:
        root = etree.fromstring(z.read("SystemStructure.ssd"))
        driver = etree.fromstring(z.read("resources/driver.ssv"))
    ns = ssp.NS
    engine = root.find("ssd:System/ssd:Elements/ssd:Component[@name='engine']", ns)
    w = engine.find("ssd:Connectors/ssd:Connector[@name='w_engine']", ns)
    assert w.get("kind") == "output" and w.find("ssc:Real", ns).get("unit") == "rad/s"
    gear = root.find(".//ssd:Component[@name='gearbox']//ssd:Connector[@name='gear']", ns)
    assert gear.find("ssc:Integer", ns) is not None
    assert root.find("ssd:Units/ssc:Unit[@name='rad/s']/ssc:BaseUnit", ns).attrib == {"rad": "1", "s": "-1"}
    experiment = root.find("ssd:DefaultExperiment", ns)
    assert float(experiment.get("stopTime")) == 20.0
    assert float(experiment.find(".//osp:FixedStepAlgorithm", ns).get("baseStepSize")) == 0.005
    values = {p.get("name"): p[0].get("value") for p in driver.iterfind(".//ssv:Parameter", ns)}
    assert values["samplePeriod"] == "0.005" and values["profileTimes[2]"] == "12.0"
    assert values["profileValues[1]"] == "90.0" and values["kp"] == "25.0"


@pytest.mark.slow
@pytest.mark.parametrize("name", ["at", "cvt"])
def test_libcosim_runs_the_exported_system_as_our_master_does_in_jacobi_order(exported, name):
    """libcosim loads the archive itself (components, connections, parameter sets, macro step)
    and steps it Jacobi-fashion; our master running the same archive with the driver FMU in
    Jacobi order must give its numbers, and in Gauss-Seidel order must not."""
    path = exported(name)
    system = ssp.load(path, driver="fmu")
    signals = {"v": "vehicle.v", "w_engine": "engine.w_engine", "fuel_mass": "engine.fuel_mass",
               "driver.throttle": "driver.throttle"}
    _, theirs = libcosim.run_ssp(path, 2000, signals)
    jacobi = CoSimulation(system, step=system.step, order="jacobi").run(OWN_DRIVER)
    seidel = CoSimulation(system, step=system.step).run(OWN_DRIVER)
    for signal, scale in (("v", 1e-8), ("w_engine", 1e-6), ("fuel_mass", 1e-10),
                          ("driver.throttle", 1e-9)):
        assert np.max(np.abs(jacobi[signal][1:] - theirs[signal])) < scale, signal
    assert np.ptp(theirs["driver.throttle"]) > 0.9        # saturated at both ends: it drove
    assert np.max(np.abs(seidel["v"][1:] - theirs["v"])) > 1e-3


@pytest.mark.slow
@pytest.mark.parametrize("name", ["at", "cvt"])
def test_the_driver_fmu_drives_as_the_masters_controller_does(exported, name):
    """The speed controller as an FMU, stepped first in Gauss-Seidel order, gives the numbers of
    the master's own controller (cosim/controller.py) bit for bit: the same anti-windup, the
    same sampling."""
    system = ssp.load(exported(name), driver="fmu")
    theirs = CoSimulation(system, step=0.01).run(OWN_DRIVER)
    ours = CoSimulation(SYSTEMS[name], step=0.01).run(SHORT)
    for signal in ("v", "w_engine", "fuel_mass", "ratio"):
        assert np.array_equal(theirs[signal], ours[signal]), signal
    assert np.allclose(100 * theirs["driver.throttle"][1:], ours["throttle"][1:], rtol=0, atol=1e-12)
    assert np.all(np.isnan(theirs["throttle"]))   # the master drove nothing itself


def fmpy_run(path, step):
    """fmpy.ssp's simulation of an archive with the parameter sets it binds (fmpy reads them
    but applies only a parameter set it is given); its rows are labelled with the start time
    of the step whose end values they hold."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet, find_components, read_ssd
    bound = ParameterSet(name="bound")
    for c in find_components(read_ssd(path).system):
        for binding in c.parameterBindings:
            for values in binding.parameterValues:
                bound.parameters += [Parameter(name=f"{c.name}.{p.name}", type=p.type,
                                               value=p.value) for p in values.parameters]
    return simulate_ssp(path, stop_time=SHORT.duration, step_size=step, parameter_set=bound)


@pytest.mark.slow     # an end-to-end run (a whole run or a CLI process)
@pytest.mark.parametrize("name", ["at", "cvt"])
def test_fmpy_runs_the_exported_system_within_its_coupling_error(exported, name):
    """fmpy's SSP simulation steps Jacobi-fashion from all inputs at zero (no initial
    exchange), so it differs from the whole-vehicle FMU by its coupling error: first order in
    the macro step (half the step, half the error) and, at 10 ms, under a km/h."""
    errors = []
    for step in (0.01, 0.005):
        result = fmpy_run(exported(name, step), step)
        reference = CoSimulation(SYSTEMS[f"{name}-monolithic"], step=step).run(SHORT)
        errors.append(np.max(np.abs(result["vehicle.v"] - reference["v"][1:])) * 3.6)
        fuel = result["engine.fuel_mass"][-1] / reference["fuel_mass"][-1] - 1
        assert abs(fuel) < 5e-3
        assert result["vehicle.v"].max() * 3.6 > 85.0      # the driver FMU drove it
    assert errors[0] < 1.0
    assert 1.7 < errors[0] / errors[1] < 2.3, errors


# ---- names OMSimulator reads as they are ----
# OMSimulator (OpenModelica's SSP master; src/OMSimulatorLib/ComponentFMUCS.cpp, and alike
# ComponentFMUME.cpp, ComponentFMU3CS.cpp and ComponentFMU3ME.cpp, at 2940ef1) sets each value of
# a parameter set bound to a component (setResourcesHelper1) under getValidCref(name): the name
# without its first identifier where that identifier is the component's name ("add.P" => "P").
# A variable of the FMU whose name begins with the component's name is then set as another
# variable, which the FMU does not have: the instance `transmission` of the transmission FMUs,
# whose variables are the Modelica component `transmission`'s, lost every parameter of its set
# (`transmission.eta` became `eta`).  Connections are split at the first dot whatever it names
# (System.cpp, Connection.cpp), so only the parameter sets are affected; the connector names
# are checked too, as the names a tool would bind parameters to.

FMU3_DIR = os.path.join(ROOT, "build", "fmus3")


def omsimulator_name(component, name):
    """The name OMSimulator's getValidCref sets a parameter `name` of the parameter set of
    `component` under: without its first identifier (up to the first '.') where that is the
    component's name and something follows it, else `name` itself."""
    head, dot, tail = name.partition(".")
    return tail if dot and tail and head == component else name


def names_omsimulator_changes(path):
    """(the number of names read, [(component, name, what OMSimulator makes of it)]) of the
    connectors and the parameter sets' names (bound .ssv files and inline values) of every
    component of the SSP archive `path`, listing those OMSimulator reads as another name."""
    ns, read, changed = ssp.NS, 0, []
    with zipfile.ZipFile(path) as z:
        root = etree.fromstring(z.read(ssp.SSD))
        for component in root.iterfind(".//ssd:Component", ns):
            names = [c.get("name") for c in component.iterfind("ssd:Connectors/ssd:Connector", ns)]
            for binding in component.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", ns):
                # a ParameterMapping would rename them before getValidCref: the export has none
                assert binding.find("ssd:ParameterMapping", ns) is None
                source = binding.get("source")
                values = etree.fromstring(z.read(source)) if source else binding
                names += [p.get("name") for p in values.iterfind(".//ssv:Parameter", ns)]
            read += len(names)
            changed += [(component.get("name"), n, omsimulator_name(component.get("name"), n))
                        for n in names if omsimulator_name(component.get("name"), n) != n]
    return read, changed


def test_omsimulator_name_is_its_getvalidcref():
    """The comment's examples in OMSimulator's source and the cases around them."""
    assert omsimulator_name("add", "add.P") == "P"
    assert omsimulator_name("chassis", "chassis.C.mChassis") == "C.mChassis"
    assert omsimulator_name("add", "P") == "P"                        # inline: left alone
    assert omsimulator_name("chassis", "C.mChassis") == "C.mChassis"
    assert omsimulator_name("gearbox", "transmission.eta") == "transmission.eta"
    assert omsimulator_name("transmission", "transmission.eta") == "eta"
    assert omsimulator_name("engine", "engineTC.engine.T_rated") == "engineTC.engine.T_rated"


@pytest.mark.slow
@pytest.mark.parametrize("vehicle", ["paper", "hmmwv"])
@pytest.mark.parametrize("fmu_dir", [FMU_DIR, FMU3_DIR], ids=["fmi2", "fmi3"])
def test_omsimulator_reads_every_name_of_every_exported_archive_as_it_is(
        fmu_dir, vehicle, tmp_path, capsys):
    """Every archive `python -m cosim.ssp export --all` writes (each system, FMI 2.0 and 3.0
    FMUs, each vehicle set bound): no connector and no name in a component's parameter set
    has the component's name as its first identifier, so OMSimulator sets each parameter as
    named.  The gearbox's set holds `transmission.eta`, the name that the instance
    `transmission` lost (test_the_old_instance_name_is_what_omsimulator_changed)."""
    if not os.path.exists(os.path.join(fmu_dir, "CVT.fmu")):
        pytest.skip(f"{fmu_dir} missing: run `make fmus` first")
    assert ssp.main(["export", "--all", "-o", str(tmp_path), "--vehicle", vehicle,
                     "--fmu-dir", fmu_dir]) == 0, capsys.readouterr().err
    archives = sorted(tmp_path.glob("*.ssp"))
    assert [a.name for a in archives] == sorted(f"HMMWV-{name}.ssp" for name in SYSTEMS)
    for archive in archives:
        read, changed = names_omsimulator_changes(archive)
        assert read > 10 and changed == [], archive.name
    for name in ("at", "at4", "cvt"):
        with zipfile.ZipFile(tmp_path / f"HMMWV-{name}.ssp") as z:
            assert b'name="transmission.eta"' in z.read("resources/gearbox.ssv"), name


def test_the_old_instance_name_is_what_omsimulator_changed(tmp_path):
    """The check above finds what went wrong: exported from a system file that calls the
    gearbox `transmission` (as ours did), with the hmmwv set, every parameter of that
    component's set (2 of the AT's, 13 of the AT4's, 21 of the CVT's) and nothing else is read
    under another name."""
    old = load_systems(systems_with_old_gearbox_name(tmp_path))
    hmmwv = vehicles.load("hmmwv")
    for name, count in (("at", 2), ("at4", 13), ("cvt", 21)):
        path = ssp.export(old[name], SHORT, str(tmp_path / f"{name}.ssp"),
                          parameters=hmmwv.parameters(old[name], FMU_DIR))
        with zipfile.ZipFile(path) as z:
            bound = {p.get("name") for p in etree.fromstring(z.read("resources/transmission.ssv"))
                     .iterfind(".//ssv:Parameter", ssp.NS)}
        _, changed = names_omsimulator_changes(path)
        assert {c for c, _, _ in changed} == {"transmission"}, name
        # each bound parameter twice: as a connector and in the parameter set
        assert sorted(n for _, n, _ in changed) == sorted(2 * list(bound)), name
        assert len(bound) == count, (name, sorted(bound))
        assert ("transmission", "transmission.eta", "eta") in changed


def test_the_systems_first_annotation_is_omsimulators_master_with_the_step(tmp_path):
    """OMSimulator makes a system only of one whose first annotation is its own with a master
    in it (Model::getSystemType; else "Unable to add System", every archive refused), and
    takes the step from it: the export writes it first, with the archive's macro step and the
    tightest tolerance the FMUs declare as their default (each project FMU's 1e-6), and our
    master still reads its own annotation after it."""
    path = ssp.export(SYSTEMS["cvt"], SHORT, str(tmp_path / "cvt.ssp"), step=0.02)
    with zipfile.ZipFile(path) as z:
        root = etree.fromstring(z.read(ssp.SSD))
    first = root.find("ssd:System/ssd:Annotations/ssc:Annotation", ssp.NS)
    assert first.get("type") == "org.openmodelica"
    master, = first.findall("oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster", ssp.NS)
    assert master.attrib == {"description": "oms-ma", "stepSize": "0.02", "relativeTolerance": "1e-06"}
    assert ssp.validate(path) == []
    assert ssp.load(path).step == 0.02


@pytest.mark.slow
def test_an_archive_with_the_old_instance_name_still_runs_with_our_numbers(tmp_path):
    """Only OMSimulator minds the name: an archive whose gearbox component is `transmission`
    is valid, and our master runs it with the numbers of ours (the hmmwv set bound, the
    signals to the bit; the power bonds' ports, recorded by name, under the old name)."""
    old = load_systems(systems_with_old_gearbox_name(tmp_path))["cvt"]
    hmmwv = vehicles.load("hmmwv")
    archives = [ssp.export(system, SHORT, str(tmp_path / f"{tag}.ssp"),
                           parameters=hmmwv.parameters(system, FMU_DIR))
                for tag, system in (("ours", SYSTEMS["cvt"]), ("old", old))]
    assert all(ssp.validate(path) == [] for path in archives)
    ours, theirs = (CoSimulation(ssp.load(path), step=0.01).run(SHORT) for path in archives)
    assert list(theirs) == [k.replace("gearbox.", "transmission.") for k in ours]
    for signal, values in ours.items():
        assert np.array_equal(theirs[signal.replace("gearbox.", "transmission.")], values,
                              equal_nan=True), signal


@pytest.mark.parametrize("fmu_dir", [FMU_DIR, FMU3_DIR], ids=["fmi2", "fmi3"])
def test_no_instance_is_named_like_the_first_identifier_of_its_fmus_variables(fmu_dir):
    """Every instance of every system of cosim/data/systems.toml, and the driver the export
    adds, against every variable of its FMU (its modelDescription.xml): the instance's name is
    never the first dotted identifier of one, so no parameter a vehicle set, a study or a user
    binds to it can be stripped by OMSimulator.  The transmission FMUs' variables begin with
    `transmission` (their Modelica component), which the instance was called before."""
    if not os.path.exists(os.path.join(fmu_dir, "CVT.fmu")):
        pytest.skip(f"{fmu_dir} missing: run `make fmus` first")

    @functools.cache
    def first_identifiers(stem):
        variables = fmi3.read_description(os.path.join(fmu_dir, stem + ".fmu")).modelVariables
        return {v.name.partition(".")[0] for v in variables if "." in v.name}

    checked = set()
    for name, system in SYSTEMS.items():
        for instance, stem in list(system.instances) + [(ssp.DRIVER, ssp.DRIVER_FMU)]:
            assert instance not in first_identifiers(stem), (name, instance, stem)
            checked.add(stem)
    assert checked == {"EngineTC", "ATGearbox", "AT4Gearbox", "CVT", "Vehicle", "VehicleAT",
                       "VehicleAT4", "VehicleCVT", ssp.DRIVER_FMU}
    for stem in ("ATGearbox", "AT4Gearbox", "CVT"):
        assert "transmission" in first_identifiers(stem), stem


# ---- import ----

@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_round_trip_gives_the_toml_systems_numbers(exported, name):
    """export -> import -> run: the same FMUs, connections, parameters and controller, so the
    same numbers, bit for bit."""
    system = ssp.load(exported(name))
    assert system.step == 0.01 and system.stop_time == SHORT.duration
    assert [n for n, _ in system.instances] == [n for n, _ in SYSTEMS[name].instances]
    theirs = CoSimulation(system, step=system.step).run(SHORT)
    ours = CoSimulation(SYSTEMS[name], step=0.01).run(SHORT)
    assert list(theirs) == list(ours)
    for signal in ours:
        assert np.array_equal(theirs[signal], ours[signal], equal_nan=True), signal


def test_an_imported_archive_exports_again(exported, tmp_path):
    """Export -> import -> export: the FMUs come out of the first archive, the driver is added
    again, and the second archive runs as the first did."""
    system = ssp.load(exported("cvt"))
    again = ssp.export(system, SHORT, str(tmp_path / "again.ssp"))
    assert ssp.validate(again) == []
    first = CoSimulation(system).run(SHORT)
    second = CoSimulation(ssp.load(again, driver="fmu")).run(OWN_DRIVER)
    assert np.array_equal(first["v"], second["v"])


def run_cli(*args):
    return subprocess.run([sys.executable, os.path.join(ROOT, "cosim", "run.py"), *args],
                          capture_output=True, text=True, cwd=ROOT)


def run_main(capsys, *args):
    """(exit status, stderr) of cosim/run.py's main() with these arguments, in this process."""
    from cosim import run
    try:
        status = run.main(list(args))
    except SystemExit as exc:    # argparse's errors
        status = exc.code
    return status, capsys.readouterr().err


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


@pytest.mark.slow
def test_command_line_exports_and_runs_a_system_file(tmp_path):
    scenario = tmp_path / "short.toml"
    scenario.write_text("duration = 12.0\n[speed]\ntime = [0.0, 8.0]\nkmh = [70.0, 50.0]\n")
    archive = tmp_path / "HMMWV-cvt.ssp"
    made = subprocess.run([sys.executable, "-m", "cosim.ssp", "export", "cvt", "-o", str(archive),
                           "--scenario", str(scenario)], capture_output=True, text=True, cwd=ROOT)
    assert made.returncode == 0, made.stderr
    for out, args in (("toml", ["--transmission", "cvt"]), ("ssp", ["--system", str(archive)])):
        result = run_cli(*args, "--scenario", str(scenario), "--out", str(tmp_path / out))
        assert result.returncode == 0, result.stderr
    toml, archived = (tmp_path / out / "short-cvt" / "short-cvt.csv" for out in ("toml", "ssp"))
    assert archived.read_text() == toml.read_text()
    assert (tmp_path / "ssp" / "short-cvt" / "short-cvt.json").exists()


# ---- FMUs from another producer ----

@pytest.mark.slow
def test_foreign_engine_runs_the_speed_control_test(foreign_fmus, tmp_path, capsys):
    """PythonFMU's engine (its own map, not our Modelica model) in place of EngineTC: the
    speed-control test runs, and the controller holds both targets."""
    status, errors = run_main(capsys, "--transmission", "at", "--fmu",
                              f"engine={foreign_fmus['PyEngine']}", "--out", str(tmp_path))
    assert status == 0, errors
    header, data = read_csv(tmp_path / "speed-control-at-PyEngine" / "speed-control-at-PyEngine.csv")
    column = {h.rsplit(" [", 1)[0]: data[:, k] for k, h in enumerate(header)}
    kmh, t = column["v"] * 3.6, column["time"]
    assert abs(kmh[(t > 40) & (t < 60)] - 90.0).max() < 1.5
    assert abs(kmh[t > 120] - 60.0).max() < 0.5
    rpm = column["w_engine"] * 30 / np.pi
    assert 700 < rpm.min() and rpm.max() < 3600
    assert np.all(np.diff(column["fuel_mass"]) >= 0) and column["fuel_mass"][-1] > 0.1
    ours = CoSimulation(SYSTEMS["at"]).run(scenarios.load("speed-control"))
    assert np.max(np.abs(ours["w_engine"] - column["w_engine"])) > 10   # their engine ran


@pytest.mark.slow
def test_foreign_engine_with_its_own_names_and_units_runs_through_a_map(foreign_fmus, tmp_path):
    """The same engine with the supplier's names, the pedal in %, speeds in rpm and fuel in g,
    mapped to our ports in a system file ([at.map], the FMU by a path relative to the file):
    the master converts every value, so the run gives the SI engine's numbers (to rounding)
    and records the engine speed and the fuel in rad/s and kg."""
    os.link(foreign_fmus["SupplierEngine"], tmp_path / "SupplierEngine.fmu")
    at = SYSTEMS["at"]
    lines = ['[at]', f'description = "{at.description}, the supplier\'s engine"',
             'instances = [["engine", "SupplierEngine.fmu"], ["gearbox", "ATGearbox"], '
             '["vehicle", "Vehicle"]]',
             "connections = [" + ", ".join(f'["{a}", "{b}"]' for a, b in at.connections) + "]",
             f"throttle = {at.throttle}".replace("'", '"'), f"grade = {at.grade}".replace("'", '"'),
             f'surface = "{at.surface}"', f'speed = "{at.speed}"', "[at.signals]"]
    lines += [f'{k} = "{v}"' for k, v in at.signals.items()]
    lines += ["[at.map]"] + [f'"{k}" = "{v}"' for k, v in SUPPLIER_MAP.items()]
    (tmp_path / "supplier.toml").write_text("\n".join(lines) + "\n")
    supplier = load_system(str(tmp_path / "supplier.toml"))
    theirs = CoSimulation(supplier, step=0.01).run(SHORT)
    si = CoSimulation(at.with_fmu("engine", foreign_fmus["PyEngine"]), step=0.01)
    reference = si.run(SHORT)
    for signal in ("v", "w_engine", "fuel_mass", "tau_engine"):
        assert np.allclose(theirs[signal], reference[signal], rtol=1e-9, atol=1e-12), signal
    cosim = CoSimulation(supplier, step=0.01)
    cosim.run(dataclasses.replace(SHORT, duration=0.01))
    assert cosim.units()["w_engine"] == "rad/s" and cosim.units()["fuel_mass"] == "kg"


# ---- the connection check ----

def check(system, fmu_dir=FMU_DIR):
    with pytest.raises(MasterError) as info:
        CoSimulation(system, fmu_dir=fmu_dir, step=0.01).run(dataclasses.replace(SHORT, duration=0.01))
    return str(info.value)


def at_with(connections=None, **changes):
    at = SYSTEMS["at"]
    return dataclasses.replace(at, connections=connections or at.connections, **changes)


def test_missing_variable_is_named_with_the_fmu_and_what_it_has():
    message = check(at_with(map={"engine.tau_turbine": "tau"}))
    assert ("connection engine.tau_turbine -> gearbox.tau_in: EngineTC (instance 'engine') "
            "has no variable 'tau' (mapped from 'engine.tau_turbine'); its outputs: ") in message
    assert "tau_turbine" in message.split("its outputs: ")[1]


def test_wrong_causality_is_named():
    message = check(at_with([("engine.throttle", "gearbox.tau_in")]))
    assert ("connection engine.throttle -> gearbox.tau_in: 'throttle' of EngineTC (instance "
            "'engine') has causality 'input', expected output") in message


def test_type_mismatch_is_named():
    message = check(at_with([("gearbox.gear", "vehicle.tau_prop")]))
    assert ("connection gearbox.gear -> vehicle.tau_prop: 'gear' of ATGearbox is Integer, "
            "'tau_prop' of Vehicle is Real") in message


def test_incompatible_units_are_refused():
    message = check(at_with([("vehicle.v", "gearbox.w_out")]))
    assert ("connection vehicle.v -> gearbox.w_out: 'v' of Vehicle to 'w_out' of ATGearbox: "
            "'m/s' (m s-1) and 'rad/s' (s-1 rad) measure different quantities") in message


@pytest.mark.slow
def test_every_problem_is_reported_at_once(foreign_fmus):
    """A swapped engine that is not mapped, on top of a wrong connection: one error with a line
    for each problem, the controller's and the recorded signals' too."""
    system = at_with(list(SYSTEMS["at"].connections) + [("vehicle.v", "gearbox.w_out")])
    message = check(system.with_fmu("engine", foreign_fmus["SupplierEngine"]))
    lines = message.splitlines()
    assert lines[0] == f"{system.name}: 8 problems with the system's ports:"
    assert sum("SupplierEngine (instance 'engine') has no variable" in line for line in lines) == 7
    assert any("throttle engine.throttle" in line for line in lines)
    assert any("measure different quantities" in line for line in lines)


def test_units_are_converted_where_they_measure_the_same_quantity():
    defined = {"rpm": wiring.Unit("rpm", (0, 0, -1, 0, 0, 0, 0, 1), np.pi / 30),
               "rad/s": wiring.Unit("rad/s", (0, 0, -1, 0, 0, 0, 0, 1)),
               "degC": wiring.Unit("degC", (0, 0, 0, 0, 1, 0, 0, 0), 1.0, 273.15),
               "degF": wiring.Unit("degF", (0, 0, 0, 0, 1, 0, 0, 0), 5 / 9, 273.15 - 32 * 5 / 9)}
    gain, offset = wiring.conversion(defined["rpm"], defined["rad/s"])
    assert gain * 3000 + offset == pytest.approx(3000 * np.pi / 30, rel=1e-15)
    gain, offset = wiring.conversion(defined["degC"], defined["degF"])
    assert gain * 100 + offset == pytest.approx(212.0, rel=1e-14)
    assert gain * -40 + offset == pytest.approx(-40.0, rel=1e-13)
    assert wiring.conversion(None, defined["rpm"]) == wiring.IDENTITY
    with pytest.raises(wiring.UnitError, match="'rpm' has no definition"):
        wiring.conversion(wiring.Unit("rpm"), defined["rad/s"])
    assert defined["rpm"].si().name == "rad/s"


@pytest.mark.parametrize("text,named", [
    ('[s]\ninstances = [["a", "A"]]\nconnections = []\n', "'s.signals': missing"),
    ('[s]\ninstances = [["a"]]\nconnections = []\nsignals = {}\n', "'s.instances': must be"),
    ('[s]\ninstances = []\nconnections = []\nsignals = {}\nwind = 1\n', "'s.wind': unknown key"),
    ('[s]\ninstances = []\nconnections = []\nsignals = {}\nmap = {"a.x" = "b.y"}\n',
     "map 'a.x=b.y'"),
    ('[s\n', "not valid TOML"),
])
def test_bad_system_file_is_rejected_naming_the_key(tmp_path, text, named):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(MasterError) as info:
        load_system(str(path))
    assert named in str(info.value)


@pytest.mark.parametrize("args,message", [
    (["--transmission", "at", "--fmu", "motor=x.fmu"], "no instance 'motor' to swap"),
    (["--transmission", "at", "--map", "engine.tau"], "--map takes NAME=VALUE"),
    (["--transmission", "at", "--map", "engine.tau=vehicle.tau_prop"], "the same instance on both"),
    (["--system", "x.ssp", "--transmission", "at"], "no --transmission"),
    (["--compare", "--fmu", "engine=x.fmu"], "--fmu and --map change one system"),
    (["--system", "no-such-file.toml"], "cannot read the system file"),
])
def test_bad_system_arguments_are_rejected(capsys, args, message):
    status, errors = run_main(capsys, *args)
    assert status == 2 and message in errors, errors
