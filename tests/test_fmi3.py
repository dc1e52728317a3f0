"""FMI 3.0: every FMU in both standards from the same model.

The FMI 3.0 FMU has the same model.c and runtime as its FMI 2.0 twin, with the FMI 3.0 API
(fmus/runtime/fmi3_api.c) layered over the FMI 2.0 one.  Checked here: fmpy's validation of
both the test models and the project FMUs (build/fmus3, `make fmus`); in fmpy's FMI 3.0
Co-Simulation and Model Exchange the same numbers as the FMI 2.0 twin in fmpy's FMI 2.0
interface (to 1e-12 relative; CS at the same communication step, ME with the same solver);
the C API against the standard: states, NULL pointers, value references, foreign FMU states,
terminate(), Event Mode in Co-Simulation, the variable dependencies against the model
description as fmpy reads it; a strict compile of the sources the FMU ships."""
import ctypes
import glob
import os
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from conftest import FMU_DIR, MODELS, ROOT, SHARED, TEST_MODELS
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Model, FMU3Slave
from fmpy.validation import validate_fmu
from test_runtime import FORGED_STATES, SETUP_REFUSALS, forged
from test_standards import PROJECT_RUNS, compile_sources_strictly
from test_standards import TEST_MODELS as STANDARD_MODELS

from fmus.cache import build_cached

FMU3_DIR = os.path.join(ROOT, "build", "fmus3")
PROJECT_FMUS3 = sorted(glob.glob(os.path.join(FMU3_DIR, "*.fmu")))
OK, WARNING, DISCARD, ERROR = 0, 1, 2, 3
# Both twins compute with the same C code; 1e-12 relative leaves room for nothing but the
# last bits of a different call order in the importer.
RTOL = 1e-12


def project_ids(paths):
    return [os.path.basename(p) for p in paths]


@pytest.fixture(scope="session")
def twins(tmp_path_factory):
    """twins(source, name) -> (FMI 2.0 FMU, FMI 3.0 FMU) of the model, built once."""
    directory = tmp_path_factory.mktemp("fmi3")
    built = {}

    def build(source, name):
        if name not in built:
            paths = []
            for version in (2, 3):
                path = str(directory / f"{name}-{version}.fmu")
                build_cached(source, name, path, fmi_version=version)
                paths.append(path)
            built[name] = tuple(paths)
        return built[name]
    return build


@pytest.fixture(scope="session")
def exporter_twins(twins):
    return lambda model: twins(TEST_MODELS, f"ExporterTests.{model}")


@pytest.fixture(scope="session")
def event_twins(twins):
    return lambda model: twins(os.path.join(MODELS, "EventTests.mo"), f"EventTests.{model}")


def assert_same_results(a, b, names):
    assert len(a) == len(b)
    assert np.array_equal(a["time"], b["time"])
    for name in names:
        x, y = np.asarray(a[name], dtype=float), np.asarray(b[name], dtype=float)
        assert np.allclose(x, y, rtol=RTOL, atol=RTOL * max(1.0, np.max(np.abs(x)))), name


def outputs_of(fmu):
    """The Real outputs and states of an FMU, as fmpy records them."""
    description = read_model_description(fmu)
    states = {u.variable.derivative.name for u in description.derivatives}
    return [v.name for v in description.modelVariables
            if v.type in ("Real", "Float64") and (v.causality == "output" or v.name in states)]


# ---- export -------------------------------------------------------------------------------

@pytest.mark.slow
def test_the_cli_builds_both_standards_from_the_same_model_c(tmp_path):
    """python -m fmus build ... --fmi 3 and --fmi 2 (the default): model.c, the runtime and the
    FMI 2.0 API are the same files; the FMI 3.0 FMU adds its API and tables, and its
    instantiationToken is the guid model.c holds."""
    from fmus.__main__ import main
    paths = {}
    for version, extra in ((2, []), (3, ["--fmi", "3"])):
        paths[version] = str(tmp_path / f"Counter{version}.fmu")
        assert main(["build", TEST_MODELS, "ExporterTests.Counter", "-o", paths[version],
                     *extra]) == 0
    files = {}
    for version, path in paths.items():
        with zipfile.ZipFile(path) as z:
            files[version] = {n: z.read(n) for n in z.namelist()}
    two, three = files[2], files[3]
    for name in two:
        if name.startswith("sources/"):
            assert three[name] == two[name], name
    assert {"sources/fmi3_api.c", "sources/model_fmi3.c", "sources/buildDescription.xml",
            "sources/fmi3Functions.h", "binaries/x86_64-linux/Counter.so"} <= set(three)
    assert "sources/fmi3_api.c" not in two
    d2, d3 = read_model_description(paths[2]), read_model_description(paths[3])
    assert d2.fmiVersion == "2.0" and d3.fmiVersion == "3.0"
    assert d3.instantiationToken == d2.guid
    assert d2.guid.encode() in two["sources/model.c"]


def test_fmi3_model_description_declares_what_the_standard_asks(exporter_twins, event_twins):
    """time (independent), Float64/Int32/Boolean variables, a state's derivative by value
    reference, units, the event indicators, DefaultExperiment and log categories."""
    _, fmu = exporter_twins("Counter")
    d = read_model_description(fmu)
    variables = {v.name: v for v in d.modelVariables}
    assert variables["time"].causality == "independent" and variables["time"].valueReference == 0
    assert variables["x"].type == "Float64" and variables["count"].type == "Int32"
    assert variables["der(x)"].derivative is variables["x"]
    assert variables["period"].unit == "s" and [u.name for u in d.unitDefinitions] == ["s"]
    assert len({v.valueReference for v in d.modelVariables}) == len(d.modelVariables)
    assert [u.variable.name for u in d.eventIndicators] == ["solver.eventIndicator[1]"]
    assert d.defaultExperiment.stopTime == "1.0"
    assert "logStatusError" in [c.name for c in d.logCategories]
    assert d.coSimulation.hasEventMode and d.modelExchange is not None
    _, fmu = event_twins("TerminalValue")
    last = next(v for v in read_model_description(fmu).modelVariables if v.name == "last")
    assert last.type == "Boolean" and last.variability == "discrete"


def test_enumerations_are_enumeration_variables_and_types(twins):
    source = os.path.join(MODELS, "EnumerationTests.mo")
    _, fmu = twins(source, "EnumerationTests.ModeSwitch")
    d = read_model_description(fmu)
    types = {t.name: t for t in d.typeDefinitions}
    mode = types["EnumerationTests.Mode"]
    assert [(i.name, i.value) for i in mode.items][0] == ("off", "1")
    variables = {v.name: v for v in d.modelVariables}
    assert variables["mode"].type == "Enumeration"
    assert variables["mode"].declaredType.name == "EnumerationTests.Mode"
    assert validate_fmu(fmu) == []


@pytest.mark.parametrize("model", STANDARD_MODELS)
def test_test_models_pass_fmpy_validation(exporter_twins, model):
    assert validate_fmu(exporter_twins(model)[1]) == []


@pytest.mark.parametrize("model", STANDARD_MODELS)
def test_test_model_sources_compile_without_warnings(exporter_twins, model, tmp_path):
    assert compile_sources_strictly(exporter_twins(model)[1], tmp_path) == ""


def test_only_fmi3_functions_are_exported(exporter_twins, tmp_path):
    _, fmu = exporter_twins("Decay")
    with zipfile.ZipFile(fmu) as z:
        z.extractall(tmp_path)
    library = tmp_path / "binaries" / "x86_64-linux" / "Decay.so"
    symbols = subprocess.run(["nm", "-D", "--defined-only", str(library)], capture_output=True,
                             text=True, check=True).stdout.split()
    exported = {s for s in symbols if s.startswith("fmi")}
    header = open(os.path.join(ROOT, "fmus", "runtime", "fmi3", "fmi3Functions.h")).read()
    declared = {word.rstrip(";") for line in header.splitlines() if "FMI3_Export" in line
                for word in line.split() if word.startswith("fmi3") and word.endswith(";")}
    assert len(declared) > 60 and exported == declared


# ---- the same numbers as the FMI 2.0 twin ---------------------------------------------------

@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("model", STANDARD_MODELS)
def test_test_models_give_their_fmi2_twins_results(exporter_twins, model, interface):
    two, three = exporter_twins(model)
    names = outputs_of(two)
    a = simulate_fmu(two, fmi_type=interface, stop_time=1.0, output_interval=0.01, output=names)
    b = simulate_fmu(three, fmi_type=interface, stop_time=1.0, output_interval=0.01,
                     output=names)
    assert_same_results(a, b, names)


def project_twin(path3):
    two = os.path.join(FMU_DIR, os.path.basename(path3))
    if not os.path.exists(two):
        pytest.skip(f"{two} missing: run `make fmus` first")
    return two


@pytest.mark.slow   # fmpy parses each variable name with an Earley parser: 24 ms a variable
@pytest.mark.skipif(not PROJECT_FMUS3, reason="run `make fmus` first")
@pytest.mark.parametrize("fmu", PROJECT_FMUS3, ids=project_ids(PROJECT_FMUS3))
def test_project_fmus_pass_fmpy_validation(fmu):
    assert validate_fmu(fmu) == []


@pytest.mark.skipif(not PROJECT_FMUS3, reason="run `make fmus` first")
@pytest.mark.parametrize("fmu", PROJECT_FMUS3, ids=project_ids(PROJECT_FMUS3))
def test_project_fmu_sources_compile_without_warnings(fmu, tmp_path):
    assert compile_sources_strictly(fmu, tmp_path) == ""


# Inputs of the project FMUs for the runs below: start values, and inputs(t) -> {name: value}
# (None: held); those of test_standards' runs, with ramps for the gearboxes' output speed and
# the speed controller's measured speed (where its throttle is not saturated).
PROJECT_INPUTS = {stem: (start, inputs) for stem, (start, inputs, _) in PROJECT_RUNS.items()}
PROJECT_INPUTS["AT4Gearbox"] = PROJECT_INPUTS["ATGearbox"]
PROJECT_INPUTS["SpeedController"] = ({}, lambda t: {"v": 24.99 + 0.01 * t})  # near v_ref = 25


def input_signals(inputs, stop):
    """fmpy's input array for inputs(t) on a 10 ms grid (None: no input array)."""
    if inputs is None:
        return None
    times = np.linspace(0.0, stop, int(round(stop / 0.01)) + 1)
    names = list(inputs(0.0))
    rows = [(t, *[inputs(t)[n] for n in names]) for t in times]
    return np.array(rows, dtype=[("time", float)] + [(n, float) for n in names])


@pytest.mark.slow
@pytest.mark.skipif(not PROJECT_FMUS3, reason="run `make fmus` first")
@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("fmu", PROJECT_FMUS3, ids=project_ids(PROJECT_FMUS3))
def test_project_fmus_give_their_fmi2_twins_results(fmu, interface):
    """3 s of each project FMU in fmpy (CS: 10 ms steps, our Rosenbrock; ME: fmpy's CVode with
    the same settings), with the inputs of PROJECT_INPUTS: the same numbers as the FMI 2.0
    twin, and the run did something."""
    two = project_twin(fmu)
    stem = os.path.splitext(os.path.basename(fmu))[0]
    start, inputs = PROJECT_INPUTS.get(stem, ({}, None))
    names = outputs_of(two)
    runs = [simulate_fmu(f, fmi_type=interface, stop_time=3.0, output_interval=0.01,
                         start_values=start, input=input_signals(inputs, 3.0), output=names)
            for f in (two, fmu)]
    assert_same_results(*runs, names)
    assert any(np.ptp(runs[1][n]) > 0 for n in names)


# ---- the C API ------------------------------------------------------------------------------

class Log:
    """An FMI 3.0 logger recording (status, category, message)."""

    def __init__(self):
        self.messages = []

    def _log(self, environment, status, category, message):
        self.messages.append((status, category.decode(), message.decode()))

    def __call__(self, environment, status, category, message):
        self._log(environment, status, category, message)

    def text(self):
        return "\n".join(m for _, _, m in self.messages)


def instance(fmu, cls=FMU3Slave, log=None, **kwargs):
    d = read_model_description(fmu)
    f = cls(guid=d.instantiationToken, unzipDirectory=extract(fmu),
            modelIdentifier=d.coSimulation.modelIdentifier, instanceName="instance")
    f.log = log or Log()
    f.instantiate(logMessage=f.log, **kwargs)
    f.vr = {v.name: v.valueReference for v in d.modelVariables}
    return f


def failing(call, *args):
    with pytest.raises(FMICallException) as info:
        call(*args)
    return info.value.status


def raw(f, name, restype=ctypes.c_int):
    function = getattr(f.dll, name)
    function.restype = restype
    return function


def test_wrong_instantiation_token_is_refused(exporter_twins):
    _, fmu = exporter_twins("Decay")
    d = read_model_description(fmu)
    log = Log()
    f = FMU3Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=extract(fmu),
                  modelIdentifier="Decay")
    with pytest.raises(Exception, match="Failed to instantiate"):
        f.instantiate(logMessage=log)
    assert "fmi3InstantiateCoSimulation: wrong GUID {00000000-0000-0000-0000-000000000000}, " \
           f"expected {d.instantiationToken}" in log.text()


def test_calls_in_the_wrong_state_are_errors(exporter_twins):
    _, fmu = exporter_twins("Driven")
    f = instance(fmu)
    vr = f.vr
    assert failing(f.doStep, 0.0, 0.1) == ERROR
    assert "fmi3DoStep: not allowed in state instantiated" in f.log.text()
    assert failing(f.getFloat64, [vr["y"]]) == ERROR
    assert "fmi3GetFloat64: not allowed in state instantiated" in f.log.text()
    f.enterInitializationMode(startTime=0.0)
    assert failing(f.enterInitializationMode) == ERROR
    assert "fmi3EnterInitializationMode: not allowed in state initializationMode" in f.log.text()
    f.exitInitializationMode()
    assert failing(f.enterEventMode) == ERROR
    assert "fmi3EnterEventMode: not allowed: the instance was created with eventModeUsed = " \
           "false" in f.log.text()
    assert failing(f.enterStepMode) == ERROR
    assert failing(f.updateDiscreteStates) == ERROR
    assert "fmi3UpdateDiscreteStates: not allowed: the instance is not in Event Mode" \
        in f.log.text()
    set_time = raw(f, "fmi3SetTime")
    assert set_time(f.component, ctypes.c_double(1.0)) == ERROR
    assert "fmi3SetTime: not allowed in Co-Simulation" in f.log.text()
    f.doStep(0.0, 0.1)   # the failed calls left the instance usable
    assert failing(f.doStep, 0.2, 0.1) == ERROR
    assert "fmi3DoStep: currentCommunicationPoint = 0.20000000000000001, but the FMU is at " \
           "t = 0.10000000000000001" in f.log.text()
    f.terminate()
    assert failing(f.doStep, 0.1, 0.1) == ERROR
    assert "fmi3DoStep: not allowed in state terminated" in f.log.text()
    assert all(status == ERROR and category == "logStatusError"
               for status, category, _ in f.log.messages)
    f.freeInstance()


def test_null_pointers_are_errors(exporter_twins):
    _, fmu = exporter_twins("Driven")
    f = instance(fmu)
    f.enterInitializationMode(startTime=0.0)
    f.exitInitializationMode()
    get = raw(f, "fmi3GetFloat64")
    vrs = (ctypes.c_uint32 * 1)(f.vr["y"])
    assert get(f.component, None, ctypes.c_size_t(1), None, ctypes.c_size_t(1)) == ERROR
    assert "fmi3GetFloat64: valueReferences[] is NULL" in f.log.text()
    assert get(f.component, vrs, ctypes.c_size_t(1), None, ctypes.c_size_t(1)) == ERROR
    assert "fmi3GetFloat64: values[] is NULL" in f.log.text()
    do_step = raw(f, "fmi3DoStep")
    flag = ctypes.c_bool()
    assert do_step(f.component, ctypes.c_double(0), ctypes.c_double(0.1), ctypes.c_bool(True),
                   None, ctypes.byref(flag), ctypes.byref(flag),
                   ctypes.byref(ctypes.c_double())) == ERROR
    assert "fmi3DoStep: eventHandlingNeeded is NULL" in f.log.text()
    update = raw(f, "fmi3UpdateDiscreteStates")
    assert update(f.component, None, None, None, None, None, None) == ERROR
    state = raw(f, "fmi3GetFMUState")
    assert state(f.component, None) == ERROR
    assert "fmi3GetFMUState: FMUState is NULL" in f.log.text()
    n = raw(f, "fmi3GetNumberOfVariableDependencies")
    assert n(f.component, ctypes.c_uint32(f.vr["y"]), None) == ERROR
    # a NULL instance: an error, nothing to log to
    assert raw(f, "fmi3Terminate")(None) == ERROR
    assert raw(f, "fmi3DoStep")(None, ctypes.c_double(0), ctypes.c_double(0.1),
                                ctypes.c_bool(True), None, None, None, None) == ERROR
    f.doStep(0.0, 0.1)
    f.freeInstance()


def test_bad_value_references_and_types_are_errors(exporter_twins):
    _, fmu = exporter_twins("Counter")
    f = instance(fmu)
    vr = f.vr
    f.enterInitializationMode(startTime=0.0)
    assert failing(f.getFloat64, [999]) == ERROR
    assert "fmi3GetFloat64: value reference 999 is no variable, not a Float64 variable" \
        in f.log.text()
    assert failing(f.getFloat64, [vr["count"]]) == ERROR
    assert f"value reference {vr['count']} is an Int32 variable, not a Float64 variable" \
        in f.log.text()
    assert failing(f.getInt32, [vr["x"]]) == ERROR
    assert failing(f.getInt64, [vr["count"]]) == ERROR
    assert "not a Int64 (Enumeration) variable" in f.log.text()
    assert failing(f.getBoolean, [vr["count"]]) == ERROR
    assert failing(f.getString, [0]) == ERROR
    assert "fmi3GetString: value reference 0 is the independent variable time (Float64), not a " \
           "String variable" in f.log.text()
    assert failing(f.getFloat32, [vr["x"]]) == ERROR
    assert "the model has no Float32 variables" in f.log.text()
    assert failing(f.setFloat64, [0], [1.0]) == ERROR
    assert "fmi3SetFloat64: cannot set time (value reference 0, the independent variable)" \
        in f.log.text()
    indicator = vr["solver.eventIndicator[1]"]
    assert failing(f.setFloat64, [indicator], [1.0]) == ERROR
    assert failing(f.setFloat64, [vr["der(x)"]], [1.0]) == ERROR
    assert "fmi3SetFloat64: cannot set der(x)" in f.log.text()
    assert failing(f.setInt32, [vr["solver.method"]], [9]) == ERROR
    assert "fmi3SetInt32: solver.method = 9 is not one of" in f.log.text()
    get = raw(f, "fmi3GetFloat64")
    values = (ctypes.c_double * 2)()
    assert get(f.component, (ctypes.c_uint32 * 1)(vr["x"]), ctypes.c_size_t(1), values,
               ctypes.c_size_t(2)) == ERROR
    assert "nValues = 2, but nValueReferences = 1" in f.log.text()
    # time and the event indicators are read as Float64
    assert f.getFloat64([0, vr["x"], indicator]) == [0.0, 0.0, -0.35]
    f.exitInitializationMode()
    f.doStep(0.0, 0.5)
    assert f.getFloat64([0])[0] == 0.5
    assert f.getInt32([vr["count"]]) == [1]
    f.freeInstance()


def test_fmu_states_round_trip_and_foreign_states_are_refused(exporter_twins):
    _, counter = exporter_twins("Counter")
    _, decay = exporter_twins("Decay")
    f = instance(counter)
    f.enterInitializationMode(startTime=0.0)
    f.exitInitializationMode()
    f.doStep(0.0, 0.3)
    state = f.getFMUState()
    serialized = f.serializeFMUState(state)
    f.doStep(0.3, 0.5)
    first = f.getFloat64([f.vr["x"], f.vr["last_event"]]), f.getInt32([f.vr["count"]])
    f.setFMUState(state)
    f.doStep(0.3, 0.5)
    assert (f.getFloat64([f.vr["x"], f.vr["last_event"]]), f.getInt32([f.vr["count"]])) == first
    g = instance(counter)
    restored = g.deserializeFMUState(serialized)
    g.setFMUState(restored)
    g.doStep(0.3, 0.5)
    assert (g.getFloat64([g.vr["x"], g.vr["last_event"]]), g.getInt32([g.vr["count"]])) == first
    # a state of another model, of another instance type, and bytes that are none
    other = instance(decay)
    other.enterInitializationMode(startTime=0.0)
    foreign = other.getFMUState()
    assert failing(f.setFMUState, foreign) == ERROR
    assert "fmi3SetFMUState: the FMU state does not belong to this model and instance type" \
        in f.log.text()
    me = instance(counter, FMU3Model)
    assert failing(me.setFMUState, state) == ERROR
    assert "fmi3SetFMUState: the FMU state does not belong to this model and instance type" \
        in me.log.text()
    assert failing(f.deserializeFMUState, b"\0" * len(serialized)) == ERROR
    forged = bytearray(serialized)
    forged[8 + 8:8 + 12] = b"\xff\xff\xff\xff"   # the FMI 2.0 state's size
    assert failing(f.deserializeFMUState, bytes(forged)) == ERROR
    f.doStep(0.8, 0.1)   # still usable
    for x in (f, g, other, me):
        x.freeInstance()


def test_terminate_ends_the_step_with_terminate_simulation(event_twins):
    """terminate() at x = t = 0.7: fmi3DoStep returns fmi3OK with terminateSimulation and
    lastSuccessfulTime = 0.7 (FMI 2.0 says fmi2Discard and fmi2Terminated)."""
    _, fmu = event_twins("TerminateAtThreshold")
    f = instance(fmu)
    f.enterInitializationMode(startTime=0.0)
    f.exitInitializationMode()
    assert f.doStep(0.0, 0.5) == (False, False, False, 0.5)
    event, terminate, early, last = f.doStep(0.5, 0.5)
    assert (event, terminate, early) == (False, True, False)
    assert abs(last - 0.7) < 1e-12
    assert "x reached xMax" in f.log.text()
    assert DISCARD not in [s for s, _, _ in f.log.messages]
    f.terminate()
    f.freeInstance()


def test_event_mode_in_co_simulation(exporter_twins):
    """eventModeUsed: the instance starts in Event Mode (fmi3DoStep refused there); an input set
    in Event Mode takes effect through fmi3UpdateDiscreteStates; the results are those without
    Event Mode.  Driven: x' = (u - x)/T."""
    _, fmu = exporter_twins("Driven")
    results = []
    for used in (False, True):
        f = instance(fmu, eventModeUsed=used)
        f.enterInitializationMode(tolerance=1e-8, startTime=0.0)
        f.exitInitializationMode()
        if used:
            assert failing(f.doStep, 0.0, 0.1) == ERROR
            assert "fmi3DoStep: not allowed in Event Mode (fmi3EnterStepMode first)" \
                in f.log.text()
            assert f.updateDiscreteStates() == (False, False, False, False, False, 0.0)
            f.enterStepMode()
        f.doStep(0.0, 0.5)
        if used:
            f.enterEventMode()
            f.setFloat64([f.vr["u"]], [2.0])
            f.updateDiscreteStates()
            f.enterStepMode()
        else:
            f.setFloat64([f.vr["u"]], [2.0])
        f.doStep(0.5, 0.5)
        results.append(f.getFloat64([f.vr["y"]])[0])
        f.terminate()
        f.freeInstance()
    assert results[0] == results[1]
    assert abs(results[1] - 2 * (1 - np.exp(-0.5 / 0.5))) < 1e-6   # the integrator's error


def get_dependencies(f, vr):
    n = ctypes.c_size_t()
    raw(f, "fmi3GetNumberOfVariableDependencies")(f.component, ctypes.c_uint32(vr),
                                                  ctypes.byref(n))
    k = n.value
    independents = (ctypes.c_uint32 * max(k, 1))()
    indices = (ctypes.c_size_t * max(k, 1))()
    kinds = (ctypes.c_int * max(k, 1))()
    status = raw(f, "fmi3GetVariableDependencies")(
        f.component, ctypes.c_uint32(vr), indices, independents, indices, kinds,
        ctypes.c_size_t(k))
    assert status == OK
    return sorted(independents[:k])


@pytest.mark.parametrize("model", ["InitialDependencies", "Driven", "Counter", "NonlinearLoop"])
def test_variable_dependencies_are_those_of_model_structure(exporter_twins, model):
    """fmi3GetVariableDependencies after the initialisation: each Output's and
    ContinuousStateDerivative's dependencies as modelDescription.xml lists them (read by fmpy),
    every state and input where the list is left out; before it, the InitialUnknowns'."""
    _, fmu = exporter_twins(model)
    d = read_model_description(fmu)
    knowns = sorted(v.valueReference for v in d.modelVariables if v.causality == "input") + \
        [u.variable.derivative.valueReference for u in d.derivatives]
    f = instance(fmu)
    f.enterInitializationMode(startTime=0.0)
    for unknown in d.initialUnknowns:
        if unknown.dependencies is not None and unknown not in d.outputs:
            assert get_dependencies(f, unknown.variable.valueReference) == \
                sorted(v.valueReference for v in unknown.dependencies)
    f.exitInitializationMode()
    for unknown in d.outputs + d.derivatives:
        expected = (sorted(knowns) if unknown.dependencies is None else
                    sorted(v.valueReference for v in unknown.dependencies))
        assert get_dependencies(f, unknown.variable.valueReference) == expected
    n = ctypes.c_size_t()
    assert raw(f, "fmi3GetNumberOfVariableDependencies")(f.component, ctypes.c_uint32(0),
                                                         ctypes.byref(n)) == ERROR
    assert "value reference 0 is not an unknown of ModelStructure" in f.log.text()
    f.freeInstance()


def test_model_exchange_runs_a_state_event_model_in_fmpys_own_loop(exporter_twins):
    """Counter in Model Exchange through fmpy's FMI 3.0 loop: count = floor(t / 0.35)."""
    _, fmu = exporter_twins("Counter")
    r = simulate_fmu(fmu, fmi_type="ModelExchange", stop_time=1.0, output_interval=0.01,
                     output=["count"])
    t = r["time"][np.append(np.diff(r["time"]) > 0, True)]
    count = r["count"][np.append(np.diff(r["time"]) > 0, True)]
    off = np.abs(t[:, None] - np.array([0.35, 0.7])[None, :]).min(axis=1) > 1e-9
    assert np.array_equal(count[off], np.floor(t[off] / 0.35 + 1e-12).astype(int))


# ---- the master ----------------------------------------------------------------------------

def run_master(*args):
    result = subprocess.run([sys.executable, os.path.join(ROOT, "cosim", "run.py"), *args],
                            capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    return result


def csv_files(directory):
    return sorted(os.path.relpath(p, directory)
                  for p in glob.glob(os.path.join(directory, "**", "*.csv"), recursive=True))


needs_both = pytest.mark.skipif(
    not (PROJECT_FMUS3 and glob.glob(os.path.join(FMU_DIR, "*.fmu"))),
    reason="run `make fmus` first")


@pytest.mark.slow     # an end-to-end run (a whole run or a CLI process)
@needs_both
def test_at_and_cvt_cosimulation_with_fmi3_fmus_gives_the_fmi2_csv_bit_for_bit(tmp_path):
    """The paper's speed-control comparison (AT and CVT, compiled loop) with every FMU in FMI
    3.0 (--fmu-dir build/fmus3): the FMI 2.0 run's CSVs byte for byte."""
    run_master("--compare", "--out", str(tmp_path / "fmi2"))
    run_master("--compare", "--out", str(tmp_path / "fmi3"), "--fmu-dir", FMU3_DIR)
    files = csv_files(tmp_path / "fmi2")
    assert len(files) >= 2 and files == csv_files(tmp_path / "fmi3")
    for name in files:
        with open(tmp_path / "fmi2" / name, "rb") as a, open(tmp_path / "fmi3" / name, "rb") as b:
            assert a.read() == b.read(), name


@pytest.mark.slow     # an end-to-end run (a whole run or a CLI process)
@needs_both
def test_an_fmi3_fmu_swapped_in_with_fmu_in_the_python_loop(tmp_path):
    """--fmu engine=build/fmus3/EngineTC.fmu among FMI 2.0 FMUs, in the Python loop (which
    calls the FMI 3.0 FMU through the same shim): the all-FMI 2.0 run's CSV."""
    short = tmp_path / "short.toml"
    short.write_text("description = 'short speed-control test'\nduration = 12.0\n"
                     "[speed]\ntime = [0.0, 8.0]\nkmh = [70.0, 50.0]\n")
    common = ["--transmission", "cvt", "--scenario", str(short), "--loop", "python"]
    run_master(*common, "--out", str(tmp_path / "fmi2"))
    run_master(*common, "--out", str(tmp_path / "mixed"), "--fmu",
               f"engine={os.path.join(FMU3_DIR, 'EngineTC.fmu')}")
    files, swapped = csv_files(tmp_path / "fmi2"), csv_files(tmp_path / "mixed")
    assert len(files) == len(swapped) == 1   # (the run's name says which FMU was swapped in)
    with open(tmp_path / "fmi2" / files[0], "rb") as a, \
            open(tmp_path / "mixed" / swapped[0], "rb") as b:
        assert a.read() == b.read()


@needs_both
def test_the_master_reports_an_fmi3_fmus_error_with_its_log():
    """A step the FMI 3.0 FMU refuses reaches the master's report with the FMU's message."""
    from cosim.algorithm import CoSimulation
    from cosim.system import MasterError, load_systems
    system = load_systems()["at"]
    cosim = CoSimulation(system, fmu_dir=FMU3_DIR)
    cosim._load()
    try:
        slave = next(iter(cosim.slaves.values()))
        with pytest.raises(MasterError, match="(?s)returned Error from fmi2DoStep .*fmi3DoStep: "
                                              "not allowed in state instantiated"):
            slave.do_step(0.0, 0.01)
    finally:
        cosim.close()


# ---- directional derivatives ----------------------------------------------------------------

def provides_directional_derivatives(fmu):
    """Both interfaces' providesDirectionalDerivatives in the FMU's modelDescription.xml (read
    here: fmpy 0.3 looks for FMI 2.0's providesDirectionalDerivative in FMI 3.0 too)."""
    import xml.etree.ElementTree as ET
    with zipfile.ZipFile(fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    return [root.find(kind).get("providesDirectionalDerivatives") == "true"
            for kind in ("ModelExchange", "CoSimulation")] == [True, True]


# The points where the derivatives are checked: PROJECT_INPUTS' runs, with every input inside
# its range and away from the kinks of min/max at its ends (brake = 0 and lockup = 0 are on
# max(., 0), a throttle of 1 saturates the engine's mu_e), where the derivative does not exist
# and the central difference is half the one-sided one.  The speed controller is sampled: its
# throttle depends on v in continuous time only before the first sample (t = 0).
def _with(stem, seconds=2.0, **start):
    base, inputs = PROJECT_INPUTS.get(stem, ({}, None))
    return dict(base, **start), inputs, seconds


DIRECTIONAL_POINTS = {
    "EngineTC": _with("EngineTC", lockup=0.3),
    "ATGearbox": _with("ATGearbox", brake=0.1),
    "AT4Gearbox": _with("AT4Gearbox", brake=0.1),
    "CVT": _with("CVT", brake=0.1, w_engine=200.0),
    "Vehicle": _with("Vehicle", brake=0.1),
    "VehicleAT": _with("VehicleAT", throttle=0.6, grade=0.02, brake=0.1),
    "VehicleAT4": _with("VehicleAT4", throttle=0.6, grade=0.02, brake=0.1),
    "VehicleCVT": _with("VehicleCVT", throttle=0.6, grade=0.02, brake=0.1),
    "SpeedController": ({"v": 24.9}, None, 0.0),
}


def point_of(fmu, start, inputs, seconds):
    """(inputs at the point, states) of the FMU after `seconds` of a CS run at 10 ms steps
    from the start values `start` with inputs(t) (None: none)."""
    f = instance(fmu)
    vr = f.vr
    for name, value in start.items():
        f.setFloat64([vr[name]], [value])
    f.enterInitializationMode(startTime=0.0)
    f.exitInitializationMode()
    t = 0.0
    for k in range(int(round(seconds / 0.01))):
        if inputs is not None:
            for name, value in inputs(t).items():
                f.setFloat64([vr[name]], [value])
        f.doStep(t, 0.01)
        t = (k + 1) * 0.01
    d = read_model_description(fmu)
    x = f.getFloat64([u.variable.derivative.valueReference for u in d.derivatives])
    at = dict(start, **(inputs(seconds) if inputs is not None else {}))
    f.terminate()
    f.freeInstance()
    return at, x


def model_exchange_at(fmu, start, inputs, x, t):
    """An FMI 3.0 ME instance in continuous-time mode at time t, states x, these inputs."""
    f = instance(fmu, FMU3Model)
    for name, value in start.items():
        f.setFloat64([f.vr[name]], [value])
    f.enterInitializationMode(startTime=0.0)
    f.exitInitializationMode()
    f.enterContinuousTimeMode()
    f.setTime(t)
    for name, value in inputs.items():
        f.setFloat64([f.vr[name]], [value])
    if len(x):
        f.setContinuousStates((ctypes.c_double * len(x))(*x), len(x))
    return f


def check_directional_derivatives(fmu, start, inputs, seconds):
    """d(derivatives, outputs)/d(states, inputs) by fmi3GetDirectionalDerivative, one column
    per known, against central differences of the FMU's own numbers (ME, continuous-time mode,
    relations frozen as for the integrator; h = 1e-6 of the known) at the point `seconds` into
    a run (point_of): within 1e-6 relative plus the differences' rounding noise.  The noise is
    measured: the spread of each value when the known moves by a few ulps, over h (a value
    that is a difference of large terms, such as a lossless gear's power balance, is all
    noise).  Where the forward and backward differences disagree, the point is on a kink the
    FMU's relations decide (a linkage resting on its end stop): the derivative there is the
    one-sided one of the branch taken, and one of them must match instead.  Returns (the
    number of derivatives resolved well above the noise, the number of kinks); raises
    AssertionError naming the first mismatches."""
    d = read_model_description(fmu)
    assert provides_directional_derivatives(fmu)
    at, x = point_of(fmu, start, inputs, seconds)
    f = model_exchange_at(fmu, start, at, x, seconds)
    states = [u.variable.derivative.valueReference for u in d.derivatives]

    def set_state(j, value):
        current = list(f.getFloat64(states))
        current[j] = value
        f.setContinuousStates((ctypes.c_double * len(current))(*current), len(current))
    found = against_central_differences(f, d, set_state)
    f.terminate()
    f.freeInstance()
    return found


def against_central_differences(f, d, set_state, states=None):
    """check_directional_derivatives' comparison on the FMI 3.0 instance f of the FMU whose
    model description is d, where it is; set_state(j, value) puts states[j] at value (states:
    the value references of the states that are knowns, default all).  Returns (resolved,
    kinks) as check_directional_derivatives."""
    if states is None:
        states = [u.variable.derivative.valueReference for u in d.derivatives]
    knowns = states + [v.valueReference for v in d.modelVariables
                       if v.causality == "input" and v.type == "Float64"]
    unknowns = [u.variable.valueReference for u in d.derivatives] + \
        [u.variable.valueReference for u in d.outputs if u.variable.type == "Float64"]
    names = {v.valueReference: v.name for v in d.modelVariables}
    assert knowns and unknowns

    def values():
        return np.array(f.getFloat64(unknowns))

    def set_known(j, value):
        if j < len(states):
            set_state(j, value)
        else:
            f.setFloat64([knowns[j]], [value])

    def close(exact, reference, noise):
        return np.abs(exact - reference) <= 1e-6 * np.abs(reference) + noise
    resolved, kinks = 0, 0
    for j, known in enumerate(knowns):
        exact = np.array(f.getDirectionalDerivative(unknowns, [known], [1.0]))
        value = f.getFloat64([known])[0]
        h = 1e-6 * max(abs(value), 1.0)
        ulp = np.spacing(max(abs(value), 1.0))
        nearby = []
        for k in range(-4, 5):
            set_known(j, value + k * ulp)
            nearby.append(values())
        set_known(j, value + h)
        plus = values()
        set_known(j, value - h)
        minus = values()
        set_known(j, value)
        here = values()
        noise = 4 * np.ptp(nearby, axis=0) / h + \
            1e3 * np.finfo(float).eps * (np.abs(plus) + np.abs(minus)) / (2 * h)
        central = (plus - minus) / (2 * h)
        forward, backward = (plus - here) / h, (here - minus) / h
        kink = ~(np.abs(forward - backward) <= 1e-6 * np.abs(central) + 2 * noise)
        good = close(exact, central, noise) | (kink & (close(exact, forward, noise) |
                                                       close(exact, backward, noise)))
        assert good.all(), [(names[unknowns[i]], names[known], exact[i], central[i],
                             forward[i], backward[i], noise[i])
                            for i in np.flatnonzero(~good)][:5]
        resolved += int(np.count_nonzero(~kink & (np.abs(central) > 1e3 * noise)))
        kinks += int(np.count_nonzero(kink & ~close(exact, central, noise)))
    return resolved, kinks


@pytest.mark.skipif(not PROJECT_FMUS3, reason="run `make fmus` first")
@pytest.mark.parametrize("fmu", PROJECT_FMUS3, ids=project_ids(PROJECT_FMUS3))
def test_directional_derivatives_match_central_differences(fmu):
    """check_directional_derivatives on every project FMU at DIRECTIONAL_POINTS."""
    stem = os.path.splitext(os.path.basename(fmu))[0]
    resolved, kinks = check_directional_derivatives(fmu, *DIRECTIONAL_POINTS[stem])
    # the check has teeth: derivatives well above the noise (a gearbox without states has
    # two), kinks the exception
    assert resolved > 0 and kinks <= resolved // 10, (resolved, kinks)


@pytest.mark.skipif(not PROJECT_FMUS3, reason="run `make fmus` first")
@pytest.mark.parametrize("fmu", PROJECT_FMUS3, ids=project_ids(PROJECT_FMUS3))
def test_directional_derivatives_in_initialization_mode_match_central_differences(fmu):
    """In Initialization Mode, where the initialisation is the evaluation from the start
    values (every project FMU: none has initial equations), d(derivatives, outputs)/d(the
    states' start values, inputs) against central differences of the FMU's own numbers there
    (each value set solves the initialisation again), as check_directional_derivatives.  The
    knowns are what is independent there: the inputs and the states whose start is given
    (initial exact or approx; a start computed from parameters is not a known)."""
    stem = os.path.splitext(os.path.basename(fmu))[0]
    d = read_model_description(fmu)
    states = [u.variable.derivative.valueReference for u in d.derivatives
              if u.variable.derivative.initial in ("exact", "approx")]
    f = instance(fmu, FMU3Model)
    for name, value in DIRECTIONAL_POINTS[stem][0].items():
        f.setFloat64([f.vr[name]], [value])
    f.enterInitializationMode(startTime=0.0)
    resolved, kinks = against_central_differences(
        f, d, lambda j, value: f.setFloat64([states[j]], [value]), states)
    f.exitInitializationMode()
    f.terminate()
    f.freeInstance()
    assert resolved > 0 and kinks <= resolved // 10, (resolved, kinks)


def test_a_start_computed_from_parameters_is_no_known_in_initialization_mode(twins):
    """StartOfParameters: x(start = 2 p, fixed = true), so x's value in Initialization Mode is
    the initialisation's (initial = calculated), no known: refused with a message naming it."""
    _, fmu = twins(os.path.join(MODELS, "InitialisationTests.mo"),
                   "InitialisationTests.StartOfParameters")
    f = instance(fmu, FMU3Model)
    f.enterInitializationMode(startTime=0.0)
    assert failing(f.getDirectionalDerivative, [f.vr["z"]], [f.vr["x"]], [1.0]) == ERROR
    assert "x is no known in Initialization Mode: the initialisation computes it" in f.log.text()
    f.exitInitializationMode()
    f.terminate()
    f.freeInstance()


def test_directional_derivatives_in_initialization_mode_of_initial_equations(twins):
    """Where the initialisation solves a problem of its own, the initial unknowns' derivatives
    are its own steps' (SteadyStateOfInput: x from der(x) = 0 at the initialization, so
    dx/du = 1 there, 0 after it): against the closed form and against central differences of
    the FMU's own numbers in Initialization Mode.  The inputs and the states whose start is
    given are the knowns there; before, every such model was refused."""
    _, fmu = twins(os.path.join(MODELS, "InitialisationTests.mo"),
                   "InitialisationTests.SteadyStateOfInput")
    d = read_model_description(fmu)
    f = instance(fmu, FMU3Model)
    vr = f.vr
    f.enterInitializationMode(startTime=0.0)
    unknowns = [vr["x"], vr["der(x)"], vr["y"]]
    assert f.getDirectionalDerivative(unknowns, [vr["u"]], [1.0]) == [1.0, 0.0, 3.0]
    assert f.getDirectionalDerivative(unknowns, [vr["w"]], [1.0]) == [0.0, 0.0, 6.0]
    resolved, kinks = against_central_differences(
        f, d, lambda j, value: f.setFloat64([vr["w"]], [value]), [vr["w"]])
    assert resolved >= 3 and kinks == 0, (resolved, kinks)
    f.exitInitializationMode()
    assert f.getDirectionalDerivative([vr["y"]], [vr["u"]], [1.0]) == [0.0]
    f.terminate()
    f.freeInstance()


def test_parameters_the_initialisation_computes_have_their_derivatives_there(twins):
    """FinalTemperature: T_final (fixed = false) = (C1 T1 + C2 T2) / (C1 + C2) from the states'
    fixed starts, T_final_half = T_final / 2 and T_final_twice = 2 T_final bound to it; so in
    Initialization Mode d/dT1 = 0.75, 0.375, 1.5 and d/dT2 = 0.25, 0.125, 0.5 (the closed
    form), as central differences there give; after it they are parameters (derivative 0).
    Before, every such model was refused in Initialization Mode."""
    _, fmu = twins(os.path.join(MODELS, "InitialisationTests.mo"),
                   "InitialisationTests.FinalTemperature")
    f = instance(fmu, FMU3Model)
    vr = f.vr
    f.enterInitializationMode(startTime=0.0)
    unknowns = [vr["T_final"], vr["T_final_half"], vr["T_final_twice"]]
    for known, exact in (("T1", [0.75, 0.375, 1.5]), ("T2", [0.25, 0.125, 0.5])):
        assert f.getDirectionalDerivative(unknowns, [vr[known]], [1.0]) == pytest.approx(
            exact, rel=1e-15), known
        value, h = f.getFloat64([vr[known]])[0], 1e-3
        f.setFloat64([vr[known]], [value + h])
        plus = np.array(f.getFloat64(unknowns))
        f.setFloat64([vr[known]], [value - h])
        minus = np.array(f.getFloat64(unknowns))
        f.setFloat64([vr[known]], [value])
        assert (plus - minus) / (2 * h) == pytest.approx(exact, rel=1e-9), known
    f.exitInitializationMode()
    assert f.getDirectionalDerivative(unknowns, [vr["T1"]], [1.0]) == [0.0, 0.0, 0.0]
    f.terminate()
    f.freeInstance()


def test_an_initialisation_without_derivatives_is_refused_there_saying_why(twins):
    """StartFromRamps: x = ramps(u) only in the initial equations, a function of an array
    output filled in a loop, which the exporter does not differentiate: refused in
    Initialization Mode with its reason, given after it (d der(x)/dx = -1)."""
    _, fmu = twins(os.path.join(MODELS, "InitialisationTests.mo"),
                   "InitialisationTests.StartFromRamps")
    f = instance(fmu, FMU3Model)
    vr = f.vr
    f.enterInitializationMode(startTime=0.0)
    assert failing(f.getDirectionalDerivative, [vr["x[1]"]], [vr["u"]], [1.0]) == ERROR
    assert ("the function InitialisationTests.ramps cannot be differentiated: its output y is "
            "not a Real scalar; they are available after") in f.log.text()
    f.exitInitializationMode()
    assert f.getDirectionalDerivative([vr["der(x[1])"]], [vr["x[1]"]], [1.0]) == [-1.0]
    f.terminate()
    f.freeInstance()


def test_a_start_the_initialisation_only_guesses_has_no_effect_there(twins):
    """FixedAlgebraic: the state x starts where the fixed start of its alias y puts it; its own
    start (initial = approx) is only a guess, so in Initialization Mode nothing depends on it
    (d der(x)/d x = 0, as a central difference there gives); after it, d der(x)/d x = -1."""
    _, fmu = twins(os.path.join(MODELS, "InitialisationTests.mo"), "InitialisationTests.FixedAlgebraic")
    d = read_model_description(fmu)
    state = d.derivatives[0].variable.derivative.valueReference
    derivative = d.derivatives[0].variable.valueReference
    f = instance(fmu, FMU3Model)
    f.enterInitializationMode(startTime=0.0)
    assert f.getDirectionalDerivative([derivative], [state], [1.0]) == [0.0]
    f.setFloat64([state], [5.0])
    assert f.getFloat64([derivative]) == [-2.0]
    f.exitInitializationMode()
    assert f.getDirectionalDerivative([derivative], [state], [1.0]) == [-1.0]
    f.terminate()
    f.freeInstance()


# test models whose states and inputs reach the evaluation in other ways: Newton and linear
# blocks, functions with loops (forward-mode functions) and with two outputs, a table, an
# algorithm, noEvent and smooth (DirectionalTests), arrays, index reduction, delay()
DIRECTIONAL_TEST_MODELS = [
    ("DirectionalTests", "Blocks", {}), ("DirectionalTests", "Functions", {}),
    ("DirectionalTests", "Functions", {"u": -0.7}),   # the other branches
    ("ExporterTests", "MassSpringDamper", {}), ("ExporterTests", "NoEventSmooth", {}),
    ("ExporterTests", "Driven", {}), ("ExporterTests", "FunctionSubscript", {}),
    ("ForLoopTests", "LoopWithAlgebraic", {}), ("ArrayTests", "HeatRod", {}),
    ("ArrayTests", "Rotation", {}), ("IndexReductionTests", "Pendulum", {}),
    ("SolverTests", "PredatorPrey", {}), ("EventTests", "DelayedFeedback", {}),
]


@pytest.mark.parametrize("package, model, start", DIRECTIONAL_TEST_MODELS,
                         ids=[f"{p}.{m}{'-' if s else ''}{'-'.join(f'{k}={v}' for k, v in s.items())}"
                              for p, m, s in DIRECTIONAL_TEST_MODELS])
def test_test_models_directional_derivatives_match_central_differences(twins, package, model,
                                                                        start):
    _, fmu = twins(os.path.join(MODELS, package + ".mo"), f"{package}.{model}")
    resolved, kinks = check_directional_derivatives(fmu, start, None, 0.5)
    assert resolved > 0, (resolved, kinks)


@pytest.mark.skipif(not PROJECT_FMUS3, reason="run `make fmus` first")
@pytest.mark.parametrize("fmu", PROJECT_FMUS3, ids=project_ids(PROJECT_FMUS3))
def test_fmi2_directional_derivatives_are_the_fmi3_ones(fmu):
    """fmi2GetDirectionalDerivative of the FMI 2.0 twin at the same point: the same numbers."""
    from fmpy.fmi2 import FMU2Model
    two = project_twin(fmu)
    stem = os.path.splitext(os.path.basename(fmu))[0]
    start, run, t = DIRECTIONAL_POINTS[stem]
    inputs, x = point_of(fmu, start, run, t)
    f3 = model_exchange_at(fmu, start, inputs, x, t)
    d2 = read_model_description(two)
    assert d2.modelExchange.providesDirectionalDerivative
    f2 = FMU2Model(guid=d2.guid, unzipDirectory=extract(two),
                   modelIdentifier=d2.modelExchange.modelIdentifier)
    f2.instantiate()
    vr2 = {v.name: v.valueReference for v in d2.modelVariables}
    for name, value in start.items():
        f2.setReal([vr2[name]], [value])
    f2.setupExperiment(startTime=0.0)
    f2.enterInitializationMode()
    f2.exitInitializationMode()
    f2.enterContinuousTimeMode()
    f2.setTime(t)
    for name, value in inputs.items():
        f2.setReal([vr2[name]], [value])
    f2.setContinuousStates((ctypes.c_double * len(x))(*x), len(x))
    names = [u.variable.name for u in d2.derivatives + d2.outputs if u.variable.type == "Real"]
    knowns = [u.variable.derivative.name for u in d2.derivatives]
    for known in knowns:
        a = f2.getDirectionalDerivative([vr2[n] for n in names], [vr2[known]], [1.0])
        b = f3.getDirectionalDerivative([f3.vr[n] for n in names], [f3.vr[known]], [1.0])
        assert list(a) == list(b), known
    f2.terminate()
    f2.freeInstance()
    f3.terminate()
    f3.freeInstance()


def test_hostile_directional_derivative_calls_are_errors(exporter_twins):
    """fmi3GetDirectionalDerivative (and the FMI 2.0 function under it) before the
    initialisation, with NULLs, with value references that are no Float64 variable or no
    known, with array sizes that do not match and with a seed that is not finite: fmi3Error
    and a message naming the fault; the instance stays usable."""
    _, fmu = exporter_twins("Driven")
    f = instance(fmu, FMU3Model)
    vr = f.vr
    call = raw(f, "fmi3GetDirectionalDerivative")

    def directional(unknowns, knowns, seed, n_seed=None, n_sensitivity=None, out=True):
        u = (ctypes.c_uint32 * len(unknowns))(*unknowns) if unknowns is not None else None
        k = (ctypes.c_uint32 * len(knowns))(*knowns) if knowns is not None else None
        s = (ctypes.c_double * len(seed))(*seed) if seed is not None else None
        n_u, n_k = len(unknowns or ()), len(knowns or ())
        sensitivity = (ctypes.c_double * max(n_u, 1))() if out else None
        status = call(f.component, u, ctypes.c_size_t(n_u), k, ctypes.c_size_t(n_k), s,
                      ctypes.c_size_t(len(seed or ()) if n_seed is None else n_seed), sensitivity,
                      ctypes.c_size_t(n_u if n_sensitivity is None else n_sensitivity))
        return status, list(sensitivity)[:n_u] if out and n_u else None
    assert directional([vr["der(x)"]], [vr["x"]], [1.0])[0] == ERROR
    assert "fmi3GetDirectionalDerivative: not allowed in state instantiated" in f.log.text()
    f.enterInitializationMode(startTime=0.0)
    f.exitInitializationMode()
    f.enterContinuousTimeMode()
    assert directional([vr["der(x)"]], [vr["x"]], [1.0]) == (OK, [-2.0])   # T der(x) = u - x
    assert directional([vr["der(x)"], vr["y"]], [vr["u"]], [3.0]) == (OK, [6.0, 0.0])
    assert directional(None, [vr["x"]], [1.0]) == (OK, None)   # nothing asked: nothing to do
    assert directional([vr["y"]], None, None) == (OK, [0.0])   # no knowns: zero
    assert directional([vr["y"]], None, [1.0])[0] == ERROR
    assert "fmi3GetDirectionalDerivative: nSeed = 1 and nSensitivity = 1, but nKnowns = 0 and " \
           "nUnknowns = 1" in f.log.text()
    assert directional([vr["y"]], [vr["x"]], None, n_seed=1)[0] == ERROR
    assert "fmi3GetDirectionalDerivative: seed[] is NULL" in f.log.text()
    assert directional([vr["y"]], [vr["x"]], [1.0], out=False)[0] == ERROR
    assert "fmi3GetDirectionalDerivative: sensitivity[] is NULL" in f.log.text()
    assert directional([vr["y"]], [vr["x"]], [1.0], n_seed=2)[0] == ERROR
    assert "nSeed = 2 and nSensitivity = 1, but nKnowns = 1 and nUnknowns = 1" in f.log.text()
    assert directional([999], [vr["x"]], [1.0])[0] == ERROR
    assert "value reference 999 is no variable, not a Float64 variable" in f.log.text()
    assert directional([vr["y"]], [vr["T"]], [1.0])[0] == ERROR
    assert f"known value reference {vr['T']} (T) is not a continuous state or an input" \
        in f.log.text()
    assert directional([vr["y"]], [vr["y"]], [1.0])[0] == ERROR
    assert directional([vr["y"]], [vr["x"]], [float("nan")])[0] == ERROR
    assert "fmi3GetDirectionalDerivative: the seed of x is not finite" in f.log.text()
    assert all(status == ERROR for status, _, _ in f.log.messages)
    assert directional([vr["der(x)"]], [vr["x"]], [1.0]) == (OK, [-2.0])   # still usable
    f.terminate()
    f.freeInstance()


# ---- hostile input: the FMI 2.0 runtime's cases (test_runtime.py) through the FMI 3.0 API,
# with its function names and value references in the messages ----

@pytest.mark.parametrize("arguments, named", SETUP_REFUSALS)
def test_enter_initialization_mode_refuses_times_and_tolerances_it_cannot_simulate(
        exporter_twins, arguments, named):
    _, fmu = exporter_twins("Driven")
    f = instance(fmu)
    f.setFloat64([f.vr["u"]], [1.0])
    assert failing(f.enterInitializationMode, *[arguments.get(k) for k in
                                                ("tolerance", "startTime", "stopTime")]) == ERROR
    assert f"fmi3EnterInitializationMode: {named}" in f.log.text()
    untouched = instance(fmu)   # the refused call changed nothing: the same numbers
    untouched.setFloat64([f.vr["u"]], [1.0])
    for g in (f, untouched):
        g.enterInitializationMode(startTime=0.0)
        g.exitInitializationMode()
        g.doStep(0.0, 0.5)
    x = f.getFloat64([f.vr["x"]])[0]
    assert x == untouched.getFloat64([f.vr["x"]])[0] and 0.6 < x < 0.65   # 1 - exp(-1)
    f.freeInstance()
    untouched.freeInstance()


def test_do_step_refuses_points_it_cannot_take_and_steps_past_stop_time(exporter_twins):
    _, fmu = exporter_twins("Driven")
    f = instance(fmu)
    f.enterInitializationMode(startTime=1e7)
    f.exitInitializationMode()
    for point, named in [(np.nan, "currentCommunicationPoint = nan is not finite"),
                         (np.inf, "currentCommunicationPoint = inf is not finite"),
                         (1e7 + 0.009, "currentCommunicationPoint = 10000000.009, but the FMU "
                                       "is at t = 10000000")]:
        assert failing(f.doStep, point, 0.01) == ERROR
        assert f"fmi3DoStep: {named}" in f.log.text()
    assert failing(f.doStep, 1e7, 2e9) == ERROR
    assert "fmi3DoStep: the end of the step = 2010000000 is beyond the times" in f.log.text()
    f.doStep(1e7, 0.01)
    f.freeInstance()
    g = instance(fmu)
    g.enterInitializationMode(startTime=0.0, stopTime=0.3)
    g.exitInitializationMode()
    assert failing(g.doStep, 0.0, 1.0) == ERROR
    assert "fmi3DoStep: the step from t = 0 to 1 goes past stopTime = 0.2999" in g.log.text()
    assert "fmi2" not in g.log.text()
    g.doStep(0.0, 0.3)
    g.freeInstance()


def test_refused_values_are_named_with_their_fmi3_value_references(exporter_twins):
    _, fmu = exporter_twins("Driven")
    f = instance(fmu)
    vr = f.vr
    f.enterInitializationMode(startTime=0.0)
    f.exitInitializationMode()
    for value in (np.nan, np.inf):
        assert failing(f.setFloat64, [vr["T"], vr["u"]], [2.0, value]) == ERROR
        assert f"fmi3SetFloat64: u = {value} is not finite (value reference {vr['u']}, input)" \
            in f.log.text()
    assert f.getFloat64([vr["T"], vr["u"]]) == [0.5, 0.0]   # nothing was set
    for step, named in [(1e-20, "below the smallest step, 1e-12 s"), (-1e-3, "is negative"),
                        (np.nan, "is not finite")]:
        assert failing(f.setFloat64, [vr["solver.step"]], [step]) == ERROR
        assert f"fmi3SetFloat64: solver.step = {step:g} " in f.log.text()
        assert f"{named}" in f.log.text()
        assert f"(value reference {vr['solver.step']}, parameter)" in f.log.text()
    assert failing(f.setInt32, [vr["solver.maxSteps"]], [0]) == ERROR
    assert "fmi3SetInt32: solver.maxSteps = 0 is not at least 1 (value reference " \
           f"{vr['solver.maxSteps']}, parameter)" in f.log.text()
    assert failing(f.setFloat64, [vr["der(x)"]], [1.0]) == ERROR
    assert f"fmi3SetFloat64: cannot set der(x) (value reference {vr['der(x)']}, state " \
           "derivative)" in f.log.text()
    f.doStep(0.0, 0.1)   # still usable
    f.freeInstance()


@pytest.mark.parametrize("changes, named", [(c, n) for c, n in FORGED_STATES
                                            if all(isinstance(k, str) for k in c)])
def test_forged_fmu_states_are_refused(exporter_twins, changes, named):
    """The FMI 2.0 runtime's forged header fields (the model's variables are at other offsets
    here), behind the FMI 3.0 state's 8-byte header."""
    _, fmu = exporter_twins("Driven")
    f = instance(fmu)
    f.enterInitializationMode(startTime=0.0)
    f.exitInitializationMode()
    f.doStep(0.0, 0.3)
    serialized = f.serializeFMUState(f.getFMUState())
    assert failing(f.deserializeFMUState, serialized[:8] + forged(serialized[8:], changes)) \
        == ERROR
    assert f"fmi3DeserializeFMUState: the FMU state is refused, {named}" in f.log.text()
    f.doStep(0.3, 0.1)   # the instance is as it was
    f.setFMUState(f.deserializeFMUState(serialized))
    f.freeInstance()


# ---- CVode with the FMU's Jacobian ----

def cvode_with_jacobian(base, states, derivatives, exact):
    """(a subclass of base, fmpy's CVodeSolver, and its counts {"steps", "jacobians"}): CVode
    as fmpy sets it up (BDF, dense linear solver), with the Jacobian d(der(x))/dx taken from
    fmi3GetDirectionalDerivative, one column per state, where `exact` (CVodeSetJacFn; fmpy
    itself leaves CVode to its difference quotients); steps counted over the solver's
    re-initialisations at events."""
    from fmpy.sundials.libraries import sundials_cvode, sundials_sunmatrixdense
    from fmpy.sundials.nvector_serial import NV_DATA_S
    from fmpy.sundials.sundials_nvector import N_Vector
    jacobian_type = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_double, N_Vector, N_Vector,
                                     ctypes.c_void_p, ctypes.c_void_p, N_Vector, N_Vector,
                                     N_Vector)
    set_jacobian = sundials_cvode.CVodeSetJacFn
    set_jacobian.argtypes, set_jacobian.restype = [ctypes.c_void_p, jacobian_type], ctypes.c_int
    get_steps = sundials_cvode.CVodeGetNumSteps
    get_steps.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_long)]
    get_steps.restype = ctypes.c_int
    matrix_data = sundials_sunmatrixdense.SUNDenseMatrix_Data
    matrix_data.argtypes, matrix_data.restype = [ctypes.c_void_p], ctypes.POINTER(ctypes.c_double)
    counts = {"steps": 0, "jacobians": 0}

    class Solver(base):
        def __init__(self, **arguments):
            super().__init__(**arguments)
            self.fmu = arguments["get_x"].__self__
            if exact:
                self.jacobian_ = jacobian_type(self.jacobian)
                assert set_jacobian(self.cvode_mem, self.jacobian_) == 0

        def jacobian(self, t, y, fy, matrix, user_data, tmp1, tmp2, tmp3):
            self.set_time(t)
            self.set_x(NV_DATA_S(y), self.nx)
            data, n = matrix_data(matrix), self.nx
            for j in range(n):   # SUNDenseMatrix: column major
                column = self.fmu.getDirectionalDerivative(derivatives, [states[j]], [1.0])
                for i in range(n):
                    data[j * n + i] = column[i]
            counts["jacobians"] += 1
            return 0

        def steps(self):
            n = ctypes.c_long()
            assert get_steps(self.cvode_mem, ctypes.byref(n)) == 0
            return n.value

        def reset(self, time):   # CVodeReInit starts the counts again
            counts["steps"] += self.steps()
            return super().reset(time)

        def __del__(self):
            counts["steps"] += self.steps()
            super().__del__()
    return Solver, counts


@pytest.mark.slow
@pytest.mark.skipif(not PROJECT_FMUS3, reason="run `make fmus` first")
@pytest.mark.parametrize("fmu", PROJECT_FMUS3, ids=project_ids(PROJECT_FMUS3))
def test_cvode_with_the_fmus_jacobian_integrates_the_same_states(fmu, monkeypatch):
    """fmpy's ME simulation of 10 s with CVode, once with its difference-quotient Jacobian and
    once with the FMU's exact one: the exact one is used, and the states at the end agree to
    ten times what CVode controls (fmpy's relative tolerance 1e-4 and the absolute one it
    derives, 1e-4 times the nominal value 1).  The step counts are not asserted: with the
    exact Jacobian CVode takes fewer steps on four of the six FMUs with states and more on
    two (CVT 285 against 280, VehicleAT4 788 against 754; docs/fmi3.md)."""
    import gc

    import fmpy.sundials
    d = read_model_description(fmu)
    if not d.derivatives:
        pytest.skip("no continuous states")
    stem = os.path.splitext(os.path.basename(fmu))[0]
    start = DIRECTIONAL_POINTS[stem][0]
    states = [u.variable.derivative.valueReference for u in d.derivatives]
    derivatives = [u.variable.valueReference for u in d.derivatives]
    names = [u.variable.derivative.name for u in d.derivatives]
    base = fmpy.sundials.CVodeSolver
    runs = {}
    for exact in (False, True):
        solver, counts = cvode_with_jacobian(base, states, derivatives, exact)
        monkeypatch.setattr(fmpy.sundials, "CVodeSolver", solver)
        result = simulate_fmu(fmu, fmi_type="ModelExchange", solver="CVode", stop_time=10.0,
                              start_values=start, output_interval=0.01, output=names)
        gc.collect()   # the solver's __del__ adds its last count
        runs[exact] = result, counts
    (plain, without), (exact, with_) = runs[False], runs[True]
    assert with_["jacobians"] > 0 and without["jacobians"] == 0
    assert with_["steps"] > 0 and without["steps"] > 0
    assert plain["time"][-1] == exact["time"][-1] == 10.0
    for name in names:
        x, y = plain[name][-1], exact[name][-1]
        scale = np.max(np.abs(plain[name]))
        assert abs(x - y) <= 10 * (1e-4 * scale + 1e-4), (name, x, y)


def test_hostile_fmi2_directional_derivative_calls_are_errors(exporter_twins):
    """The same refusals in the FMI 2.0 twin's fmi2GetDirectionalDerivative, in its value
    references."""
    from fmpy.fmi2 import FMU2Model
    two, _ = exporter_twins("Driven")
    d = read_model_description(two)
    from test_runtime import Log as Log2
    log = Log2()
    f = FMU2Model(guid=d.guid, unzipDirectory=extract(two),
                  modelIdentifier=d.modelExchange.modelIdentifier)
    f.instantiate(callbacks=log.callbacks)
    vr = {v.name: v.valueReference for v in d.modelVariables}
    call = f.dll.fmi2GetDirectionalDerivative
    call.restype = ctypes.c_int

    def directional(unknowns, knowns, seed, out=True):
        u = (ctypes.c_uint * len(unknowns))(*unknowns) if unknowns is not None else None
        k = (ctypes.c_uint * len(knowns))(*knowns) if knowns is not None else None
        s = (ctypes.c_double * len(seed))(*seed) if seed is not None else None
        n_u, n_k = len(unknowns or ()), len(knowns or seed or ())
        sensitivity = (ctypes.c_double * max(n_u, 1))() if out else None
        status = call(f.component, u, ctypes.c_size_t(n_u), k, ctypes.c_size_t(n_k), s,
                      sensitivity)
        return status, list(sensitivity)[:n_u] if out and n_u else None

    def logged(text):
        return text in log.text()
    assert directional([vr["der(x)"]], [vr["x"]], [1.0])[0] == ERROR
    assert logged("fmi2GetDirectionalDerivative: not allowed in state instantiated")
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    f.enterContinuousTimeMode()
    assert directional([vr["der(x)"]], [vr["x"]], [1.0]) == (OK, [-2.0])
    assert directional([vr["y"]], None, [1.0])[0] == ERROR
    assert logged("fmi2GetDirectionalDerivative: vKnown_ref[] is NULL")
    assert directional([vr["y"]], [vr["x"]], None)[0] == ERROR
    assert logged("fmi2GetDirectionalDerivative: dvKnown[] is NULL")
    assert directional([vr["y"]], [vr["x"]], [1.0], out=False)[0] == ERROR
    assert logged("fmi2GetDirectionalDerivative: dvUnknown[] is NULL")
    assert directional([vr["y"]], [vr["T"]], [1.0])[0] == ERROR
    assert logged(f"fmi2GetDirectionalDerivative: known value reference {vr['T']} (T) is not a "
                  "continuous state or an input (Real)")
    assert directional([vr["y"]], [999], [1.0])[0] == ERROR
    assert logged("fmi2GetDirectionalDerivative: known value reference 999 is not a continuous "
                  "state or an input (Real)")
    assert directional([999], [vr["x"]], [1.0])[0] == ERROR
    assert logged("fmi2GetDirectionalDerivative: invalid value reference 999")
    assert directional([vr["y"]], [vr["x"]], [float("inf")])[0] == ERROR
    assert logged("fmi2GetDirectionalDerivative: the seed of x is not finite")
    assert all(status == ERROR for status, _, _ in log.messages)
    assert directional([vr["der(x)"], vr["y"]], [vr["u"]], [3.0]) == (OK, [6.0, 0.0])
    f.terminate()
    f.freeInstance()


# ---- the Reference FMUs' FMI 3.0 models in the master ----

REFERENCE_FMUS = os.path.join(SHARED, "reference-fmus-0.0.41")


@pytest.fixture(scope="session")
def reference_fmus(tmp_path_factory):
    """The Reference FMUs' FMI 3.0 BouncingBall, Dahlquist and VanDerPol, built with CMake from
    their source in ../shared (read only: the build is in a temporary directory)."""
    import shutil
    if shutil.which("cmake") is None:
        pytest.skip("cmake is not installed")
    assert os.path.isdir(REFERENCE_FMUS), f"{REFERENCE_FMUS} is missing (../shared)"
    build = tmp_path_factory.mktemp("reference-fmus")
    names = ["BouncingBall", "Dahlquist", "VanDerPol"]
    for command in (["cmake", "-S", REFERENCE_FMUS, "-B", str(build), "-DFMI_VERSION=3",
                     "-DCMAKE_BUILD_TYPE=Release"],
                    ["cmake", "--build", str(build), "--target", *names]):
        result = subprocess.run(command, capture_output=True, text=True)
        assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    return {name: str(build / "fmus" / f"{name}.fmu") for name in names}


@pytest.mark.slow
@pytest.mark.parametrize("name", ["BouncingBall", "Dahlquist", "VanDerPol"])
@pytest.mark.parametrize("path", ["slave", "loop"])
def test_reference_fmus_run_in_the_master_and_give_their_reference_results(reference_fmus,
                                                                            name, path):
    """Another producer's FMI 3.0 FMUs through the master's FMI 3.0 face (cosim/fmi3.py): its
    set-up calls, then the steps and reads either by its Fmi3Slave methods or by the FMI
    2.0-shaped functions the hot loops call (cosim/fmi3_shim.c), at the communication points of
    the Reference FMUs' own results (<name>_out.csv): the same numbers, to the bit."""
    from cosim.fmi3 import Fmi3Slave
    fmu = reference_fmus[name]
    d = read_model_description(fmu)
    reference = np.genfromtxt(os.path.join(REFERENCE_FMUS, name, f"{name}_out.csv"),
                              delimiter=",", names=True)
    columns = reference.dtype.names[1:]
    vr = {v.name: v.valueReference for v in d.modelVariables}
    vrs = [vr[c] for c in columns]
    messages = []
    slave = Fmi3Slave(d, extract(fmu), "reference", messages)
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    if path == "loop":
        do_step = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double,
                                   ctypes.c_double, ctypes.c_int)(
            slave.fmi2_functions["fmi2DoStep"])
        get_real = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint),
                                    ctypes.c_size_t, ctypes.POINTER(ctypes.c_double))(
            slave.fmi2_functions["fmi2GetReal"])
        refs, values = (ctypes.c_uint * len(vrs))(*vrs), (ctypes.c_double * len(vrs))()

        def step(t, h):
            assert do_step(slave.fmi2_component, t, h, 1) == OK

        def read():
            assert get_real(slave.fmi2_component, refs, len(vrs), values) == OK
            return list(values)
    else:
        def step(t, h):
            slave.doStep(t, h)

        def read():
            return slave.getReal(vrs)
    t = reference["time"]
    ours = [read()]
    for k in range(len(t) - 1):
        step(t[k], t[k + 1] - t[k])
        ours.append(read())
    assert np.array_equal(np.array(ours), np.array([reference[c] for c in columns]).T)
    assert messages == []
    slave.terminate()
    slave.freeInstance()
