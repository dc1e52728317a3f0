"""Torn blocks linear in their tearing variables are solved directly (one LU solve with the
exporter's symbolic Jacobian), everything else by Newton's method: the exporter's proof of
linearity, the closed-form results, and the error at a singular matrix."""
import re
import zipfile

import numpy as np
import pytest
from conftest import TEST_MODELS, project_fmu, simulate_logged

from fmus import ir
from fmus.analysis.linear_blocks import derivative_of, jacobian
from fmus.analysis.solve import Assignment, NonlinearBlock
from fmus.build import translate

X, V, P, Q = ir.Ref("x"), ir.Ref("v"), ir.Ref("p"), ir.Ref("q")
TIME = ir.Ref("time")


def op(name, *args):
    return ir.Op(name, args)


def block(inner_value, residual):
    """A block torn on x, with one inner variable v = inner_value, and one residual."""
    equation = lambda e: ir.Equation(e, None, ir.format_expr(e))  # noqa: E731
    return NonlinearBlock(["x"], [Assignment("v", inner_value, equation(op("-", V, inner_value)))],
                          [equation(residual)])


def test_an_affine_block_has_the_jacobian_of_its_closed_form():
    # v = 2 x + p; r = p v - x / q + (if time > 1 then x else 3 x): dr/dx = 2 p - 1/q + 1 or 3
    kinked_in_time = ir.If(((ir.Relation(">", TIME, ir.Const(1.0), event=0), X),),
                           op("*", ir.Const(3.0), X))
    b = block(op("+", op("*", ir.Const(2.0), X), P),
              op("+", op("-", op("*", P, V), op("/", X, Q)), kinked_in_time))
    linear = jacobian(b, {})
    assert linear is not None
    ((target, k, dv),) = linear.derivatives
    assert (target, k) == ("v", 0) and ir.evaluate(dv, {}) == 2.0
    (row,) = linear.rows
    for time, last in ((0.5, 3.0), (2.0, 1.0)):
        values = {"p": 1.5, "q": 4.0, "time": time, derivative_of("v", 0): 2.0}
        assert ir.evaluate(row[0], values) == pytest.approx(2 * 1.5 - 1 / 4.0 + last, rel=1e-15)


@pytest.mark.parametrize("residual", [
    op("*", X, X),                                       # a product of two of them
    op("*", X, V),
    op("/", P, X),                                       # a division by one
    op("^", X, ir.Const(2.0)),
    ir.Call("abs", (X,)),                                # piecewise linear
    ir.Call("min", (X, P)),
    ir.Call("max", (V, P)),
    ir.Call("floor", (X,)),                              # piecewise constant: derivative 0
    ir.Call("sign", (V,)),
    ir.Call("exp", (X,)),
    ir.FunctionCall("f", (X,)),                          # a function of them
    ir.If(((ir.Relation(">", X, ir.Const(0.0), event=0), ir.Const(1.0)),), ir.Const(2.0)),
    ir.If(((ir.Relation(">", V, P), X),), op("neg", X)),  # a condition on them
], ids=ir.format_expr)
def test_non_linear_or_piecewise_residuals_are_not_linear(residual):
    assert jacobian(block(op("+", X, P), op("-", residual, P)), {}) is None
    # the same construct in the inner assignment
    assert jacobian(block(residual, op("-", V, P)), {}) is None


def test_a_function_of_known_variables_only_is_a_coefficient():
    b = block(op("*", ir.FunctionCall("f", (P,)), X), op("-", V, ir.Call("abs", (Q,))))
    linear = jacobian(b, {})
    assert linear is not None and linear.derivatives[0][2] == ir.FunctionCall("f", (P,))


@pytest.mark.parametrize("model,solver", [
    ("LinearLoop", "solve_linear"), ("LinearSingular", "solve_linear"), ("LinearPair", "solve_linear"),
    ("NonlinearLoop", "solve_nonlinear"), ("KinkedLoop", "solve_nonlinear"),
    ("Faults", "solve_nonlinear")])
def test_the_exporter_chooses_the_solver_by_linearity(model, solver):
    model_c = translate(TEST_MODELS, f"ExporterTests.{model}").model_c
    assert f"{solver}(m," in model_c
    other = {"solve_linear": "solve_nonlinear", "solve_nonlinear": "solve_linear"}[solver]
    assert f"{other}(m," not in model_c


@pytest.mark.parametrize("stem", ["Vehicle", "VehicleAT", "VehicleCVT"])
def test_the_vehicles_load_transfer_loop_is_solved_directly(stem):
    """Body acceleration and load transfer: a third of the Vehicle's work under Newton."""
    with zipfile.ZipFile(project_fmu(stem)) as fmu:
        model_c = fmu.read("sources/model.c").decode()
    assert model_c.count("solve_linear(m,") == 1 and "solve_nonlinear(m," not in model_c
    assert "linear block 1: residuals affine in chassis.body.a" in model_c


def simulate(fmu, interface, **kwargs):
    return simulate_logged(fmu, fmi_type=interface, stop_time=2.0, output_interval=0.01,
                           relative_tolerance=1e-8, **kwargs)


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_linear_block_matches_its_closed_form(test_fmu, interface):
    result, log = simulate(test_fmu("LinearSingular"), interface, output=["x", "y", "k"])
    assert result is not None, log
    t = result["time"]
    # one LU solve: exact to rounding, not to a Newton tolerance
    assert np.max(np.abs(result["x"] - 1 / (1 + t))) < 4e-16
    assert np.array_equal(result["x"], result["y"])


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_linear_block_of_two_tearing_variables_matches_its_closed_form(test_fmu, interface):
    model_c = translate(TEST_MODELS, "ExporterTests.LinearPair").model_c
    assert re.search(r'solve_linear\(m, \d+, "[^"]*", 2, ', model_c)   # two tearing variables
    result, log = simulate(test_fmu("LinearPair"), interface, output=["x", "y", "w"])
    assert result is not None, log
    t = result["time"]
    assert np.max(np.abs(result["x"] - (1 + t))) < 1e-14
    assert np.max(np.abs(result["y"] - (2 - t))) < 1e-14
    assert np.max(np.abs(result["w"] - 3)) < 1e-14


# The work counters every fmi2DoStep logs (fmus/runtime/cosimulation.c), the linear blocks' part.
LINEAR_WORK = re.compile(r"linear blocks: (\d+) solves, (\d+) factorizations")


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_a_matrix_that_changes_only_at_events_is_factored_once_per_value(test_fmu, interface):
    """The loop's matrix takes three values, one between each pair of time events: x = 1/k
    to rounding whichever factors the solve uses, and the integral s through the switches; in
    Co-Simulation the counters show one LU factorisation per value of the matrix where there
    are hundreds of solves (it was one per solve)."""
    result, log = simulate(test_fmu("LinearSwitched"), interface, output=["x", "y", "k", "s"],
                           debug_logging=True)
    assert result is not None, log
    t, k = result["time"], result["k"]
    assert set(np.unique(k)) == {2.0, 4.0, 8.0}
    assert np.max(np.abs(result["x"] - 1 / k)) < 4e-16
    assert np.array_equal(result["x"], result["y"])
    expected = np.minimum(t, 0.3) / 2 + np.clip(t - 0.3, 0, 0.4) / 4 + np.clip(t - 0.7, 0, None) / 8
    assert np.max(np.abs(result["s"] - expected)) < 1e-9
    if interface == "CoSimulation":
        solves, factorizations = (int(n) for n in LINEAR_WORK.findall(log)[-1])
        assert solves > 200 and factorizations == 3, (solves, factorizations)


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_a_matrix_that_changes_at_every_solve_is_factored_at_every_solve(test_fmu, interface):
    """LinearPair's matrix moves with the time: a factorisation per solve but where the model
    is evaluated again at the same time (402 solves, 401 factorisations over 2 s), and the
    closed form (x = 1 + t, y = 2 - t) held as with a fresh factorisation each time."""
    result, log = simulate(test_fmu("LinearPair"), interface, output=["x", "y"], debug_logging=True)
    assert result is not None, log
    t = result["time"]
    assert np.max(np.abs(result["x"] - (1 + t))) < 1e-14
    assert np.max(np.abs(result["y"] - (2 - t))) < 1e-14
    if interface == "CoSimulation":
        solves, factorizations = (int(n) for n in LINEAR_WORK.findall(log)[-1])
        assert solves > 200 and factorizations >= 0.99 * solves, (solves, factorizations)


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_singular_linear_block_is_an_error_naming_unknowns_and_time(test_fmu, interface):
    result, log = simulate(test_fmu("LinearSingular"), interface, start_values={"T": 0.5})
    assert result is None
    assert re.search(r"(?<!non)linear block 1 \(", log) and "ExporterTests.mo:" in log
    assert "failed at t = 0.5: singular" in log
    assert "unknowns: x = " in log or "unknowns: y = " in log
    assert "nan" not in log.lower()


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_piecewise_linear_loop_stays_on_newton_and_is_solved(test_fmu, interface):
    result, log = simulate(test_fmu("KinkedLoop"), interface, output=["x", "y"])
    assert result is not None, log
    t = result["time"]
    assert np.max(np.abs(result["x"] - (1 + t / 2))) < 1e-12
    assert np.max(np.abs(result["y"] - (1 + t / 2))) < 1e-12
