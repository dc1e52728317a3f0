"""Index reduction (fmus/analysis/index_reduction.py) on the models of tests/models/IndexReductionTests.mo:
each against a closed form, a conserved quantity or the model reduced by hand, in Co-Simulation
(every integrator) and Model Exchange; the states chosen, with and without stateSelect; the
errors for what index reduction cannot fix."""
import math
import warnings

import numpy as np
import pytest
from conftest import INDEX_MODELS, simulate_logged, with_library
from fmpy import read_model_description
from fmpy.validation import validate_fmu
from test_exporter import RUN_IDS, RUNS, simulate
from test_model_structure import check_continuous_unknowns, check_initial_unknowns
from test_standards import compile_sources_strictly

from fmus.build import translate
from fmus.errors import ModelError, ModelWarning


def states_of(fmu):
    """The FMU's continuous states, in the order of its Derivatives."""
    return [d.variable.derivative.name for d in read_model_description(fmu).derivatives]


def warnings_of(path, model):
    """The messages of the ModelWarnings that translating `model` issues."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ModelWarning)
        with_library(translate, path, model)
    return [str(w.message) for w in caught if issubclass(w.category, ModelWarning)]


def translation_warnings(model):
    return warnings_of(INDEX_MODELS, f"IndexReductionTests.{model}")


def export_error(model):
    with pytest.raises(ModelError) as info:
        with_library(translate, INDEX_MODELS, f"IndexReductionTests.{model}")
    return str(info.value)


def run_with_log(fmu, interface, stop, **kwargs):
    """(result or None, log text) of a run that may fail."""
    return simulate_logged(fmu, fmi_type=interface, stop_time=stop, output_interval=0.01,
                           **kwargs)


# ---- rigid connections of inertias ---------------------------------------------------------

@pytest.mark.parametrize("model,state", [("RigidInertias", "w1"), ("RigidInertiasNever", "w2")])
@pytest.mark.parametrize("interface,solver", RUNS, ids=RUN_IDS)
def test_two_inertias_joined_rigidly(index_fmu, model, state, interface, solver):
    fmu = index_fmu(model)
    assert states_of(fmu) == [state]
    r = simulate(fmu, interface, 2.0, solver=solver, output=["w1", "w2", "tau"])
    J1, J2, tau = 2.0, 3.0, 1.0
    assert np.allclose(r["w1"], tau * r["time"] / (J1 + J2), rtol=0, atol=1e-10)
    assert np.array_equal(r["w2"], r["w1"])
    assert np.allclose(r["tau"], J2 * tau / (J1 + J2), rtol=1e-12)


@pytest.mark.parametrize("interface,solver", RUNS, ids=RUN_IDS)
def test_two_inertias_joined_rigidly_by_their_angles(index_fmu, interface, solver):
    """The joint on the angles is differentiated twice; the angle and the speed of inertia 1
    are the states."""
    fmu = index_fmu("RigidInertiasAngles")
    assert states_of(fmu) == ["phi1", "w1"]
    r = simulate(fmu, interface, 2.0, solver=solver, output=["phi1", "phi2", "w2", "tau"])
    a = 1.0 / (2.0 + 3.0)
    t = r["time"]
    # CVode at a relative tolerance of 1e-8 is the least exact: about 1e-8.
    assert np.allclose(r["phi1"], a * t ** 2 / 2, rtol=0, atol=1e-7)
    assert np.allclose(r["phi2"], r["phi1"], rtol=0, atol=1e-12)
    assert np.allclose(r["w2"], a * t, rtol=0, atol=1e-7)
    assert np.allclose(r["tau"], 3.0 * a, rtol=1e-12)


GEARED = {"GearedInertias": (0.0, 10.0, (0.5, 3.0), (4.1,)),
          "GearedInertiasOutputState": (0.0, 10.0, (0.5, 3.0), (4.1,)),
          "GearedStartSpeeds": (41.0, 10.0, (0.5, 3.0), (4.1,)),
          "GearTrain": (0.0, 10.0, (0.2, 0.5, 4.0), (3.0, 2.0))}


@pytest.mark.parametrize("model", GEARED)
@pytest.mark.parametrize("interface,solver", RUNS, ids=RUN_IDS)
def test_inertias_through_gears_of_the_library(index_fmu, model, interface, solver):
    """HMMWV.Components.Mechanics: Inertia - IdealGear - Inertia (- IdealGear - Inertia) with
    no compliance: the input accelerates as one inertia J1 + J2 / i1^2 + J3 / (i1 i2)^2 (the
    speed behind each gear is w1 / (i1 ...))."""
    w0, tau, inertias, ratios = GEARED[model]
    fmu = index_fmu(model)
    names = [f"inertia{k + 1}.w" for k in range(len(inertias))]
    r = simulate(fmu, interface, 2.0, solver=solver, output=names)
    speed = 1 / np.cumprod((1.0,) + ratios)          # w_k / w1
    J = sum(j * s ** 2 for j, s in zip(inertias, speed))
    w1 = w0 + tau * r["time"] / J
    for name, s in zip(names, speed):
        assert np.allclose(r[name], w1 * s, rtol=1e-12, atol=1e-10), name


def test_state_select_prefer_moves_the_state_to_the_output(index_fmu):
    assert states_of(index_fmu("GearedInertias")) == ["inertia1.w"]
    assert states_of(index_fmu("GearedInertiasOutputState")) == ["inertia2.w"]


@pytest.mark.parametrize("interface,solver", RUNS, ids=RUN_IDS)
def test_gear_ratio_changing_with_time(index_fmu, interface, solver):
    """The derivative of w1 = r(t) w2 needs der(r); the ideal gear does no work, so
    (J2 + r^2 J1) w2^2 is constant."""
    fmu = index_fmu("VariableRatio")
    r = simulate(fmu, interface, 6.0, solver=solver, output=["inertia1.w", "inertia2.w"])
    t = r["time"]
    ratio, J1, J2 = 2.0 + np.sin(t), 0.5, 3.0
    exact = np.sqrt((J2 + 4.0 * J1) / (J2 + ratio ** 2 * J1))
    # Rosenbrock 2(3) at a relative tolerance of 1e-8 is the least exact: 2e-6 (as on the
    # same motion written as an ODE by hand); the others 1e-8 ... 2e-7.
    assert np.max(np.abs(r["inertia2.w"] - exact)) < 1e-5
    assert np.allclose(r["inertia1.w"], ratio * r["inertia2.w"], rtol=1e-12)


@pytest.mark.parametrize("interface,solver", RUNS, ids=RUN_IDS)
def test_gear_shifted_by_a_when_clause(index_fmu, interface, solver):
    fmu = index_fmu("ShiftedGear")
    assert states_of(fmu) == ["w1"]
    r = simulate(fmu, interface, 2.0, step=0.1, solver=solver, output=["w1", "w2", "gear"])
    r = r[np.append(np.diff(r["time"]) > 0, True)]   # ME repeats the event instant
    t = r["time"]
    J1, J2, tau = 1.0, 3.0, 1.0
    before = tau * np.minimum(t, 1.0) / (J1 + J2 / 4)
    w1 = before + tau * np.maximum(t - 1.0, 0.0) / (J1 + J2 / 16)
    # The shift is a time event at t = 1 exactly: the output at t = 1 is taken after it.
    assert np.allclose(r["w1"], w1, rtol=0, atol=1e-9)
    assert np.allclose(r["w2"], r["w1"] / np.where(t >= 1.0, 4.0, 2.0), rtol=1e-12)
    assert list(r["gear"]) == [1 if k < 1.0 else 2 for k in t]


@pytest.mark.parametrize("interface,solver", RUNS, ids=RUN_IDS)
def test_wheel_rolling_without_slip(index_fmu, interface, solver):
    fmu = index_fmu("RollingWheel")
    assert states_of(fmu) == ["w"]      # the variable with a fixed start value
    r = simulate(fmu, interface, 2.0, solver=solver, output=["v", "w", "F"])
    m, J, radius, tau = 100.0, 2.0, 0.5, 50.0
    assert np.allclose(r["v"], tau * radius * r["time"] / (m * radius ** 2 + J), atol=1e-10)
    assert np.allclose(r["w"], r["v"] / radius, rtol=1e-12)
    assert np.allclose(r["F"], m * tau * radius / (m * radius ** 2 + J), rtol=1e-12)


# ---- relative angles ------------------------------------------------------------------------

@pytest.mark.parametrize("model", ["RelativeSpringDamper", "RelativeSpringDamperDefault"])
@pytest.mark.parametrize("interface,solver", RUNS, ids=RUN_IDS)
def test_spring_damper_written_with_relative_angles(index_fmu, model, interface, solver):
    """Two free inertias: the twist is a damped oscillation with the reduced inertia, the
    angular momentum stays zero - whichever states are chosen."""
    fmu = index_fmu(model)
    step = 0.001 if solver in (3, 4) else 0.01
    r = simulate(fmu, interface, 3.0, step=step, solver=solver,
                 output=["phi1", "phi2", "w1", "w2", "phi_rel"])
    J1, J2, c, d, twist0 = 1.0, 2.0, 100.0, 2.0, 0.1
    Jr = J1 * J2 / (J1 + J2)
    decay, wd = d / (2 * Jr), math.sqrt(c / Jr - (d / (2 * Jr)) ** 2)
    t = r["time"]
    twist = twist0 * np.exp(-decay * t) * (np.cos(wd * t) + decay / wd * np.sin(wd * t))
    centre = J2 * twist0 / (J1 + J2)      # of the angles, weighted by the inertias: constant
    assert np.max(np.abs(r["phi_rel"] - twist)) < 1e-5
    assert np.max(np.abs(r["phi1"] - (centre - J2 / (J1 + J2) * twist))) < 1e-5
    assert np.max(np.abs(r["phi2"] - (centre + J1 / (J1 + J2) * twist))) < 1e-5
    assert np.max(np.abs(J1 * r["w1"] + J2 * r["w2"])) < 1e-9


def test_state_select_prefer_picks_the_relative_states(index_fmu):
    assert set(states_of(index_fmu("RelativeSpringDamper"))) == {"phi1", "w1", "phi_rel", "w_rel"}
    assert set(states_of(index_fmu("RelativeSpringDamperDefault"))) == {"phi1", "w1", "phi2", "w2"}


# ---- the pendulum (index 3) -----------------------------------------------------------------

def pendulum_angle(t, phi0, omega0):
    """The exact angle of a pendulum released at rest from phi0: 2 asin(k sn(K - omega0 t, k))
    with k = sin(phi0 / 2) (Jacobi's elliptic sine by the arithmetic-geometric mean,
    Abramowitz and Stegun 16.4); and its period 4 K / omega0."""
    m = math.sin(phi0 / 2) ** 2
    a, b, c = [1.0], [math.sqrt(1 - m)], [math.sqrt(m)]
    while abs(c[-1]) > 1e-16:
        a, b, c = a + [(a[-1] + b[-1]) / 2], b + [math.sqrt(a[-1] * b[-1])], c + [(a[-1] - b[-1]) / 2]
    K = math.pi / (2 * a[-1])
    n = len(a) - 1
    phi = 2 ** n * a[n] * (K - omega0 * np.asarray(t))
    for k in range(n, 0, -1):
        phi = (phi + np.arcsin(c[k] / a[k] * np.sin(phi))) / 2
    return 2 * np.arcsin(math.sqrt(m) * np.sin(phi)), 4 * K / omega0


PENDULUM = dict(L=1.0, m=1.0, g=9.81, phi0=1.0)


@pytest.mark.parametrize("model", ["Pendulum", "PendulumInitialEquations"])
@pytest.mark.parametrize("interface,solver", RUNS, ids=RUN_IDS)
def test_pendulum_in_cartesian_coordinates(index_fmu, model, interface, solver):
    """Index 3: against the exact solution (Jacobi's elliptic functions) and the model reduced
    by hand to the angle; the length constraint and the energy hold."""
    fmu = index_fmu(model)
    assert states_of(fmu) == ["x", "vx"]
    L, m, g, phi0 = (PENDULUM[k] for k in ("L", "m", "g", "phi0"))
    step = 0.001 if solver in (3, 4) else 0.01
    r = simulate(fmu, interface, 3.0, step=step, solver=solver, output=["x", "y", "vx", "vy", "F"])
    reference = simulate(index_fmu("PendulumAngle"), interface, 3.0, step=step, solver=solver,
                         output=["x", "y", "F"])
    angle, _ = pendulum_angle(r["time"], phi0, math.sqrt(g / L))
    assert np.max(np.abs(r["x"] - L * np.sin(angle))) < 1e-5
    assert np.max(np.abs(r["y"] + L * np.cos(angle))) < 1e-5
    for name in ("x", "y", "F"):
        assert np.max(np.abs(r[name] - reference[name])) < 1e-4 * max(1, np.max(np.abs(reference[name]))), name
    assert np.max(np.abs(r["x"] ** 2 + r["y"] ** 2 - L ** 2)) < 1e-9
    assert np.max(np.abs(r["x"] * r["vx"] + r["y"] * r["vy"])) < 1e-9
    energy = m * g * r["y"] + m * (r["vx"] ** 2 + r["vy"] ** 2) / 2
    assert np.max(np.abs(energy - energy[0])) < 1e-5 * m * g * L
    assert energy[0] == pytest.approx(-m * g * L * math.cos(phi0), abs=1e-9)


# fmpy's CVode callback raises inside C on the discarded step; pytest reports it as unraisable.
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
@pytest.mark.parametrize("interface,solver", RUNS, ids=RUN_IDS)
def test_a_part_of_a_level_with_a_constant_jacobian_is_not_weighed_by_its_nominals(
        index_fmu, interface, solver):
    """The differentiated y = T (der(y) = der(T), Jacobian constant) shares a level with x2 =
    x1^2 (2 x1, which the solution decides) but no equation or candidate: only the latter is
    checked at run time.  Checked as one, the nominal values (T 300, y 1) made T as the state
    look 300 times worse conditioned than y and stopped the run at t = 0; the choice of T is
    as good at any time as when it was made.  Against the closed forms x1 (1 + x1) = 2 exp(-t),
    T = 290 + 10 exp(-t / 2)."""
    fmu = index_fmu("IndependentPartsOfALevel")
    assert states_of(fmu) == ["x1", "T"]
    r = simulate(fmu, interface, 2.0, solver=solver, output=["x1", "x2", "T", "y", "dy"])
    t = r["time"]
    x1 = (-1 + np.sqrt(1 + 8 * np.exp(-t))) / 2
    step = solver in (3, 4)     # fixed-step methods at the output step
    assert np.max(np.abs(r["x1"] - x1)) < (1e-5 if step else 1e-6)
    assert np.max(np.abs(r["x2"] - r["x1"] ** 2)) < 1e-12
    assert np.max(np.abs(r["T"] - (290 + 10 * np.exp(-t / 2)))) < (1e-4 if step else 1e-5)
    assert np.array_equal(r["y"], r["T"])
    np.testing.assert_allclose(r["dy"], (290 - r["T"]) / 2, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_pendulum_with_states_singular_at_the_bottom_stops_there(index_fmu, interface):
    """stateSelect makes y, vy the states: x = +-sqrt(L^2 - y^2) cannot pass x = 0 with a
    static choice.  The FMU stops with an error as the pendulum nears the bottom (a quarter
    period, where |y/x| exceeds 10) instead of reflecting it there."""
    fmu = index_fmu("PendulumVerticalStates")
    assert states_of(fmu) == ["y", "vy"]
    result, log = run_with_log(fmu, interface, 2.0, output=["x"])
    assert result is None
    _, period = pendulum_angle(0.0, PENDULUM["phi0"], math.sqrt(PENDULUM["g"] / PENDULUM["L"]))
    stopped = float(log.split("index reduction: at t=")[1].split()[0])
    # At |x/y| = 1/10 the angle is atan(0.1): reached about 0.1 / 3 s before the bottom.
    assert period / 4 - 0.05 < stopped < period / 4
    assert "dynamic state selection would switch here" in log
    assert "vx as a state instead of vy" in log


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_pendulum_initialisation_satisfies_the_differentiated_constraints(index_fmu, interface):
    """Initial equations on y and vy (no states after the reduction) determine the states x
    and vx through the constraint and its derivatives."""
    r = simulate(index_fmu("PendulumInitialEquations"), interface, 0.01, step=0.01,
                 output=["x", "y", "vx", "vy", "F"])
    L, m, g, phi0 = (PENDULUM[k] for k in ("L", "m", "g", "phi0"))
    assert r["x"][0] == pytest.approx(L * math.sin(phi0), abs=1e-10)
    assert r["y"][0] == pytest.approx(-L * math.cos(phi0), abs=1e-12)
    assert (r["vx"][0], r["vy"][0]) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert r["F"][0] == pytest.approx(m * g * math.cos(phi0), abs=1e-9)


# ---- a constraint through a function --------------------------------------------------------

@pytest.mark.parametrize("interface,solver", RUNS, ids=RUN_IDS)
def test_cam_constraint_through_a_function(index_fmu, interface, solver):
    """x2 = lift(x1) is differentiated through lift's derivative annotation, then by inlining
    liftDer: against the model reduced by hand, and energy is conserved."""
    step = 0.001 if solver in (3, 4) else 0.01
    r = simulate(index_fmu("Cam"), interface, 3.0, step=step, solver=solver,
                 output=["x1", "x2", "v1", "v2", "energy"])
    reference = simulate(index_fmu("CamReduced"), interface, 3.0, step=step, solver=solver,
                         output=["x1", "x2"])
    for name in ("x1", "x2"):
        assert np.max(np.abs(r[name] - reference[name])) < 1e-5, name
    x1 = r["x1"]
    assert np.max(np.abs(r["x2"] - (0.5 * x1 ** 2 + 0.2 * x1 ** 3))) < 1e-12
    assert np.max(np.abs(r["v2"] - (x1 + 0.6 * x1 ** 2) * r["v1"])) < 1e-10
    assert np.max(np.abs(r["energy"] - r["energy"][0])) < 1e-5 * abs(r["energy"][0])


def test_cam_constraint_through_the_second_output_of_a_function(index_fmu):
    """The derivative of output 2 of profile is output 2 of profileDer (Modelica 12.7.1), and
    inlining profileDer for the second derivative takes its output 2: against the model
    reduced by hand."""
    r = simulate(index_fmu("CamTwoOutputs"), "CS", 3.0, output=["x1", "x2", "v1", "v2"])
    reference = simulate(index_fmu("CamReduced"), "CS", 3.0, output=["x1", "x2"])
    for name in ("x1", "x2"):
        assert np.max(np.abs(r[name] - reference[name])) < 1e-5, name
    assert np.max(np.abs(r["v2"] - (r["x1"] + 0.6 * r["x1"] ** 2) * r["v1"])) < 1e-10


# ---- start values ---------------------------------------------------------------------------

@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_fixed_start_values_that_contradict_a_constraint_are_an_error(index_fmu, interface):
    result, log = run_with_log(index_fmu("InconsistentStart"), interface, 1.0)
    assert result is None
    assert "inconsistent start values: w2 has the fixed start value 1" in log
    assert "the states are w1" in log and "give it 0" in log


def test_dummy_states_are_calculated_in_the_model_description(index_fmu):
    variables = {v.name: v for v in read_model_description(index_fmu("Pendulum")).modelVariables}
    assert (variables["x"].initial, variables["vx"].initial) == ("calculated", "exact")
    assert (variables["y"].initial, variables["vy"].initial) == ("calculated", "calculated")
    assert variables["der(y)"].derivative is None and variables["der(y)"].unit == "m/s"
    assert variables["der(y,2)"].unit == "m/s2"
    assert variables["der(x)"].derivative is variables["x"]


# ---- warnings and errors --------------------------------------------------------------------

@pytest.mark.slow
def test_the_static_choice_and_what_it_depends_on_is_reported():
    found = translation_warnings("Pendulum")
    assert len(found) == 1
    assert "chose the states x, vx statically" in found[0] and "depends on x, y" in found[0]
    assert translation_warnings("RigidInertias") == []
    assert translation_warnings("RigidInertiasNever") == []     # never is honoured


@pytest.mark.slow
def test_state_select_always_that_cannot_be_honoured_is_reported():
    found = translation_warnings("AlwaysConflict")
    assert len(found) == 1
    assert "w2 has stateSelect = StateSelect.always but is not a state" in found[0]


@pytest.mark.slow
def test_state_select_never_on_a_state_of_an_index_1_model_is_reported(tmp_path):
    source = tmp_path / "Never.mo"
    source.write_text("model Never\n  Real x(start = 1, fixed = true, stateSelect = "
                      "StateSelect.never);\nequation\n  der(x) = -x;\nend Never;\n")
    found = warnings_of(str(source), "Never")
    assert len(found) == 1
    assert "x has stateSelect = StateSelect.never but is a state" in found[0]


@pytest.mark.slow
def test_undifferentiable_function_names_the_equation_and_the_function():
    message = export_error("UndifferentiableConstraint")
    assert "IndexReductionTests.mo:" in message and "x2 = loopedLift(x1)" in message
    assert "the function loopedLift cannot be differentiated" in message
    assert "derivative annotation" in message


def test_constraint_on_an_input_names_the_input():
    message = export_error("InputConstraint")
    assert "must differentiate the equation x = u" in message
    assert "the input u, whose derivative is not known" in message


@pytest.mark.slow
def test_singular_model_that_index_reduction_cannot_fix_names_both_parts():
    message = export_error("OverAndUnderDetermined")
    assert "structurally singular, and index reduction cannot make it regular" in message
    assert "y = 1" in message and "y = 2 * x" in message
    assert "Unknowns no equation is left to determine: z" in message


# ---- standards ------------------------------------------------------------------------------

REDUCED = ["RigidInertias", "RigidInertiasAngles", "GearedInertias", "GearTrain", "VariableRatio",
           "ShiftedGear", "RollingWheel", "RelativeSpringDamper", "Pendulum", "PendulumInitialEquations", "Cam",
           "CamTwoOutputs"]


@pytest.mark.parametrize("model", REDUCED)
def test_reduced_models_are_standard_fmus(index_fmu, model, tmp_path):
    fmu = index_fmu(model)
    assert validate_fmu(fmu) == []
    assert compile_sources_strictly(fmu, tmp_path) == ""


@pytest.mark.parametrize("model", REDUCED)
def test_outputs_and_derivatives_of_reduced_models_list_their_dependencies(index_fmu, model):
    assert check_continuous_unknowns(index_fmu(model)) == []


# The others have fixed start values on variables that are no longer states: perturbing the
# start value of a state alone contradicts them (an error, tested above).
@pytest.mark.parametrize("model", ["RollingWheel", "PendulumInitialEquations", "Cam"])
def test_initial_unknowns_of_reduced_models_list_their_dependencies(index_fmu, model):
    assert check_initial_unknowns(index_fmu(model)) == []


# ---- tearing divides by no variable ---------------------------------------------------------

@pytest.mark.parametrize("interface", ["CS", "ME"])
def test_pendulum_started_at_the_bottom(index_fmu, interface):
    """At x = 0 the rod force F is not x's coefficient's quotient: tearing that solved
    m der(vx) = -F x / L for F would divide by zero at the start."""
    start = {"phi0": 0.0, "vx": 2.0}
    r = simulate(index_fmu("Pendulum"), interface, 2.0, start_values=start,
                 output=["x", "y", "F", "energy"])
    reference = simulate(index_fmu("PendulumAngle"), interface, 2.0,
                         start_values={"phi0": 0.0, "w": 2.0}, output=["x", "y", "F"])
    assert r["x"][0] == 0.0 and r["F"][0] == pytest.approx(9.81 + 4.0, abs=1e-9)
    for name in ("x", "y", "F"):
        assert np.max(np.abs(r[name] - reference[name])) < 1e-5 * max(1, np.max(np.abs(reference[name]))), name
    assert np.max(np.abs(r["energy"] - r["energy"][0])) < 1e-6 * 9.81


@pytest.mark.parametrize("interface", ["CS", "ME"])
def test_cam_started_where_its_slope_is_zero(index_fmu, interface):
    """lift'(0) = 0: the contact force is not solved by dividing by the slope."""
    start = {"x1": 0.0, "v1": 1.0}
    r = simulate(index_fmu("Cam"), interface, 2.0, start_values=start, output=["x1", "x2"])
    reference = simulate(index_fmu("CamReduced"), interface, 2.0, start_values=start,
                         output=["x1", "x2"])
    for name in ("x1", "x2"):
        assert np.max(np.abs(r[name] - reference[name])) < 1e-5, name
