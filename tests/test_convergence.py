"""The integrators' error against closed forms as the tolerance (or the step) shrinks.

tests/models/ConvergenceTests.mo, built with the exporter and run through fmpy:
  Smooth        a harmonic oscillator, a forced decay (it depends on the time) and the logistic
                equation: cos, sin and exponentials;
  Backlash      a mass on a damped spring through a backlash: state events at |x| = b where the
                force jumps, free flight and damped half oscillations in between;
  BacklashKink  the same without damping and with the force under noEvent: its Jacobian jumps
                between 0 and c at |x| = b with no event to tell the integrator.
  ShaftBacklash two inertias on a shaft spring-damper whose lash a stiff spring (kb = 1000) takes
                up, the load on a spring-damper to ground: events at every contact change;
  ShaftBacklashKink  the same with the lash's torque under noEvent, as abs, sign and max write
                it: the Jacobian jumps by kb with no event, after long free phases in which
                the Jacobian did not change.  With events and without, the same solution.

Every adaptive solver.method is run at the relative tolerances 1e-4, 1e-6 and 1e-8 (absolute
tolerance the same, runtime convention), and the slope log10(e(tol) / e(tol / 100)) / 2 of
the largest error over the run is compared with what the method's order says, for each of
the two decades:

  An error-per-step controller whose estimate is O(h^(q+1)) takes steps h ~ tol^(1/(q+1)); a
  method that propagates a solution of order p then has the global error h^p ~ tol^(p/(q+1)).
  - Rosenbrock23 (ode23s) propagates its 2nd-order solution and estimates its error with the
    3rd-order one: p = 2, q + 1 = 3, slope 2/3;
  - Bogacki-Shampine 3(2) propagates the 3rd-order solution, estimate O(h^3): slope 1;
  - Rodas4 propagates the 4th-order solution, estimate O(h^4): slope 1.
  The fixed-step methods ignore the tolerance: they are run at solver.step = 10, 5 and 2.5 ms
  instead, and the slope log2(e(h) / e(h / 2)) is their order, 3 (Bogacki-Shampine) and 4
  (RK4).

The margin is 0.25 on a slope per decade of tolerance (a factor 10^0.5 = 3.2 in the ratio of
the two errors), 0.3 on an order per halving of the step (a factor 1.23).  Measured
(communication step 0.25 s, 5 s): Rosenbrock23 0.61-0.67, Bogacki-Shampine 3(2) 0.94-1.03,
Rodas4 0.94-1.05, fixed-step 2.7-3.0 and 3.8-4.0 (docs/integrators.md has the table).  The
slack covers the controller's start: at 1e-4 the steps of the explicit pair are a sizeable part
of the oscillation, and the safety factor, growth limit and communication points shift the
step sequence.  It does not cover a loss at one tolerance: an error 4 times too large there
moves the slopes on both sides of it by log10(4) / 2 = 0.30, an order of the fixed-step methods
by 2.  A loss by the same factor at every tolerance leaves the slopes as they are; two more
tests catch it: the error of each run against the steps times what the error test lets
through per step (Smooth), and the error without events against that with events
(ShaftBacklashKink, ShaftBacklash: the loss of issue 17, 2.7 times, slopes within the margin).

The communication step is 0.25 s, so that the error control, not the communication points,
sets the steps (with steps of 1 ms at 1e-4 and 1e-6 alike the error is that of the
communication grid, and does not follow the tolerance).

Model Exchange with fmpy's CVode (BDF, variable order, absolute tolerance = rtol): its global
error is not proportional to the tolerance, so only a floor is excluded (slope >= 0.4 per
decade): an event located on the wrong side or derivatives of the wrong point would stall the
convergence at the error they make.
"""
import math
import re

import numpy as np
import pytest
from fmpy import simulate_fmu

from fmus.settings import SOLVER_METHODS

TOLERANCES = (1e-4, 1e-6, 1e-8)
STEPS = (0.01, 0.005, 0.0025)
STOP, COMMUNICATION = 5.0, 0.25

# slope of log(error) per decade of tolerance, by solver.method; fixed-step: order in the step
METHOD = {m.short: m for m in SOLVER_METHODS}
TOLERANCE_SLOPE = {METHOD["Rosenbrock23"].number: 2 / 3,
                   METHOD["adaptive Bogacki-Shampine"].number: 1.0,
                   METHOD["Rodas4"].number: 1.0}
STEP_ORDER = {METHOD["fixed-step Bogacki-Shampine"].number: 3,
              METHOD["fixed-step RK4"].number: 4}
SLOPE_MARGIN, ORDER_MARGIN, CVODE_SLOPE = 0.25, 0.3, 0.4


def test_every_method_is_covered():
    assert set(TOLERANCE_SLOPE) | set(STEP_ORDER) == {m.number for m in SOLVER_METHODS}
    assert all(m.fixed_step == (m.number in STEP_ORDER) for m in SOLVER_METHODS)


# ---- closed forms ----------------------------------------------------------------------------

def smooth_exact(t):
    return {"p": np.cos(2 * t), "q": -2 * np.sin(2 * t),
            "z": (np.sin(t) - np.cos(t)) / 2 + 1.5 * np.exp(-t),
            "y": 1 / (1 + 9 * np.exp(-1.5 * t))}


def backlash_exact(t, m=1.0, c=100.0, d=2.0, b=0.1, x0=0.5, v0=0.0):
    """x(t) of Backlash (d = 0: BacklashKink), phase by phase from (x0, v0).  In contact on the
    side s = sign(x), y = s x - b obeys y'' + 2 a y' + w^2 y = 0 (a = d / 2m, w^2 = c/m), so
    y = R e^(-a tau) sin(wd tau + phi) with R sin(phi) = y0, R cos(phi) = (y0' + a y0) / wd: it
    leaves contact at wd tau = pi - phi with y' = -R wd e^(-a tau).  In the backlash the speed
    is constant and the flight takes 2b / |v|."""
    a = d / (2 * m)
    wd = math.sqrt(c / m - a * a)
    t = np.asarray(t, dtype=float)
    x = np.full(t.shape, np.nan)
    t0, xs, vs = 0.0, x0, v0
    in_contact = abs(x0) > b or (abs(x0) == b and x0 * v0 > 0)
    while t0 <= t[-1]:
        if in_contact:
            s = math.copysign(1.0, xs)
            y0, u0 = s * xs - b, s * vs
            R = math.hypot(y0, (u0 + a * y0) / wd)
            phi = math.atan2(y0, (u0 + a * y0) / wd)
            dt = (math.pi - phi) / wd
            now = (t >= t0) & (t <= t0 + dt)
            tau = t[now] - t0
            x[now] = s * (b + R * np.exp(-a * tau) * np.sin(wd * tau + phi))
            xs, vs = s * b, -s * R * wd * math.exp(-a * dt)
        else:
            target = math.copysign(b, vs)
            dt = (target - xs) / vs
            now = (t >= t0) & (t <= t0 + dt)
            x[now] = xs + vs * (t[now] - t0)
            xs = target
        t0 += dt
        in_contact = not in_contact
    return x


# ShaftBacklash: y = (phi1, phi2, w1, w2), linear in each phase s (0 free, +-1 in contact on
# that side): y' = A_s y + g_s.
SHAFT = dict(J1=0.4, J2=1.0, c1=11.0, d1=0.2, c2=5.0, d2=1.0, kb=1000.0, b=0.5)
SHAFT_START = (0.0, 0.0, 5.0, 0.0)
SHAFT_NAMES = ("phi1", "phi2", "w1", "w2")


def shaft_phase(s, J1, J2, c1, d1, c2, d2, kb, b):
    """(A, g) of y' = A y + g in phase s of ShaftBacklash."""
    k = c1 + (kb if s else 0.0)
    A = np.array([[0, 0, 1, 0], [0, 0, 0, 1],
                  [-k / J1, k / J1, -d1 / J1, d1 / J1],
                  [k / J2, -(k + c2) / J2, d1 / J2, -(d1 + d2) / J2]])
    return A, kb * s * b / 2 * np.array([0, 0, -1 / J1, 1 / J2])


def shaft_exact(t, y0=SHAFT_START, scan=2e-4, **parameters):
    """y(t) of ShaftBacklash (4 x len(t); t ascending from 0), phase by phase from y0: in a phase
    y = y* + V exp(L tau) V^-1 (y0 - y*) (A = V L V^-1, y* = -A^-1 g), until the twist
    phi2 - phi1 leaves the phase's range: the first sign change of its indicator on a grid of
    `scan` (a contact shorter than that would be missed; a free phase of the lash, b / |w2 - w1|,
    and half a contact oscillation, pi / sqrt(kb (1/J1 + 1/J2)), are 0.1 s and more here), then
    bisected to rounding."""
    p = dict(SHAFT, **parameters)
    half = p["b"] / 2
    flows = {}
    for s in (-1, 0, 1):
        A, g = shaft_phase(s, **p)
        lam, V = np.linalg.eig(A)
        flows[s] = (lam, V, np.linalg.inv(V), -np.linalg.solve(A, g))

    def flow(s, y, tau):
        lam, V, Vi, ys = flows[s]
        c = Vi @ (y - ys)
        return (ys[:, None] + V @ (c[:, None] * np.exp(np.outer(lam, np.atleast_1d(tau))))).real

    def inside(s, y):  # > 0 while in phase s
        dp = y[1] - y[0]
        return half - np.abs(dp) if s == 0 else s * dp - half

    t = np.asarray(t, dtype=float)
    out = np.full((4, len(t)), np.nan)
    t0, y = 0.0, np.asarray(y0, dtype=float)
    dp = y[1] - y[0]
    s = 0 if abs(dp) <= half else int(math.copysign(1, dp))
    while True:
        grid = np.arange(0.0, t[-1] - t0 + scan, scan)
        left = np.nonzero(inside(s, flow(s, y, grid))[1:] < 0)[0]
        if len(left):
            lo, hi = grid[left[0]], grid[left[0] + 1]
            while hi - lo > 1e-15 * max(1.0, t0):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if inside(s, flow(s, y, mid)[:, 0]) >= 0 else (lo, mid)
        if not len(left) or t0 + hi > t[-1]:
            now = t >= t0
            out[:, now] = flow(s, y, t[now] - t0)
            return out
        now = (t >= t0) & (t < t0 + hi)
        out[:, now] = flow(s, y, t[now] - t0)
        y = flow(s, y, hi)[:, 0]
        t0 += hi
        s = 0 if s else int(math.copysign(1, y[1] - y[0]))


@pytest.mark.slow
def test_shaft_closed_form_is_a_solution():
    """The closed form against ShaftBacklash's equations, by central differences, and continuous
    where the phases join; the lash closes several times (else the test models would test
    nothing)."""
    t = np.linspace(0, STOP, 100001)
    dt = t[1] - t[0]
    y = shaft_exact(t)
    assert not np.isnan(y).any()
    p = SHAFT
    dp = y[1] - y[0]
    tau_b = p["kb"] * np.where(dp > p["b"] / 2, dp - p["b"] / 2,
                               np.where(dp < -p["b"] / 2, dp + p["b"] / 2, 0))
    tau = tau_b + p["c1"] * dp + p["d1"] * (y[3] - y[2])
    rhs = np.array([y[2], y[3], tau / p["J1"], (-tau - p["c2"] * y[1] - p["d2"] * y[3]) / p["J2"]])
    away = np.abs(np.abs(dp) - p["b"] / 2) > 1e-3   # the accelerations have a kink there
    away[:2] = away[-2:] = False
    assert np.max(np.abs(np.gradient(y, dt, axis=1) - rhs)[:, away]) < 1e-3
    # continuous where the phases join: no sample-to-sample change beyond the largest slope
    assert np.all(np.abs(np.diff(y, axis=1)) <= 1.1 * dt * np.max(np.abs(rhs), axis=1)[:, None])
    contacts = np.count_nonzero(np.diff((np.abs(dp) > p["b"] / 2).astype(int)) == 1)
    assert contacts >= 4, contacts


def test_backlash_closed_form_is_a_solution():
    """The closed form against the model's equations, by central differences: x' = v and
    m v' = -f(x, v), and x continuous at the phase changes."""
    t = np.linspace(0, STOP, 200001)
    dt = t[1] - t[0]
    for d in (2.0, 0.0):
        x = backlash_exact(t, d=d)
        assert not np.isnan(x).any()
        v = np.gradient(x, dt)
        acc = np.gradient(v, dt)
        f = np.where(x > 0.1, 100 * (x - 0.1) + d * v, np.where(x < -0.1, 100 * (x + 0.1) + d * v, 0))
        away = np.abs(np.abs(x) - 0.1) > 1e-3   # the force jumps by d v at |x| = b
        assert np.max(np.abs(acc + f)[away][2:-2]) < 1e-3
        assert np.max(np.abs(np.diff(x))) < 10 * dt


# ---- runs ------------------------------------------------------------------------------------

def error(name, result):
    t = result["time"]
    if name == "Smooth":
        exact = smooth_exact(t)
        return max(np.max(np.abs(result[k] - exact[k])) for k in exact)
    if name.startswith("ShaftBacklash"):
        exact = shaft_exact(t)
        return max(np.max(np.abs(result[k] - exact[i])) for i, k in enumerate(SHAFT_NAMES))
    return np.max(np.abs(result["x"] - backlash_exact(t, d=0.0 if name == "BacklashKink" else 2.0)))


def cs_errors(fmu, name, method, tolerances=(), steps=()):
    errors = []
    for tolerance in tolerances:
        r = simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=STOP,
                         output_interval=COMMUNICATION, relative_tolerance=tolerance,
                         start_values={"solver.method": method})
        errors.append(error(name, r))
    for step in steps:
        r = simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=STOP,
                         output_interval=COMMUNICATION,
                         start_values={"solver.method": method, "solver.step": step})
        errors.append(error(name, r))
    return errors


def slopes(errors, factor):
    return [math.log(errors[i] / errors[i + 1]) / math.log(factor) for i in range(len(errors) - 1)]


# Rodas4 on BacklashKink: a 4th-order method over a kink of f that it is not told of has no
# order 4 there (measured 0.83 and 1.47), and the fixed-step methods fall to order 2: the kink
# model is for the methods of order up to 3, the Jacobian-keeping W-method above all.
ADAPTIVE_CASES = [(name, method) for name in ("Smooth", "Backlash", "BacklashKink",
                                               "ShaftBacklash", "ShaftBacklashKink")
                  for method in sorted(TOLERANCE_SLOPE)
                  if (name, method) != ("BacklashKink", METHOD["Rodas4"].number)]


# The shaft models take a second or more per case: the slow tier; the point masses stay in the check tier.
@pytest.mark.parametrize("name, method", [
    pytest.param(name, method, marks=pytest.mark.slow) if name.startswith("Shaft") else (name, method)
    for name, method in ADAPTIVE_CASES])
def test_error_falls_with_the_tolerance_as_the_order_says(corpus_fmu, name, method):
    fmu = corpus_fmu(f"ConvergenceTests.{name}")
    errors = cs_errors(fmu, name, method, tolerances=TOLERANCES)
    expected = TOLERANCE_SLOPE[method]
    measured = slopes(errors, 100)
    assert all(abs(s - expected) <= SLOPE_MARGIN for s in measured), (errors, measured)


# The same solution with events and without (ShaftBacklash, ShaftBacklashKink): an integrator
# that steps over a kink it is not told of loses its order for a step or two there, not more,
# so long as its Jacobian follows the jump.  Measured, kink over events, at 1e-4, 1e-6, 1e-8:
# Rosenbrock23 0.92, 1.01, 0.99; Bogacki-Shampine 0.77, 0.88, 1.10; Rodas4 0.26, 0.39, 0.10.
# Rosenbrock23 keeping the Jacobian of the free phases into the contacts (commit 9ee2f7f to
# the stale-Jacobian check, cosimulation.c: stale_jacobian) gave 2.7, 2.7 and 1.2: the loss of
# issue 17 (3.6 times on the same physics written as Modelica by Example does, at 1e-6), to
# which the slopes are blind (0.66 and 0.84, each within the margin).
KINK_OVER_EVENTS = 1.5


@pytest.mark.slow
@pytest.mark.parametrize("method", sorted(TOLERANCE_SLOPE))
def test_error_without_events_is_that_with_events(corpus_fmu, method):
    with_events = cs_errors(corpus_fmu("ConvergenceTests.ShaftBacklash"), "ShaftBacklash",
                            method, tolerances=TOLERANCES)
    kink = cs_errors(corpus_fmu("ConvergenceTests.ShaftBacklashKink"), "ShaftBacklashKink",
                     method, tolerances=TOLERANCES)
    assert all(k <= KINK_OVER_EVENTS * e for k, e in zip(kink, with_events)), (kink, with_events)


# The slopes are blind to a loss by the same factor at every tolerance: an error estimate 100
# times too small (tried: Rosenbrock23's k4 scaled by 0.01) lets the steps grow 100^(1/3) times
# and the error 21 times at every tolerance, and every slope passes.  What the error control
# promises is the error of each step: at most the error test's scale rtol |x| + atol, 2 tol for
# a state of size 1 (p, z and y of Smooth; 3 tol for q), where the estimate is that of the
# propagated solution.  On Smooth, whose solutions do not amplify an error (the oscillator
# turns one of p into one of q twice as large and back), the largest error over the run is then
# at most the accepted steps (the logInfo work counter) times 2 tol.  Measured: Rosenbrock23,
# whose estimate is that of its propagated 2nd-order solution, 0.53-0.59 of it (with the
# estimate scaled by 0.01: 50 times it); Bogacki-Shampine 0.007-0.11 and Rodas4 0.003-0.02, which
# propagate the solution of higher order than the one they estimate, so that for them it is a
# bound and no more.
WORK = re.compile(r"(\d+) steps, (\d+) rejected, (\d+) evaluations")


def cs_run_counting(fmu, method, tolerance):
    """(fmpy's result, accepted integration steps) of a Co-Simulation run of fmu, the steps
    from the last logInfo work counters; raises AssertionError if the log has none."""
    counters = []

    def logger(*args):
        message = args[-1].decode() if isinstance(args[-1], bytes) else str(args[-1])
        found = WORK.search(message)
        if found:
            counters[:] = [int(found.group(1))]

    r = simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=STOP, output_interval=COMMUNICATION,
                     relative_tolerance=tolerance, start_values={"solver.method": method},
                     debug_logging=True, logger=logger)
    assert counters, "no work counters in the log"
    return r, counters[0]


@pytest.mark.parametrize("method", sorted(TOLERANCE_SLOPE))
def test_error_is_at_most_what_the_error_tests_let_through(corpus_fmu, method):
    fmu = corpus_fmu("ConvergenceTests.Smooth")
    for tolerance in TOLERANCES:
        r, steps = cs_run_counting(fmu, method, tolerance)
        assert error("Smooth", r) <= steps * 2 * tolerance, (tolerance, steps)


@pytest.mark.parametrize("name", ["Smooth", "Backlash"])
@pytest.mark.parametrize("method", sorted(STEP_ORDER))
def test_fixed_step_error_falls_with_the_step_as_the_order_says(corpus_fmu, name, method):
    fmu = corpus_fmu(f"ConvergenceTests.{name}")
    errors = cs_errors(fmu, name, method, steps=STEPS)
    measured = slopes(errors, 2)
    assert all(abs(s - STEP_ORDER[method]) <= ORDER_MARGIN for s in measured), (errors, measured)


@pytest.mark.parametrize("name", ["Smooth", "Backlash", "BacklashKink"])
def test_model_exchange_with_cvode_converges(corpus_fmu, name):
    fmu = corpus_fmu(f"ConvergenceTests.{name}")
    errors = [error(name, simulate_fmu(fmu, fmi_type="ModelExchange", solver="CVode",
                                       stop_time=STOP, output_interval=COMMUNICATION,
                                       relative_tolerance=tolerance))
              for tolerance in TOLERANCES]
    assert all(s >= CVODE_SLOPE for s in slopes(errors, 100)), errors


@pytest.mark.slow
def test_rodas4_is_more_accurate_than_rosenbrock23_at_every_tolerance(corpus_fmu):
    """The point of the higher order: at the same tolerance Rodas4's error is well below
    Rosenbrock23's (measured 20 to 1100 times) on the smooth model and on the events."""
    for name in ("Smooth", "Backlash"):
        fmu = corpus_fmu(f"ConvergenceTests.{name}")
        rodas4 = cs_errors(fmu, name, METHOD["Rodas4"].number, tolerances=TOLERANCES)
        ros23 = cs_errors(fmu, name, METHOD["Rosenbrock23"].number, tolerances=TOLERANCES)
        assert all(a < b / 10 for a, b in zip(rodas4, ros23)), (name, rodas4, ros23)


# Where the communication step, not the tolerance, sets the steps (1 ms here: one or two
# integration steps per communication step at these tolerances), the global error does not
# follow the tolerance, and what the error control promises is the error of each step: each
# communication step's end against the closed form started from its beginning (the FMU's x and
# v there) must be within the error test's scale rtol * max(|x|, |v|) + atol.  Measured at most
# 0.28 of it (Rosenbrock23 at 1e-8), 1e-3 and less for the others.
@pytest.mark.slow
@pytest.mark.parametrize("name", ["Backlash", "BacklashKink"])
@pytest.mark.parametrize("method", sorted(TOLERANCE_SLOPE))
def test_error_of_each_short_communication_step_is_within_the_tolerance(corpus_fmu, name, method):
    fmu = corpus_fmu(f"ConvergenceTests.{name}")
    h, d = 0.001, 0.0 if name == "BacklashKink" else 2.0
    for tolerance in (1e-6, 1e-8):
        r = simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=2.0, output_interval=h,
                         relative_tolerance=tolerance, start_values={"solver.method": method})
        x, v = r["x"], r["v"]
        worst = 0.0
        for i in range(len(x) - 1):
            exact = backlash_exact(np.array([0.0, h]), d=d, x0=float(x[i]), v0=float(v[i]))[1]
            scale = tolerance * max(abs(x[i]), abs(x[i + 1]), abs(v[i]), abs(v[i + 1])) + tolerance
            worst = max(worst, abs(x[i + 1] - exact) / scale)
        assert worst <= 1, (tolerance, worst)
