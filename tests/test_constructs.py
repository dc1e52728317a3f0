"""The exporter on the Modelica constructs of the corpus in tests/models/ (one package per
construct family: enumerations, arrays, for-equations, initial equations of discrete
variables, algorithm sections, functions with several outputs, String and structural
parameters, tearing, attributes and annotations).  Each model is checked in Co-Simulation and
in Model Exchange against a closed form or an independent solution, and passes fmpy's
validation and a strict compile of the sources it ships.  The tests that run a model run it in
FMI 3.0 too (interfaces CS3 and ME3: the FMI 3.0 twin of the FMU, in fmpy's FMI 3.0
interface)."""
import math
import os
import warnings
import zipfile

import numpy as np
import pytest
from conftest import MODELS, fmi3_twin
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu
from test_standards import compile_sources_strictly

INTERFACES = ["CS", "ME", "CS3", "ME3"]
# Integrated states against their closed forms: the adaptive integrators run at a relative
# (= absolute) tolerance of 1e-8, whose global error over a few seconds is ~1e-6.
STATE_ERROR = 1e-5


def in_interface(fmu, interface):
    """(the FMU, fmpy's fmi_type) for an interface: CS, ME, and CS3, ME3 for the FMI 3.0 twin."""
    return (fmi3_twin(fmu) if interface.endswith("3") else fmu,
            "CoSimulation" if interface.startswith("CS") else "ModelExchange")


def simulate(fmu, interface, stop, *, step=0.01, **kwargs):
    """fmpy's simulate_fmu in CS (our Rosenbrock 2(3)) or ME (CVode), relative tolerance 1e-8;
    in ME the left limits at events (repeated times) are dropped."""
    fmu, fmi_type = in_interface(fmu, interface)
    r = simulate_fmu(fmu, fmi_type=fmi_type,
                     stop_time=stop, output_interval=step, relative_tolerance=1e-8, **kwargs)
    return r[np.append(np.diff(r["time"]) > 0, True)]


def piecewise(t, times, functions):
    """functions[k](t) on [times[k-1], times[k]) (times[-1] = inf)."""
    index = np.searchsorted(np.asarray(times), t, side="right")
    return np.array([functions[i](x) for i, x in zip(index, t)])


def away(t, times, distance=1e-6):
    """The output points farther than distance from the event times (where a result taken
    exactly at the event may hold either side's value)."""
    return np.min(np.abs(np.asarray(t)[:, None] - np.asarray(times)[None, :]), axis=1) > distance


# ---- enumerations --------------------------------------------------------------------------

def test_enumeration_types_in_the_model_description(corpus_fmu):
    fmu = corpus_fmu("EnumerationTests.ModeSwitch")
    with zipfile.ZipFile(fmu) as z:
        xml = z.read("modelDescription.xml").decode()
    assert '<SimpleType name="EnumerationTests.Mode" description="Operating mode of a heater">' in xml
    assert '<Item name="off" value="1" description="Switched off"/>' in xml
    assert '<Item name="high" value="3" description="Full power"/>' in xml
    variables = {v.name: v for v in read_model_description(fmu).modelVariables}
    assert variables["mode"].type == "Enumeration"
    assert variables["mode"].declaredType.name == "EnumerationTests.Mode"
    assert variables["initialMode"].type == "Enumeration" and variables["initialMode"].start == "2"


@pytest.mark.parametrize("interface", INTERFACES)
def test_enumeration_switched_by_when_clauses(corpus_fmu, interface):
    """50 W from the start until E = 30 J (0.6 s), 100 W until E = 100 J (1.3 s), then off."""
    r = simulate(corpus_fmu("EnumerationTests.ModeSwitch"), interface, 2.0,
                 output=["E", "P", "mode", "k", "k0"])
    t = r["time"]
    exact = piecewise(t, [0.6, 1.3], [lambda s: 50 * s, lambda s: 30 + 100 * (s - 0.6),
                                      lambda s: 100.0])
    off = away(t, [0.6, 1.3])
    assert np.max(np.abs(r["E"] - exact)[off]) < 1e-6 * 100   # E in J, up to 100
    mode = piecewise(t, [0.6, 1.3], [lambda s: 2, lambda s: 3, lambda s: 1])
    assert np.array_equal(r["mode"][off], mode[off])
    assert np.array_equal(r["k"], r["mode"]) and np.all(r["k0"] == 2)
    assert np.array_equal(r["P"][off], np.array([0, 50, 100])[mode[off] - 1])


@pytest.mark.parametrize("interface", INTERFACES)
@pytest.mark.parametrize("a,b", [(2, 3), (3, 3), (3, 1), (1, 2)])
def test_enumeration_comparisons(corpus_fmu, interface, a, b):
    r = simulate(corpus_fmu("EnumerationTests.Comparisons"), interface, 0.1,
                 start_values={"a": a, "b": b},
                 output=["lt", "le", "gt", "ge", "eq", "ne", "count"])[-1]
    assert (r["lt"], r["le"], r["gt"], r["ge"], r["eq"], r["ne"]) == (
        a < b, a <= b, a > b, a >= b, a == b, a != b)
    assert r["count"] == (3 > a) + (2 > a)


@pytest.mark.parametrize("interface", INTERFACES)
def test_array_indexed_by_an_enumeration(corpus_fmu, interface):
    r = simulate(corpus_fmu("EnumerationTests.IndexedByMode"), interface, 1.0, output=["x", "r"])
    t = r["time"]
    exact = piecewise(t, [0.25, 0.5], [lambda s: 0.0, lambda s: s - 0.25,
                                       lambda s: 0.25 + 3 * (s - 0.5)])
    assert np.max(np.abs(r["x"] - exact)) < STATE_ERROR


@pytest.mark.parametrize("interface", INTERFACES)
@pytest.mark.parametrize("mode,rate", [(3, 2.0), (2, 1.0), (1, 0.0)])
def test_enumeration_parameter_is_tunable(corpus_fmu, interface, mode, rate):
    r = simulate(corpus_fmu("EnumerationTests.ParameterSelects"), interface, 1.0,
                 start_values={"mode": mode}, output=["x", "selected"])
    assert np.max(np.abs(r["x"] - np.exp(-rate * r["time"]))) < STATE_ERROR
    assert np.all(r["selected"] == mode)


@pytest.mark.parametrize("interface", INTERFACES)
def test_pre_and_integer_of_an_enumeration_in_when_clauses(corpus_fmu, interface):
    r = simulate(corpus_fmu("EnumerationTests.PreviousMode"), interface, 1.0, step=0.05,
                 output=["mode", "previous"])
    r = r[away(r["time"], [0.3, 0.6])]
    t = r["time"]
    assert np.array_equal(r["mode"], piecewise(t, [0.3, 0.6], [lambda s: 1, lambda s: 2, lambda s: 3]))
    assert np.array_equal(r["previous"], piecewise(t, [0.3, 0.6], [lambda s: 0, lambda s: 1, lambda s: 2]))


@pytest.mark.parametrize("interface", INTERFACES)
def test_enumeration_input_and_output(corpus_fmu, interface):
    fmu = corpus_fmu("EnumerationTests.Selector")
    ports = {v.name: v for v in read_model_description(fmu).modelVariables}
    assert (ports["request"].causality, ports["request"].type, ports["request"].start) == (
        "input", "Enumeration", "1")
    assert (ports["granted"].causality, ports["granted"].type) == ("output", "Enumeration")
    request = np.array([(0.0, 3), (0.5, 3), (0.5, 1), (1.0, 1)],
                       dtype=[("time", float), ("request", np.int32)])
    r = simulate(fmu, interface, 1.0, step=0.25, input=request, output=["P", "granted"])
    r = r[away(r["time"], [0.5])]
    late = r["time"] > 0.5
    assert np.array_equal(r["P"], np.where(late, 0.0, 100.0))
    assert np.array_equal(r["granted"], np.where(late, 1, 2))


# ---- arrays ------------------------------------------------------------------------------

def expm_times(A, x0, t):
    """expm(A t) x0 for each t, by the eigendecomposition of A (diagonalisable A)."""
    values, vectors = np.linalg.eig(np.asarray(A, dtype=float))
    coefficients = np.linalg.solve(vectors, np.asarray(x0, dtype=float))
    return np.real(np.array([vectors @ (np.exp(values * s) * coefficients) for s in t]))


def names(base, *shape):
    return [f"{base}[{','.join(map(str, index))}]" for index in np.ndindex(*shape)
            for index in [tuple(i + 1 for i in index)]]


@pytest.mark.parametrize("interface", INTERFACES)
def test_matrix_vector_state_equation(corpus_fmu, interface):
    A = np.array([[-1, 2, 0], [-2, -1, 0.5], [0, -0.5, -3]])
    r = simulate(corpus_fmu("ArrayTests.LinearSystem"), interface, 2.0, output=names("x", 3) + ["y"])
    exact = expm_times(A, [1, 0, 2], r["time"])
    ours = np.column_stack([r[n] for n in names("x", 3)])
    assert np.max(np.abs(ours - exact)) < STATE_ERROR
    assert np.max(np.abs(r["y"] - exact @ A[0])) < 3 * STATE_ERROR


@pytest.mark.parametrize("interface", INTERFACES)
def test_matrix_products_and_transpose(corpus_fmu, interface):
    A = np.array([[1, 2, 3], [4, 5, 6.0]])
    v = np.array([1, -1, 2.0])
    r = simulate(corpus_fmu("ArrayTests.MatrixProducts"), interface, 1.0, step=0.25,
                 output=names("C", 2, 2) + names("Av", 2) + names("vB", 2) + ["dot"]
                 + names("P", 2, 2))
    t = r["time"]
    for name, value in [("C", A @ A.T), ("Av", A @ v), ("vB", v @ A.T), ("dot", v @ v),
                        ("P", (A @ A.T) @ (A @ A.T))]:
        value = np.atleast_1d(value)
        for n, x in zip(names(name, *value.shape) if value.size > 1 else [name], value.ravel()):
            assert np.allclose(r[n], x * t, rtol=1e-14, atol=0), n


@pytest.mark.parametrize("interface", INTERFACES)
def test_array_constructors(corpus_fmu, interface):
    r = simulate(corpus_fmu("ArrayTests.Constructors"), interface, 1.0, step=0.25,
                 output=names("f", 2, 3) + names("z", 3) + names("I", 3, 3) + names("c", 5)
                 + names("D", 2, 2) + names("q", 3) + ["s"])
    t = r["time"]
    expected = {**{n: t for n in names("f", 2, 3) + names("z", 3)},
                **{f"I[{i},{j}]": t * (i == j) for i in range(1, 4) for j in range(1, 4)},
                **{f"c[{k}]": k * t for k in range(1, 6)},
                "D[1,1]": t, "D[1,2]": 0 * t, "D[2,1]": 0 * t, "D[2,2]": 2 * t,
                **{f"q[{k}]": k * t for k in range(1, 4)}, "s": 7.0 * t}
    for name, value in expected.items():
        assert np.allclose(r[name], value, rtol=1e-15, atol=0), name


@pytest.mark.parametrize("interface", INTERFACES)
def test_reductions_of_array_expressions(corpus_fmu, interface):
    r = simulate(corpus_fmu("ArrayTests.Reductions"), interface, 2.0,
                 output=["total", "prod", "smallest", "largest", "weighted"])
    x = np.exp(-np.outer(r["time"], [1, 2, 3]))
    for name, exact in [("total", x.sum(1)), ("prod", x.prod(1)), ("smallest", x.min(1)),
                        ("largest", (2 * x - 1).max(1)), ("weighted", x @ [1, 2, 3])]:
        assert np.max(np.abs(r[name] - exact)) < STATE_ERROR, name


@pytest.mark.parametrize("interface", INTERFACES)
def test_heat_rod_written_with_slices(corpus_fmu, interface):
    n, D = 6, 2.0
    M = np.zeros((n, n))
    for i in range(1, n - 1):
        M[i, i - 1:i + 2] = D * np.array([1, -2, 1])
    r = simulate(corpus_fmu("ArrayTests.HeatRod"), interface, 1.0, output=names("T", n))
    exact = expm_times(M, [0, 3, 5, 4, 1, 0], r["time"])
    ours = np.column_stack([r[k] for k in names("T", n)])
    assert np.max(np.abs(ours - exact)) < STATE_ERROR


@pytest.mark.parametrize("interface", INTERFACES)
def test_zero_size_arrays_with_bindings(corpus_fmu, interface):
    fmu = corpus_fmu("ArrayTests.ZeroSize")
    r = simulate(fmu, interface, 1.0, step=0.1, output=["y"])
    assert np.allclose(r["y"], r["time"], rtol=1e-15, atol=0)
    assert not [v for v in read_model_description(fmu).modelVariables if v.name.startswith(("x[", "p["))]


@pytest.mark.parametrize("interface", INTERFACES)
def test_elementwise_operators_and_vectorized_calls(corpus_fmu, interface):
    a = np.array([1, 2, 4.0])
    r = simulate(corpus_fmu("ArrayTests.Elementwise"), interface, 1.0, step=0.25,
                 output=names("m", 3) + names("d", 3) + names("p", 3) + names("s", 3) + names("e", 3))
    t = r["time"]
    for k, ak in enumerate(a, start=1):
        assert np.allclose(r[f"m[{k}]"], ak * ak * t, rtol=1e-15, atol=0)
        assert np.allclose(r[f"d[{k}]"], t, rtol=1e-15, atol=0)
        assert np.allclose(r[f"p[{k}]"], ak ** 2 * t, rtol=1e-15, atol=0)
        assert np.allclose(r[f"s[{k}]"], 2 * ak - ak * t, rtol=1e-15, atol=1e-15)
        assert np.allclose(r[f"e[{k}]"], np.exp(-ak * t), rtol=1e-15, atol=0)


@pytest.mark.parametrize("interface", INTERFACES)
def test_cross_product_circular_motion(corpus_fmu, interface):
    r = simulate(corpus_fmu("ArrayTests.Rotation"), interface, 3.0, output=names("r", 3))
    t = r["time"]
    assert np.max(np.abs(r["r[1]"] - np.cos(2 * t))) < STATE_ERROR
    assert np.max(np.abs(r["r[2]"] - np.sin(2 * t))) < STATE_ERROR
    assert np.max(np.abs(r["r[3]"] - 0.5)) < 1e-12


@pytest.mark.parametrize("interface", INTERFACES)
def test_slices_with_steps_index_vectors_and_end(corpus_fmu, interface):
    r = simulate(corpus_fmu("ArrayTests.SliceSubscripts"), interface, 1.0, step=0.25,
                 output=names("odd", 3) + names("picked", 2) + ["last"] + names("tail", 2))
    t = r["time"]
    for name, value in [("odd[1]", 1), ("odd[2]", 3), ("odd[3]", 5), ("picked[1]", 2),
                        ("picked[2]", 6), ("last", 6), ("tail[1]", 5), ("tail[2]", 6)]:
        assert np.allclose(r[name], value * t, rtol=1e-15, atol=0), name


@pytest.mark.parametrize("interface", INTERFACES)
@pytest.mark.parametrize("row", [1, 2, 3])
def test_row_of_a_table_chosen_at_run_time(corpus_fmu, interface, row):
    r = simulate(corpus_fmu("ArrayTests.RowOfTable"), interface, 1.0, step=0.1,
                 start_values={"row": row}, output=["x", "coefficients[2]"])
    assert np.allclose(r["x"], row * r["time"], rtol=1e-9, atol=1e-12)
    assert np.all(r["coefficients[2]"] == 10 * row)


@pytest.mark.parametrize("interface", INTERFACES)
def test_block_matrix_is_concatenated(corpus_fmu, interface):
    """[P, Q; R, S] is cat(1, cat(2, P, Q), cat(2, R, S)) (MLS 10.4.2), a stable 4x4 system;
    laid out as the nested array {{P, Q}, {R, S}} it has eigenvalues 0.70 and 0.1."""
    P, Q = np.array([[-1, 2], [-2, -1]]), np.array([[0.5, 0], [0, 0.25]])
    R, S = np.array([[0, 0], [0.1, 0]]), np.array([[-3, 1], [0, -2]])
    r = simulate(corpus_fmu("ArrayTests.BlockMatrix"), interface, 2.0, output=names("x", 4))
    exact = expm_times(np.block([[P, Q], [R, S]]), [1, 0, 2, -1], r["time"])
    ours = np.column_stack([r[n] for n in names("x", 4)])
    assert np.max(np.abs(ours - exact)) < STATE_ERROR


@pytest.mark.parametrize("interface", INTERFACES)
def test_matrix_constructor_with_scalar_vector_and_matrix_blocks(corpus_fmu, interface):
    """A vector block is a column, a scalar a 1x1 matrix (promote(A, 2), MLS 10.4.2); [a, b, c]
    is a 1x3 and [a; b; c] a 3x1 matrix, also as a function's argument."""
    r = simulate(corpus_fmu("ArrayTests.MatrixBlocks"), interface, 1.0, step=0.25,
                 output=names("m", 3, 3) + names("col", 3, 1) + names("row", 1, 3)
                 + names("one", 1, 1) + names("wide", 2, 4) + ["d", "rowShape", "colShape"])
    t = r["time"]
    expected = {**{n: x * t for n, x in zip(names("m", 3, 3), [9, 10, 11, 1, 3, 4, 2, 5, 6])},
                **{n: x * t for n, x in zip(names("col", 3, 1), [1, 2, 7])},
                **{n: x * t for n, x in zip(names("row", 1, 3), [1, 2, 3])}, "one[1,1]": t,
                **{n: x for n, x in zip(names("wide", 2, 4), [3, 4, t, t, 5, 6, 2 * t, 2 * t])},
                "d": -4 * t}
    for name, value in expected.items():
        assert np.allclose(r[name], value, rtol=1e-15, atol=0), name
    assert np.all(r["rowShape"] == 13) and np.all(r["colShape"] == 31)

# ---- for-equations -----------------------------------------------------------------------

@pytest.mark.parametrize("interface", INTERFACES)
def test_for_equation_of_derivatives_keeps_every_iteration(corpus_fmu, interface):
    """The pattern rumoca 0.10.2 flattens into der(x[i]) = 0.0 after the second iteration."""
    r = simulate(corpus_fmu("ForLoopTests.DecayChain"), interface, 1.0, output=names("x", 5))
    for i in range(1, 6):
        assert np.max(np.abs(r[f"x[{i}]"] - np.exp(-i * r["time"]))) < STATE_ERROR, i


@pytest.mark.parametrize("interface", INTERFACES)
def test_for_equation_from_the_second_index(corpus_fmu, interface):
    r = simulate(corpus_fmu("ForLoopTests.Cascade"), interface, 3.0, output=names("x", 5))
    t = r["time"]
    for i in range(1, 6):
        exact = t ** (i - 1) * np.exp(-t) / math.factorial(i - 1)
        assert np.max(np.abs(r[f"x[{i}]"] - exact)) < STATE_ERROR, i


@pytest.mark.parametrize("interface", INTERFACES)
def test_for_equations_over_ranges_with_a_step(corpus_fmu, interface):
    r = simulate(corpus_fmu("ForLoopTests.SteppedRange"), interface, 1.0, output=names("x", 6))
    t = r["time"]
    for i in range(1, 7):
        exact = np.exp(-i * t) if i % 2 else 1 + 0.5 * i * t
        assert np.max(np.abs(r[f"x[{i}]"] - exact)) < STATE_ERROR, i


@pytest.mark.parametrize("interface", INTERFACES)
def test_for_statements_count_down_by_a_negative_step(corpus_fmu, interface):
    """A for-statement's range with a negative step, given as -1 (rumoca's negation of the
    literal 1) or by an input of the function at run time: the loop counted up only to its
    bound and so did not run (firstTrueIndex counted down gave 0 throughout, with no
    message)."""
    r = simulate(corpus_fmu("ForLoopTests.CountedDown"), interface, 1.0,
                 output=["first", "down", "up", "byParameter", "x"])
    t = r["time"]
    away = np.min(np.abs(t[:, None] - np.array([0.2, 0.5])[None, :]), axis=1) > 1e-9
    np.testing.assert_array_equal(r["first"][away], np.select([t < 0.2, t < 0.5], [0, 2], 1)[away])
    assert np.all(r["down"] == 9) and np.all(r["up"] == 12) and np.all(r["byParameter"] == 6)
    assert np.max(np.abs(r["x"] - np.clip(2 * (t - 0.2), 0, 0.6) - np.clip(t - 0.5, 0, None))) \
        < STATE_ERROR


def test_a_range_of_step_0_fails_the_call_naming_it(corpus_fmu):
    """A step known only at run time that is 0 would loop for ever: the call fails, naming
    the function and the loop variable."""
    from fmpy import simulate_fmu
    log = []
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        simulate_fmu(corpus_fmu("ForLoopTests.CountedDown"), stop_time=1.0, start_values={"s": 0},
                     logger=lambda *args: log.append(args[-1].decode()))
    assert any("function rangeSum: the range of i has the step 0 at t = 0" in m
               for m in log), log


@pytest.mark.parametrize("interface", INTERFACES)
def test_nested_for_equations(corpus_fmu, interface):
    r = simulate(corpus_fmu("ForLoopTests.NestedLoops"), interface, 1.0, output=names("x", 3, 2))
    for i in range(1, 4):
        for j in range(1, 3):
            exact = np.exp(-(i + j) * r["time"])
            assert np.max(np.abs(r[f"x[{i},{j}]"] - exact)) < STATE_ERROR, (i, j)


@pytest.mark.parametrize("interface", INTERFACES)
def test_for_equation_with_two_equations_per_iteration(corpus_fmu, interface):
    r = simulate(corpus_fmu("ForLoopTests.LoopWithAlgebraic"), interface, 1.0,
                 output=names("x", 4) + names("y", 4))
    for i in range(1, 5):
        exact = np.exp(-i * r["time"])
        assert np.max(np.abs(r[f"x[{i}]"] - exact)) < STATE_ERROR, i
        assert np.max(np.abs(r[f"y[{i}]"] + i * exact)) < i * STATE_ERROR, i


@pytest.mark.parametrize("interface", INTERFACES)
def test_subscript_out_of_range_in_a_branch_not_taken(corpus_fmu, interface):
    """`if i == n then 0 else T[i + 1]`: T[n + 1] is in the branch that iteration n does not
    take (MLS 3.6.5), so it is no error; the chain T[n - k] = exp(-t) sum_j<=k t^j/j!."""
    r = simulate(corpus_fmu("ForLoopTests.NeighbourChain"), interface, 3.0, output=names("T", 3))
    t = r["time"]
    for i in range(1, 4):
        exact = np.exp(-t) * sum(t ** j / math.factorial(j) for j in range(4 - i))
        assert np.max(np.abs(r[f"T[{i}]"] - exact)) < STATE_ERROR, i


@pytest.mark.slow
def test_rumocas_expansion_of_the_loop_is_wrong_and_replaced():
    """The check is needed: rumoca's own flat equations of DecayChain are wrong (der(x[3]) =
    0.0); the exporter's equations are the loop body's."""
    import rumoca
    from conftest import MODELS

    from fmus import ir
    from fmus.frontend import flatten
    path = f"{MODELS}/ForLoopTests.mo"
    flat = rumoca.Session().load(path, model="ForLoopTests.DecayChain").to_dict("flat")
    third = flat["equations"][2]["residual"]["Binary"]["rhs"]
    assert third == {"Literal": {"value": {"Real": 0.0}, "span": third["Literal"]["span"]}}
    model = flatten.load(path, "ForLoopTests.DecayChain")
    assert [e.text for e in model.equations] == [f"der(x[{i}]) = -({i} * x[{i}])" for i in range(1, 6)]
    assert all(isinstance(e.residual, ir.Op) for e in model.equations)


# ---- initial equations of discrete variables ---------------------------------------------

@pytest.mark.parametrize("interface", INTERFACES)
def test_initial_equations_set_discrete_variables(corpus_fmu, interface):
    """heat = true and count = 5 at the start (their defaults are false and 0): heating from
    20 to 21 (t = 1), cooling to 19 (t = 3), heating to 21 (t = 5)."""
    r = simulate(corpus_fmu("InitialDiscreteTests.Thermostat"), interface, 6.0, step=0.25,
                 output=["T", "heat", "count"])
    r = r[away(r["time"], [1, 3, 5])]
    t = r["time"]
    T = piecewise(t, [1, 3, 5], [lambda s: 20 + s, lambda s: 22 - s, lambda s: s + 16,
                                 lambda s: 26 - s])
    assert np.max(np.abs(r["T"] - T)) < 1e-6
    assert np.array_equal(r["heat"], piecewise(t, [1, 3, 5], [lambda s: 1, lambda s: 0,
                                                              lambda s: 1, lambda s: 0]))
    assert np.array_equal(r["count"], piecewise(t, [1, 3, 5], [lambda s: 5, lambda s: 6,
                                                               lambda s: 7, lambda s: 8]))


@pytest.mark.parametrize("interface", INTERFACES)
@pytest.mark.parametrize("n0", [3, -2])
def test_initial_equation_on_pre_of_a_discrete_variable(corpus_fmu, interface, n0):
    r = simulate(corpus_fmu("InitialDiscreteTests.FromParameter"), interface, 2.0, step=0.25,
                 start_values={"n0": n0}, output=["n", "next"])
    r = r[away(r["time"], [0.5, 1.5])]
    crossings = np.floor(r["time"] + 0.5).astype(int)
    assert np.array_equal(r["n"], n0 + crossings)
    assert np.allclose(r["next"], 0.5 + crossings, rtol=0, atol=1e-12)


@pytest.mark.parametrize("interface", INTERFACES)
def test_discrete_and_continuous_variables_from_initial_equations(corpus_fmu, interface):
    fmu = corpus_fmu("InitialDiscreteTests.WithFreeState")
    r = simulate(fmu, interface, 1.5, output=["x", "level"])
    t = r["time"]
    exact = piecewise(t, [0.5], [lambda s: 1.5, lambda s: 3 - 1.5 * np.exp(-2 * (s - 0.5))])
    assert np.max(np.abs(r["x"] - exact)) < STATE_ERROR
    assert np.array_equal(r["level"][away(t, [0.5])], np.where(t < 0.5, 1.5, 3.0)[away(t, [0.5])])
    level = next(v for v in read_model_description(fmu).modelVariables if v.name == "level")
    assert level.initial == "calculated"


# ---- algorithm sections ------------------------------------------------------------------

@pytest.mark.parametrize("interface", INTERFACES)
def test_algorithm_with_if_statements_generates_events(corpus_fmu, interface):
    fmu = corpus_fmu("AlgorithmTests.Saturation")
    assert read_model_description(fmu).numberOfEventIndicators == 2
    r = simulate(fmu, interface, 1.0, step=0.02, output=["y"])
    exact = np.clip(2 * np.sin(2 * np.pi * r["time"]), -1, 1)
    assert np.max(np.abs(r["y"] - exact)) < 1e-12


@pytest.mark.parametrize("interface", INTERFACES)
def test_algorithm_computes_a_derivative_from_a_state(corpus_fmu, interface):
    r = simulate(corpus_fmu("AlgorithmTests.Feedback"), interface, 1.0, output=["x", "v"])
    exact = 2 * np.exp(-3 * r["time"])
    assert np.max(np.abs(r["x"] - exact)) < STATE_ERROR
    assert np.allclose(r["v"], -3 * r["x"], rtol=1e-15, atol=0)


@pytest.mark.parametrize("interface", INTERFACES)
def test_algorithm_reading_another_algorithm(corpus_fmu, interface):
    r = simulate(corpus_fmu("AlgorithmTests.Chained"), interface, 1.0, step=0.05,
                 output=["a", "b"])
    r = r[away(r["time"], [1 / 6])]
    a = 1 + 3 * r["time"]
    assert np.allclose(r["a"], a, rtol=1e-15, atol=0)
    assert np.allclose(r["b"], np.where(a >= 1.5, a ** 2, 0), rtol=1e-15, atol=0)


@pytest.mark.parametrize("interface", INTERFACES)
def test_algorithm_assigning_an_integer(corpus_fmu, interface):
    r = simulate(corpus_fmu("AlgorithmTests.Counter"), interface, 1.0, step=0.05, output=["n"])
    r = r[away(r["time"], [0.25, 0.5, 0.75])]
    assert np.array_equal(r["n"], np.minimum(np.floor(r["time"] / 0.25), 3).astype(int))


@pytest.mark.parametrize("interface", INTERFACES)
def test_algorithm_assigning_the_outputs_of_a_call(corpus_fmu, interface):
    r = simulate(corpus_fmu("AlgorithmTests.CallOfTwoOutputs"), interface, 1.0, step=0.05,
                 output=["s", "p"])
    r = r[away(r["time"], [0.25 * k for k in range(5)])]
    sampled = 0.25 * np.floor(r["time"] / 0.25)
    assert np.max(np.abs(r["s"] - (10 * sampled + 3))) < 1e-12
    assert np.max(np.abs(r["p"] - 30 * sampled)) < 1e-12


@pytest.mark.parametrize("interface", INTERFACES)
def test_algorithm_assigning_a_whole_array_and_a_when_on_it(corpus_fmu, interface):
    r = simulate(corpus_fmu("AlgorithmTests.WholeArray"), interface, 1.0, step=0.05,
                 output=["n", "seen[1]", "seen[2]"])
    r = r[away(r["time"], [0.3, 0.6])]
    t = r["time"]
    assert np.array_equal(r["seen[1]"], t > 0.3) and np.array_equal(r["seen[2]"], t > 0.6)
    assert np.array_equal(r["n"], np.select([t < 0.3, t < 0.6], [0, 1], 2))


# ---- functions with several outputs ------------------------------------------------------

@pytest.mark.parametrize("interface", INTERFACES)
def test_function_with_two_outputs(corpus_fmu, interface):
    r = simulate(corpus_fmu("FunctionOutputTests.Polar"), interface, 1.0, step=0.1,
                 output=["r", "phi", "r2"])
    t = r["time"]
    assert np.allclose(r["r"], 1, rtol=1e-15, atol=0)
    assert np.allclose(r["phi"], t, rtol=1e-14, atol=1e-15)
    assert np.allclose(r["r2"], np.sqrt(9 + 16 * t ** 2), rtol=1e-15, atol=0)


@pytest.mark.parametrize("interface", INTERFACES)
def test_function_with_an_array_output(corpus_fmu, interface):
    r = simulate(corpus_fmu("FunctionOutputTests.ArrayOutput"), interface, 2.0,
                 output=["w[1]", "w[2]", "x"])
    t = r["time"]
    assert np.allclose(r["w[1]"], np.cos(t), rtol=0, atol=1e-15)
    assert np.allclose(r["w[2]"], np.sin(t), rtol=0, atol=1e-15)
    assert np.max(np.abs(r["x"] - (1 - np.cos(t)))) < STATE_ERROR


@pytest.mark.parametrize("interface", INTERFACES)
def test_function_with_an_array_output_before_a_scalar_one(corpus_fmu, interface):
    r = simulate(corpus_fmu("FunctionOutputTests.ArrayThenScalar"), interface, 1.0, step=0.1,
                 output=["v[1]", "v[2]", "s", "y"])
    t = r["time"]
    for name, factor in [("v[1]", 1), ("v[2]", 2), ("s", 3), ("y", 6)]:
        assert np.allclose(r[name], factor * t, rtol=1e-15, atol=0), name


@pytest.mark.parametrize("interface", INTERFACES)
def test_fill_zeros_and_ones_assigned_to_whole_vectors_in_a_function(corpus_fmu, interface):
    """y := fill(x, n), z := zeros(n), o := ones(n) in a function (refused before: the array
    built-ins were expanded in model equations only), then y[1] := y[1] + 1 and a loop that
    sums them: y = (t + 1, t, t), s = 3 t + 4."""
    r = simulate(corpus_fmu("FunctionOutputTests.Filled"), interface, 1.0, step=0.1,
                 output=["y[1]", "y[2]", "y[3]", "s"])
    t = r["time"]
    assert np.array_equal(r["y[1]"], t + 1) and np.array_equal(r["y[2]"], t)
    assert np.array_equal(r["y[3]"], t)
    assert np.allclose(r["s"], 3 * t + 4, rtol=1e-15, atol=0)


@pytest.mark.parametrize("interface", INTERFACES)
def test_slices_of_a_vector_assigned_in_a_function(corpus_fmu, interface):
    """y[1:2] := pair and y[3:4] := {-pair[1], -pair[2]} in a function (refused before: a range
    outside a for-loop): y = (t, 2 t, -t, -2 t, 10), to the bit."""
    r = simulate(corpus_fmu("FunctionOutputTests.Sliced"), interface, 1.0, step=0.1,
                 output=[f"y[{k}]" for k in range(1, 6)])
    t = r["time"]
    for k, expected in enumerate([t, 2 * t, -t, -2 * t, np.full_like(t, 10)], start=1):
        assert np.array_equal(r[f"y[{k}]"], expected), k


def test_a_fill_of_another_size_than_its_vector_is_refused():
    from fmus.build import translate
    from fmus.errors import ModelError
    with pytest.raises(ModelError, match="misfilled.*shape \\[3\\].*shape \\[2\\]"):
        translate(os.path.join(MODELS, "FunctionOutputTests.mo"), "FunctionOutputTests.Misfilled")


@pytest.mark.parametrize("interface", INTERFACES)
def test_outputs_left_out_and_outputs_in_an_algebraic_loop(corpus_fmu, interface):
    r = simulate(corpus_fmu("FunctionOutputTests.SkippedOutputs"), interface, 1.0, step=0.1,
                 output=["low", "high", "r1", "s", "s_low", "s_high"])
    t = r["time"]
    three = np.column_stack([t, 1 - t, np.full_like(t, 0.3)])
    assert np.allclose(r["low"], three.min(1), rtol=0, atol=1e-15)
    assert np.allclose(r["high"], three.max(1), rtol=0, atol=1e-15)
    assert np.allclose(r["r1"], 1 + t, rtol=1e-15, atol=0)
    s = t + 0.5
    assert np.allclose(r["s"], s, rtol=1e-9, atol=0)
    loop = np.column_stack([s, 2 * t, np.ones_like(t)])
    assert np.allclose(r["s_low"], loop.min(1), rtol=1e-9, atol=0)
    assert np.allclose(r["s_high"], loop.max(1), rtol=1e-9, atol=0)


# ---- parameters ----------------------------------------------------------------------------

@pytest.mark.parametrize("interface", INTERFACES)
def test_string_parameters_are_evaluated(corpus_fmu, interface):
    fmu = corpus_fmu("ParameterTests.StringSelects")
    r = simulate(fmu, interface, 1.0, output=["x", "k"])
    assert np.all(r["k"] == 2.0)
    assert np.max(np.abs(r["x"] - np.exp(-2 * r["time"]))) < STATE_ERROR
    assert not [v for v in read_model_description(fmu).modelVariables if v.type == "String"]


@pytest.mark.parametrize("interface", INTERFACES)
def test_derivative_of_an_element_with_a_constant_subscript(corpus_fmu, interface):
    fmu = corpus_fmu("ParameterTests.ConstantSubscript")
    r = simulate(fmu, interface, 1.0, output=names("x", 3))
    t = r["time"]
    assert np.all(r["x[1]"] == 1.0)
    assert np.max(np.abs(r["x[2]"] - np.exp(-t))) < STATE_ERROR
    assert np.max(np.abs(r["x[3]"] - (1 + t))) < STATE_ERROR
    j = next(v for v in read_model_description(fmu).modelVariables if v.name == "j")
    assert (j.causality, j.variability, j.start) == ("local", "constant", "3")


@pytest.mark.parametrize("interface", INTERFACES)
def test_parameters_the_translation_evaluates_are_constants(corpus_fmu, interface):
    fmu = corpus_fmu("ParameterTests.EvaluatedSizes")
    kinds = {v.name: (v.causality, v.variability) for v in read_model_description(fmu).modelVariables}
    assert kinds["n"] == kinds["m"] == ("local", "constant")
    assert kinds["gain"] == ("parameter", "tunable")
    r = simulate(fmu, interface, 1.0, step=0.25, start_values={"gain": 3.0},
                 output=names("x", 3) + names("y", 2) + ["s"])
    t = r["time"]
    assert all(np.allclose(r[n], 3 * t, rtol=1e-15, atol=0) for n in names("x", 3))
    assert np.all(r["y[1]"] == 0) and np.allclose(r["y[2]"], t, rtol=1e-15, atol=0)
    assert np.allclose(r["s"], 6 * t, rtol=1e-15, atol=0)


# ---- solving -------------------------------------------------------------------------------

@pytest.mark.parametrize("interface", INTERFACES)
@pytest.mark.parametrize("start,steady", [((0.0, 0.0), (0.0, 0.0)), ((1.0, 1.0), (0.75, 0.5))])
def test_torn_block_divides_by_no_unknown(corpus_fmu, interface, start, steady):
    """The steady state of Lotka-Volterra (initialization: one block in x and y): from x = 0
    the explicit y = (a - der(x)/x)/b of the tearing would be infinite."""
    r = simulate(corpus_fmu("SolverTests.PredatorPreySteadyState"), interface, 1.0, step=0.1,
                 start_values={"x": start[0], "y": start[1]}, output=["x", "y"])
    assert np.allclose(r["x"], steady[0], rtol=0, atol=1e-10)
    assert np.allclose(r["y"], steady[1], rtol=0, atol=1e-10)


@pytest.mark.parametrize("interface", INTERFACES)
def test_lotka_volterra_conserves_its_first_integral(corpus_fmu, interface):
    r = simulate(corpus_fmu("SolverTests.PredatorPrey"), interface, 10.0, output=["x", "y", "V"])
    assert np.max(np.abs(r["V"] - 6.0)) < 10 * STATE_ERROR
    assert r["x"].min() < 0.5 < r["x"].max()   # it oscillates


def test_the_nominal_values_of_the_states_scale_an_importers_tolerance(corpus_fmu):
    """fmi2GetNominalsOfContinuousStates gives each state's declared nominal value, 1 where
    none is declared (it gave 1 for all); a nominal given by parameters is their value when
    the model is translated (they stay tunable), in the model description too.  fmpy's CVode
    takes rtol * nominal as a state's absolute tolerance: the MSL's ElasticBearing (w_rel
    with nominal 1e-4) was 8.3e-4 off in ME at rtol 1e-6 and now passes its tube of +-2e-6."""
    import ctypes
    import shutil
    import tempfile

    from fmpy import extract
    from fmpy.fmi2 import FMU2Model
    fmu = corpus_fmu("SolverTests.SmallDecay")
    description = read_model_description(fmu)
    directory = extract(fmu, unzipdir=tempfile.mkdtemp(prefix="nominals-"))
    model = FMU2Model(guid=description.guid, unzipDirectory=directory, instanceName="nominals",
                      modelIdentifier=description.modelExchange.modelIdentifier)
    model.instantiate()
    model.setupExperiment(startTime=0.0)
    model.enterInitializationMode()
    model.exitInitializationMode()
    nominals = (ctypes.c_double * 2)()
    model.getNominalsOfContinuousStates(nominals, 2)
    model.terminate()
    model.freeInstance()
    shutil.rmtree(directory, ignore_errors=True)
    assert sorted(nominals) == [1e-6, 1.0]
    variables = {v.name: v for v in description.modelVariables}
    assert float(variables["x"].nominal) == 1e-6
    assert variables["size"].causality == "parameter" and variables["size"].variability == "tunable"


# ---- attributes and annotations ----------------------------------------------------------

def test_display_units_and_the_experiment_annotation(corpus_fmu):
    fmu = corpus_fmu("AnnotationTests.Cooling")
    with zipfile.ZipFile(fmu) as z:
        xml = z.read("modelDescription.xml").decode()
    assert '<Unit name="K"><BaseUnit K="1"/><DisplayUnit name="degC" offset="-273.15"/></Unit>' in xml
    assert f'<DisplayUnit name="rpm" factor="{60 / (2 * math.pi)!r}"/>' in xml
    description = read_model_description(fmu)
    experiment = description.defaultExperiment
    assert (experiment.startTime, experiment.stopTime, experiment.tolerance,
            experiment.stepSize) == ("0.0", "5.0", "1e-07", "0.05")
    T = next(v for v in description.modelVariables if v.name == "T")
    assert T.unit == "K" and T.displayUnit == "degC"


@pytest.mark.parametrize("interface", INTERFACES)
def test_default_experiment_is_the_models(corpus_fmu, interface):
    """fmpy runs to the annotation's StopTime (5 s) when it is not told otherwise."""
    fmu, fmi_type = in_interface(corpus_fmu("AnnotationTests.Cooling"), interface)
    r = simulate_fmu(fmu, fmi_type=fmi_type, output=["T"])
    assert r["time"][-1] == 5.0
    exact = 293.15 + 60 * math.exp(-2.5)
    assert abs(r["T"][-1] - exact) < 1e-5 * exact   # at the annotation's tolerance 1e-7


# ---- modifications -------------------------------------------------------------------------

@pytest.mark.parametrize("interface", INTERFACES)
@pytest.mark.parametrize("model,phi0", [("ExtendsModifier", 1.0), ("DottedModifier", 2.0)])
def test_extends_modification_merges_attribute_by_attribute(corpus_fmu, interface, model, phi0):
    """extends First(inertia2(phi(start = 1))) changes the start of First's
    inertia2(phi(fixed = true, start = 0.5)) and keeps its fixed (MLS 7.2.3); rumoca 0.10.2
    drops fixed (test_extends_modification_keeps_fixed) and lets First's start override the
    dotted inertia2.phi(start = 2)."""
    r = simulate(corpus_fmu(f"ModifierTests.{model}"), interface, 3.0,
                 output=["inertia2.phi", "inertia2.w"])
    t = r["time"]
    assert np.max(np.abs(r["inertia2.phi"] - (phi0 * np.cos(t) + 0.5 * np.sin(t)))) < STATE_ERROR
    assert np.max(np.abs(r["inertia2.w"] - (-phi0 * np.sin(t) + 0.5 * np.cos(t)))) < STATE_ERROR


def test_extends_modification_keeps_fixed(tmp_path):
    """With First's phi(fixed = true) kept, the initialization is determined as written: no
    start value is added.  With it lost (rumoca 0.10.2), w = w0 is the only initial equation
    and the exporter adds phi = phi.start with a ModelWarning (MLS 8.6)."""
    from conftest import MODELS

    from fmus.cache import build_cached
    from fmus.errors import ModelWarning
    with warnings.catch_warnings():
        warnings.simplefilter("error", ModelWarning)
        build_cached(os.path.join(MODELS, "ModifierTests.mo"), "ModifierTests.ExtendsModifier",
                     str(tmp_path / "ExtendsModifier.fmu"))


@pytest.mark.parametrize("interface", INTERFACES)
def test_extends_modification_keeps_a_fixed_given_by_a_parameter(corpus_fmu, interface):
    """extends Released(inertia2(phi(start = 1))) keeps Released's phi(fixed = fixPhi), false;
    rumoca 0.10.2 takes FixedOscillator's fixed = true instead (with the initial equation
    inertia2.phi = 3 the initialization is then over-determined)."""
    r = simulate(corpus_fmu("ModifierTests.ReleasedExtended"), interface, 3.0,
                 output=["inertia2.phi"])
    t = r["time"]
    assert np.max(np.abs(r["inertia2.phi"] - (3 * np.cos(t) + 0.5 * np.sin(t)))) < STATE_ERROR


@pytest.mark.parametrize("interface", INTERFACES)
def test_extends_modification_keeps_a_nested_binding(corpus_fmu, interface):
    """extends SlowPair(pair(d(x(start = 2)))) keeps SlowPair's pair(d(k = 1)) (MLS 7.2.3);
    rumoca 0.10.2 binds k to Decay's 3."""
    r = simulate(corpus_fmu("ModifierTests.NestedBinding"), interface, 2.0, output=["pair.d.x"])
    assert np.max(np.abs(r["pair.d.x"] - 2 * np.exp(-r["time"]))) < STATE_ERROR


@pytest.mark.parametrize("interface", INTERFACES)
def test_modification_value_of_a_modified_element_ends_at_its_argument(corpus_fmu, interface):
    """The check reads d1(k(unit = "1/s") = 2) as k's value 2 and nothing more: read to the
    end of the declaration, the value swallowed d2's x(start = 5), which the check then
    restored as d1.x's start (as it did in MSL's Translational.Examples.EddyCurrentBrake,
    from mass(s(fixed = true, start = 0)) into eddyCurrentForce.s)."""
    r = simulate(corpus_fmu("ModifierTests.ModifiedElementValue"), interface, 2.0,
                 output=["d1.x", "d2.x"])
    t = r["time"]
    assert np.max(np.abs(r["d1.x"] - np.exp(-2 * t))) < STATE_ERROR
    assert np.max(np.abs(r["d2.x"] - 5 * np.exp(-t))) < STATE_ERROR


# ---- built-in operators ---------------------------------------------------------------------

@pytest.mark.parametrize("interface", INTERFACES)
def test_homotopy_is_its_actual_argument(corpus_fmu, interface):
    """homotopy(actual, simplified) is actual in simulation (MLS 3.7.4), also with the
    arguments named in the other order (rumoca 0.10.2 drops the names: the first argument of
    homotopy(simplified = 0, actual = -x) would leave x at 1)."""
    r = simulate(corpus_fmu("ExpressionTests.Homotopy"), interface, 2.0, output=["x", "y", "z"])
    t = r["time"]
    for name, rate in (("x", 1), ("y", 2), ("z", 3)):
        assert np.max(np.abs(r[name] - np.exp(-rate * t))) < STATE_ERROR, name


@pytest.mark.parametrize("interface", INTERFACES)
def test_homotopy_initializes_from_the_simplified_model(corpus_fmu, interface):
    """MLS 3.7.4.4: the initialization is solved with `simplified` first and then with
    `actual` from that solution (the MSL's op amps choose their saturated branch so,
    homotopyType = LowerLimit): x*x = 4 has the root -2 next to x + 2 = 0, where Newton from
    the start value 1 alone finds +2."""
    r = simulate(corpus_fmu("ExpressionTests.HomotopyRoot"), interface, 1.0, output=["x"])
    assert np.max(np.abs(r["x"] + 2)) < 1e-10

CORPUS = [
    "EnumerationTests.ModeSwitch", "EnumerationTests.Comparisons", "EnumerationTests.IndexedByMode",
    "EnumerationTests.ParameterSelects", "EnumerationTests.PreviousMode", "EnumerationTests.Selector",
    "ArrayTests.LinearSystem", "ArrayTests.MatrixProducts", "ArrayTests.Constructors",
    "ArrayTests.Reductions", "ArrayTests.HeatRod", "ArrayTests.ZeroSize", "ArrayTests.Elementwise",
    "ArrayTests.Rotation", "ArrayTests.SliceSubscripts", "ArrayTests.RowOfTable",
    "ArrayTests.BlockMatrix", "ArrayTests.MatrixBlocks",
    "ForLoopTests.DecayChain", "ForLoopTests.Cascade", "ForLoopTests.SteppedRange",
    "ForLoopTests.NestedLoops", "ForLoopTests.LoopWithAlgebraic", "ForLoopTests.NeighbourChain",
    "ForLoopTests.CountedDown",
    "InitialDiscreteTests.Thermostat", "InitialDiscreteTests.FromParameter",
    "InitialDiscreteTests.WithFreeState",
    "AlgorithmTests.Saturation", "AlgorithmTests.Feedback", "AlgorithmTests.Chained",
    "AlgorithmTests.Counter", "AlgorithmTests.CallOfTwoOutputs", "AlgorithmTests.WholeArray",
    "FunctionOutputTests.Polar", "FunctionOutputTests.ArrayOutput",
    "FunctionOutputTests.ArrayThenScalar", "FunctionOutputTests.SkippedOutputs",
    "FunctionOutputTests.Filled", "FunctionOutputTests.Sliced",
    "ParameterTests.StringSelects", "ParameterTests.ConstantSubscript",
    "ParameterTests.EvaluatedSizes", "ParameterTests.Ranges",
    "SolverTests.PredatorPreySteadyState", "SolverTests.PredatorPrey", "SolverTests.SmallDecay",
    "AnnotationTests.Cooling", "ModifierTests.ExtendsModifier", "ModifierTests.DottedModifier",
    "ModifierTests.ReleasedExtended", "ModifierTests.NestedBinding",
    "ModifierTests.ModifiedElementValue",
    "ExpressionTests.Homotopy", "ExpressionTests.HomotopyRoot", "MslNeedsTests.RootsOfTheInputsSize",
    "MslNeedsTests.OutputSizedByAParameter", "MslNeedsTests.IdealDiodeHalfWave",
    "ExtrapolationTests.Ramp", "ExtrapolationTests.NotInTime",
    "InitialisationTests.SteadyStateOfInput", "InitialisationTests.StartOfParameters",
    "MslNeedsTests.RelaxationOscillator", "MslNeedsTests.NoPieceSolves", "MslNeedsTests.BusSignals",
    "MslNeedsTests.EvaluatedZeroCapacitance",
]


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", CORPUS)
def test_corpus_models_pass_fmpy_validation(corpus_fmu, model, fmi):
    fmu = corpus_fmu(model)
    assert validate_fmu(fmu if fmi == 2 else fmi3_twin(fmu)) == []


# The models whose C uses what the others do not add (functions with several or array outputs
# and their accessors, algorithm functions with events, enumerations, initial values of
# discrete variables, run-time subscripts, outputs sized by the inputs' sizes, mixed blocks and
# their search,
# the ranges of Reals and Integers, for-statements counted either way, the initialisation's
# directional derivatives, the relations of algebraic loops).
STRICT = ["FunctionOutputTests.Polar", "FunctionOutputTests.ArrayThenScalar",
          "FunctionOutputTests.SkippedOutputs", "AlgorithmTests.Saturation", "AlgorithmTests.Counter",
          "EnumerationTests.ModeSwitch", "InitialDiscreteTests.Thermostat", "ArrayTests.RowOfTable",
          "MslNeedsTests.RootsOfTheInputsSize", "MslNeedsTests.IdealDiodeHalfWave",
          "ExtrapolationTests.Ramp", "ParameterTests.Ranges", "ForLoopTests.CountedDown",
          "InitialisationTests.SteadyStateOfInput", "MslNeedsTests.RelaxationOscillator",
          "MslNeedsTests.TwoFrictionsOnOneShaft"]


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", STRICT)
def test_corpus_model_sources_compile_without_warnings(corpus_fmu, model, tmp_path, fmi):
    fmu = corpus_fmu(model)
    assert compile_sources_strictly(fmu if fmi == 2 else fmi3_twin(fmu), tmp_path) == ""
