"""The initialization problem (MLS 8.6): fixed start values of variables that are not states
(algebraic aliases, variables index reduction does not keep as states) are initial equations;
a redundant one is checked; parameters with fixed = false are computed by the initialization;
discrete variables of an algorithm's when-statements take their initial equations.  Each model
of tests/models/InitialisationTests.mo is simulated in Co-Simulation and Model Exchange and
compared with its closed form; the guard's account of every fixed start is in model.c."""
import math
import os
import zipfile

import numpy as np
import pytest
from conftest import MODELS, SHARED, simulate_logged
from fmpy import simulate_fmu
from fmpy.util import read_csv

from fmus.build import translate
from fmus.cache import build_cached
from fmus.errors import ModelError, ModelWarning

INTERFACES = ["CoSimulation", "ModelExchange"]
# Integrated states against their closed forms: the adaptive integrators run at a relative
# (= absolute) tolerance of 1e-8, whose global error over a few seconds is ~1e-6.
STATE_ERROR = 1e-5
SOURCE = f"{MODELS}/InitialisationTests.mo"


@pytest.fixture(scope="module")
def fmu(corpus_fmu):
    return lambda name: corpus_fmu(f"InitialisationTests.{name}")


def simulate(path, interface, stop, **kwargs):
    r = simulate_fmu(path, fmi_type=interface, stop_time=stop, output_interval=0.01,
                     relative_tolerance=1e-8, **kwargs)
    return r[np.append(np.diff(r["time"]) > 0, True)]   # ME repeats event instants


def model_c(path) -> str:
    with zipfile.ZipFile(path) as z:
        return z.read("sources/model.c").decode()


@pytest.mark.parametrize("interface", INTERFACES)
def test_fixed_start_of_an_alias_of_a_state_is_its_initial_value(fmu, interface):
    r = simulate(fmu("FixedAlgebraic"), interface, 2.0, output=["x", "y"])
    exact = 2 * np.exp(-r["time"])
    assert r["x"][0] == 2.0
    assert np.max(np.abs(r["x"] - exact)) < STATE_ERROR and np.array_equal(r["x"], r["y"])


@pytest.mark.parametrize("interface", INTERFACES)
def test_fixed_start_of_an_alias_beside_an_initial_equation(fmu, interface):
    """Without the fixed start as an initial equation the problem lacks one equation."""
    r = simulate(fmu("FixedAlgebraicWithInitialEquation"), interface, 2.0, output=["x", "z"])
    assert np.max(np.abs(r["x"] - 2 * np.exp(-r["time"]))) < STATE_ERROR
    assert np.max(np.abs(r["z"] - (1 + r["time"]))) < 1e-9


@pytest.mark.parametrize("interface", INTERFACES)
def test_fixed_starts_on_a_flange_through_aliases(fmu, interface):
    r = simulate(fmu("Oscillator"), interface, 3.0, output=["phi", "w", "flange.phi"])
    t = r["time"]
    amplitude = math.hypot(1, 0.25)     # of phi; w's is twice that (relative tolerance)
    assert r["phi"][0] == 1.0 and r["w"][0] == 0.5
    assert np.max(np.abs(r["phi"] - (np.cos(2 * t) + 0.25 * np.sin(2 * t)))) < STATE_ERROR * amplitude
    assert np.max(np.abs(r["w"] - (-2 * np.sin(2 * t) + 0.5 * np.cos(2 * t)))) < STATE_ERROR * 2 * amplitude


@pytest.mark.parametrize("interface", INTERFACES)
def test_fixed_starts_of_variables_index_reduction_does_not_keep_as_states(fmu, interface):
    path = fmu("RigidDummies")
    r = simulate(path, interface, 2.0, output=["phi1", "phi2", "w1"])
    t = r["time"]
    exact = 0.5 + t + 2 * t ** 2 / (2 * 4)
    assert np.max(np.abs(r["phi1"] - exact)) < STATE_ERROR and np.max(np.abs(r["phi2"] - exact)) < STATE_ERROR
    assert np.max(np.abs(r["w1"] - (1 + 2 * t / 4))) < STATE_ERROR
    text = model_c(path)
    assert "states: phi1, w1" in text
    assert "phi2 (start 0.5): the initial equation phi2 = phi2.start (MLS 8.6)" in text


@pytest.mark.parametrize("interface", INTERFACES)
def test_redundant_fixed_start_that_agrees_is_checked(fmu, interface):
    path = fmu("Redundant")
    r = simulate(path, interface, 1.0, output=["x", "y"])
    assert np.max(np.abs(r["y"] - 2 * np.exp(-r["time"]))) < STATE_ERROR
    assert "y (start y0): the initial equation y = y.start, redundant" in model_c(path)


@pytest.mark.parametrize("interface", INTERFACES)
def test_redundant_fixed_start_that_contradicts_fails_naming_it(fmu, interface):
    result, log = simulate_logged(fmu("Redundant"), fmi_type=interface, stop_time=1.0,
                                  start_values={"y0": 3.0})
    assert result is None
    assert "inconsistent start values: y has the fixed start value 3" in log
    assert "give it 2" in log


@pytest.mark.parametrize("interface", INTERFACES)
def test_initial_equations_of_discretes_an_algorithm_when_statement_assigns(fmu, interface):
    """b and n are each given by an initial equation and by the algorithm (which at t = 0
    says b = pre(b)): counted once, not twice."""
    r = simulate(fmu("AlgorithmBoolean"), interface, 1.0, output=["b", "n", "x"])
    t = r["time"]
    off = np.abs(t - 0.5) > 1e-6
    assert np.array_equal(r["b"][off], (t <= 0.5)[off])
    assert np.array_equal(r["n"][off], np.where(t <= 0.5, 3, 4)[off])


@pytest.mark.parametrize("interface", INTERFACES)
def test_parameter_with_fixed_false_is_computed_by_the_initialization(fmu, interface):
    path = fmu("FinalTemperature")
    r = simulate(path, interface, 1.0,
                 output=["T1", "T2", "T_final", "T_final_half", "T_final_twice"])
    t, final = r["time"], (15 * 373.15 + 5 * 273.15) / 20
    assert np.all(r["T_final"] == pytest.approx(final, rel=1e-14))
    assert np.all(r["T_final_half"] == pytest.approx(final / 2, rel=1e-14))
    assert np.all(r["T_final_twice"] == pytest.approx(2 * final, rel=1e-14))
    rate = 10 * 20 / (15 * 5)
    assert np.max(np.abs(r["T1"] - (final + 25 * np.exp(-rate * t)))) < STATE_ERROR * final
    assert np.max(np.abs(r["T2"] - (final - 75 * np.exp(-rate * t)))) < STATE_ERROR * final


def test_parameter_with_fixed_false_is_a_calculated_parameter(fmu):
    from fmpy import read_model_description
    variables = {v.name: v for v in read_model_description(fmu("FinalTemperature")).modelVariables}
    for name in ("T_final", "T_final_half", "T_final_twice"):
        v = variables[name]
        assert (v.causality, v.variability, v.initial) == ("calculatedParameter", "fixed",
                                                           "calculated"), name


@pytest.mark.parametrize("interface", INTERFACES)
def test_fixed_per_element_of_an_array(fmu, interface):
    r = simulate(fmu("PerElementFixed"), interface, 1.0, output=["x[1]", "x[2]"])
    decay = np.exp(-r["time"])
    assert np.max(np.abs(r["x[1]"] - decay)) < STATE_ERROR
    assert np.max(np.abs(r["x[2]"] - 5 * decay)) < STATE_ERROR * 5


def test_every_fixed_start_is_listed_in_model_c(fmu):
    text = model_c(fmu("Oscillator"))
    assert "flange.phi (start 1): the initial equation flange.phi = flange.phi.start" in text
    assert "flange.w (start 0.5): the initial equation flange.w = flange.w.start" in text


def write(tmp_path, name, text):
    path = tmp_path / f"{name}.mo"
    path.write_text(text)
    return str(path)


def test_initial_equation_against_a_fixed_state_is_refused(tmp_path):
    path = write(tmp_path, "Twice", "model Twice\n  Real x(start = 1, fixed = true);\n"
                 "equation\n  der(x) = -x;\ninitial equation\n  x = 2;\nend Twice;\n")
    with pytest.raises(ModelError) as info:
        translate(path, "Twice")
    message = str(info.value)
    assert "MLS 8.6" in message and "x = 2" in message
    assert "x has fixed = true" in message


def test_underdetermined_initialization_keeps_start_values_and_says_so(tmp_path):
    path = write(tmp_path, "Under", "model Under\n  Real x(start = 3);\n  Real z(start = 5);\n"
                 "equation\n  der(x) = -x;\n  der(z) = -z;\ninitial equation\n  der(x) = -1;\n"
                 "end Under;\n")
    with pytest.warns(ModelWarning, match="do not determine z: they start at their start"):
        translation = translate(path, "Under")
    assert "z = 5" in translation.model_c


def test_the_guard_refuses_a_fixed_start_the_initialization_leaves_out():
    """check_accounts on an initialization that lost the initial equation y = y.start (as the
    exporter's did before): the build fails naming y, not a silent x(0) = 0."""
    from fmus import build
    from fmus.analysis import initialisation, structure
    from fmus.frontend import flatten
    model = flatten.load(SOURCE, "InitialisationTests.FixedAlgebraic")
    roles = structure.classify(model)
    plan = initialisation.plan(model, roles, model.name, build._pre_as_value)
    assert [a.how for a in plan.accounts] == [initialisation.EQUATION]
    with pytest.raises(ModelError, match="fixed start values of y are not honoured"):
        initialisation.check_accounts(model, roles, plan, [], [])
    plan.accounts = []
    with pytest.raises(ModelError, match="fixed start values of y are not honoured"):
        initialisation.check_accounts(model, roles, plan, [], [])


# ---- MSL examples whose initialization needs the above --------------------------------------

MSL = os.path.join(SHARED, "msl", "ModelicaStandardLibrary-4.1.0")
REFERENCE = os.path.join(SHARED, "msl", "reference-results-4.1.0")


def reference_settings(folder):
    """The experiment the reference was made with (creation.txt)."""
    settings = {}
    for line in open(os.path.join(folder, "creation.txt")):
        key, _, value = line.split("//")[0].partition("=")
        if key.strip() in ("StartTime", "StopTime", "Interval", "Tolerance"):
            settings[key.strip()] = float(value)
    return settings


@pytest.mark.slow
@pytest.mark.parametrize("example,starts", [
    # fixed starts of mass.s, which is no state: the relative positions (stateSelect = prefer)
    # are, and s_rel(0) = 4.5 - 0.5 - 3 = 1 follows from them
    ("Mechanics.Translational.Examples.Damper",
     {"damper1.s_rel": 1.0, "damper2.s_rel": 1.0, "springDamper3.s_rel": 1.0}),
    # the parameter T_final_K (fixed = false) computed by the initialization
    ("Thermal.HeatTransfer.Examples.TwoMasses", {"T_final_K": (15 * 373.15 + 15 * 273.15) / 30}),
    # LimPID limits its output with Nonlinear.Limiter's homotopy(actual = smooth(0, if u > uMax
    # then uMax ...), simplified = ...): homotopy is its actual argument (MLS 3.7.4)
    ("Blocks.Examples.PID_Controller", {}),
])
def test_msl_example_against_its_reference(tmp_path, example, starts):
    """Every comparison signal within 2e-3 of its range of the Modelica Association's reference
    at every reference point (stricter than their tube, which also allows 2e-3 in time), in
    Co-Simulation and Model Exchange at the reference's settings."""
    folder = os.path.join(REFERENCE, "Modelica", *example.split("."))
    ref = read_csv(os.path.join(folder, os.path.basename(folder) + ".csv"))
    signals = [s.strip() for s in open(os.path.join(folder, "comparisonSignals.txt"))
               if s.strip() not in ("", "time")]
    settings = reference_settings(folder)
    path = str(tmp_path / "example.fmu")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("MODELICAPATH", MSL)
        build_cached(os.path.join(MSL, "Modelica"), f"Modelica.{example}", path)
    for interface in INTERFACES:
        r = simulate_fmu(path, fmi_type=interface, start_time=settings["StartTime"],
                         stop_time=settings["StopTime"], output_interval=settings["Interval"],
                         relative_tolerance=settings["Tolerance"], output=signals + list(starts))
        for name, value in starts.items():
            assert r[name][0] == pytest.approx(value, rel=1e-12), (interface, name)
        for s in signals:
            span = max(np.ptp(ref[s]), np.max(np.abs(ref[s])))
            error = np.max(np.abs(np.interp(ref["time"], r["time"], r[s]) - ref[s]))
            assert error <= 2e-3 * span, (interface, s, error / span)


@pytest.mark.parametrize("name", ["FinalTemperature", "RigidDummies", "AlgorithmBoolean",
                                  "FixedAlgebraicWithInitialEquation"])
def test_fmpy_validates_the_model_description(fmu, name):
    from fmpy.validation import validate_fmu
    assert validate_fmu(fmu(name)) == []


# (FixedAlgebraic has no Known of initialization to perturb; perturbing one of Redundant's
# contradicts its redundant fixed start, tested above)
@pytest.mark.parametrize("name", ["FinalTemperature", "RigidDummies", "Oscillator"])
def test_model_structure_lists_the_dependencies(fmu, name):
    """The initial unknowns' and the continuous unknowns' dependencies (ModelStructure), found
    by perturbing each known (test_model_structure)."""
    from test_model_structure import check_continuous_unknowns, check_initial_unknowns
    assert check_initial_unknowns(fmu(name)) == []
    assert check_continuous_unknowns(fmu(name)) == []


def test_parameter_with_fixed_false_and_a_binding_is_diagnosed():
    with pytest.warns(ModelWarning, match="T_final_half has fixed = false and a binding: it is "
                      "solved from its binding"):
        translate(SOURCE, "InitialisationTests.FinalTemperature")


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_an_assert_in_a_when_clause_on_initial_is_checked_at_the_initialization(fmu, interface):
    """`when initial() then assert(x > 0.5, ...)`, as Translational.Components.
    MassWithStopAndFriction checks its start: with x0 = 1 the run goes on past t = ln 2, where
    x = exp(-t) falls below 0.5 (the when-clause fired once); with x0 = 0.25 the initialization
    fails with the assertion's message."""
    result, log = simulate_logged(fmu("AssertAtInitial"), fmi_type=interface, stop_time=2.0,
                                  output_interval=0.25, output=["x"], relative_tolerance=1e-10)
    assert result is not None, log
    # (CVode's error at relative tolerance 1e-10 is 1.2e-7 of x at t = 2)
    np.testing.assert_allclose(result["x"], np.exp(-result["time"]), rtol=1e-6)
    assert result["x"][-1] < 0.5
    result, log = simulate_logged(fmu("AssertAtInitial"), fmi_type=interface, stop_time=2.0,
                                  start_values={"x0": 0.25})
    assert result is None and "x must start above 0.5" in log, log
