/* cosimulation.c - fmi2DoStep: integration over one communication step, with state events
 * located inside the step.
 *
 * Inputs are held constant over the step.  The method is the Integer parameter solver.method:
 *   1 Rosenbrock23 - the L-stable Rosenbrock-W pair of Shampine & Reichelt's ode23s, with a
 *     forward-difference Jacobian and df/dt.  As a W-method it stays second order with an
 *     approximate Jacobian, so the Jacobian is kept across steps and communication points, also
 *     when continuous inputs change, and renewed only after an event (in the step, or at a
 *     communication point where a relation, a discrete variable or a parameter changed), after
 *     two rejected steps in a row, when it appears to hold the steps back (jacobian_policy), or
 *     when the first stage of a step shows it wrong along the step (stale_jacobian: the step is
 *     tried again with a new one, for a Jacobian that jumps without an event).
 *     The LU factors of W are kept while the step size stays within W_TOLERANCE below the one
 *     they were computed for (factor_w).  df/dt is renewed at every step (time_derivative): at
 *     communication-step-limited steps, the usual case in co-simulation, a step costs two
 *     derivative evaluations (three if the model depends on the time) and three triangular
 *     solves;
 *   2 Bogacki-Shampine 3(2), explicit, error-controlled (ode23);
 *   3 Bogacki-Shampine 3 with a fixed step (ode3);  4 classical Runge-Kutta with a fixed step;
 *   5 Rodas4 - Hairer & Wanner's L-stable Rosenbrock 4(3) pair (rodas4), with a
 *     forward-difference Jacobian and df/dt at every step (a Rosenbrock method needs the exact
 *     Jacobian for its order): six stages, five derivative evaluations, one factorisation of W.
 * The fixed-step methods divide the communication step into ceil(h / solver.step) equal steps
 * (one step if solver.step = 0).
 * The adaptive ones keep their step size across communication points (the first step of one
 * no larger than the first step of the last one allowed: new inputs start a transient there),
 * never step past the communication point and take at most solver.step (if > 0; but never a
 * step too small to advance the time).
 * No fmi2DoStep takes more than solver.maxSteps steps (accepted and rejected ones): a model, a
 * tolerance or a solver.step that would need more, also one restored from an FMU state, ends
 * the step with fmi2Discard (a smaller communication step needs fewer) instead of hanging the
 * importer.  Their error test is
 * |err_i| <= rtol * max(|x_i|, |x_new_i|) + atol with rtol = the tolerance of
 * fmi2SetupExperiment and atol = rtol (the convention of Modelica tools, atol = rtol * nominal,
 * with the nominal value 1 of our states).
 *
 * Events: after every step the signs of the event indicators at both ends are compared.  If one
 * changed, the earliest crossing is bracketed by regula falsi (bisection whenever one end of the
 * bracket is kept twice) on the cubic Hermite interpolant of the step, to EVENT_TIME_TOLERANCE;
 * the states are set to the interpolant at the right end of the bracket (where the sign has
 * changed), the event iteration runs there and integration restarts from that point.
 * Time events (events.c: next_time_event) are not located: no step goes past the next one, so
 * a step ends exactly there (the fixed-step methods take a shorter step to it and go on to
 * their grid point), and the event iteration runs at that time, also at the end of the
 * communication step.  Such a step does not shrink the next one; the Jacobian and the step
 * size are renewed only if the event changed the dynamics.  After an event (of either kind)
 * the delays' histories get both limits of what it changed, and a terminate() ends the step
 * there with fmi2Discard (terminated_step).
 *
 * Failures (a Newton block that does not converge, a NaN): the adaptive methods retry with a
 * quarter of the step and discard the communication step (fmi2Discard) only when the step falls
 * below the minimum; the fixed-step methods discard at once.  A discarded step leaves the
 * instance at the last accepted point, whose time fmi2LastSuccessfulTime reports, and logs one
 * message with status fmi2Discard that says why (with the model's own message: which variable
 * is not finite or which block failed, and when).
 *
 * With logging on, every fmi2DoStep ends with a logInfo message of the work counters since the
 * instantiation: steps, rejected steps, model evaluations, Jacobians, LU factorisations of W,
 * state events, and the linear blocks' solves and LU factorisations. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "runtime.h"

#define EVENT_TIME_TOLERANCE 1e-12 /* relative to max(1, |t|) */
#define MAX_STALLED_EVENTS 100     /* consecutive events without time advancing: chattering */
#define W_TOLERANCE 0.1            /* relative decrease of h that refactors W (Rosenbrock23) */
#define SLOW_GROWTH 1.1            /* growth factor of the step size below which it "cannot" */
#define FAST_GROWTH 1.5            /* a step that can grow by more: the Jacobian is good */
#define JACOBIAN_UNCHANGED 1e-2    /* a renewed Jacobian "unchanged": no column moved by more
                                    * than this part of its largest entry */
#define STALE_JACOBIAN 2           /* rosenbrock23: the kept Jacobian is wrong along the step */
#define STALE_PART 0.5             /* ... when it misses more than this part of the change of f */

typedef struct {
    ModelInstance *m;
    RuntimeData *rt;
    size_t nx;
    double rtol, atol;
} Integrator;

/* f(t, x): writes t and x into the model and evaluates it with frozen relations. */
static int derivatives(Integrator *it, double t, const double *x, double *f) {
    ModelInstance *m = it->m;
    m->time = t;
    for (size_t k = 0; k < it->nx; k++) m->r[MODEL.state_vrs[k]] = x[k];
    if (evaluate_model(m) != MODEL_OK) return MODEL_ERROR;
    for (size_t k = 0; k < it->nx; k++) f[k] = m->r[MODEL.derivative_vrs[k]];
    return MODEL_OK;
}

/* The accepted point is the model's current one: states, derivatives and indicators. */
static void read_start_point(Integrator *it) {
    ModelInstance *m = it->m;
    RuntimeData *rt = it->rt;
    for (size_t k = 0; k < it->nx; k++) {
        rt->x0[k] = m->r[MODEL.state_vrs[k]];
        rt->f0[k] = m->r[MODEL.derivative_vrs[k]];
    }
    memcpy(rt->z0, m->z, MODEL.n_event_indicators * sizeof(double));
    memcpy(rt->r_saved, m->r, MODEL.n_reals * sizeof(double));
}

/* max_i |err_i| / (rtol * max(|x0_i|, |x1_i|) + atol): <= 1 passes the error test */
static double error_norm(const Integrator *it, const double *err) {
    double result = 0;
    for (size_t k = 0; k < it->nx; k++) {
        double scale = it->rtol * fmax(fabs(it->rt->x0[k]), fabs(it->rt->x1[k])) + it->atol;
        result = fmax(result, fabs(err[k]) / scale);
    }
    return result;
}

/* The starting step of ode23/ode23s: the derivatives change the states by about rtol^(1/3). */
static double initial_step(const Integrator *it, double h) {
    double rh = 0;
    for (size_t k = 0; k < it->nx; k++)
        rh = fmax(rh, fabs(it->rt->f0[k]) / (it->rtol * fabs(it->rt->x0[k]) + it->atol));
    rh *= it->rtol / (0.8 * cbrt(it->rtol));
    return (h * rh > 1) ? 1 / rh : h;
}

/* Forward differences df/dx at the step start (x0, f0); the columns the model declares zero
 * (MODEL.zero_jacobian_column) cost no evaluation.  Whether the new Jacobian differs from the
 * one it replaces (JACOBIAN_UNCHANGED) sets how patient jacobian_policy is with slow steps: a
 * linear model's Jacobian never changes, and renewing it every SLOW_STEPS steps while its steps
 * are held back by a transient, not by the Jacobian, was a third of the CVT's evaluations. */
static int compute_jacobian(Integrator *it, double t) {
    RuntimeData *rt = it->rt;
    size_t n = it->nx;
    int unchanged = 1;
    for (size_t j = 0; j < n; j++) {
        if (MODEL.zero_jacobian_column && MODEL.zero_jacobian_column[j]) {
            for (size_t i = 0; i < n; i++) rt->jacobian[i * n + j] = 0;
            continue;
        }
        memcpy(rt->xt, rt->x0, n * sizeof(double));
        rt->xt[j] += sqrt(DBL_EPSILON) * fmax(fabs(rt->x0[j]), 1.0);
        double delta = rt->xt[j] - rt->x0[j];
        if (derivatives(it, t, rt->xt, rt->ft) != MODEL_OK) return MODEL_ERROR;
        double largest = 0, change = 0;
        for (size_t i = 0; i < n; i++) {
            double entry = (rt->ft[i] - rt->f0[i]) / delta;
            largest = fmax(largest, fmax(fabs(entry), fabs(rt->jacobian[i * n + j])));
            change = fmax(change, fabs(entry - rt->jacobian[i * n + j]));
            rt->jacobian[i * n + j] = entry;
        }
        if (!(change <= JACOBIAN_UNCHANGED * largest)) unchanged = 0;
    }
    /* (the first one, after the zeros of an instantiation or a reset, has changed) */
    rt->slow_backoff = !unchanged ? 0
                       : rt->slow_backoff < SLOW_BACKOFF_MAX ? rt->slow_backoff + 1
                                                             : SLOW_BACKOFF_MAX;
    rt->jacobian_valid = 1;
    rt->jacobian_age = 0;
    rt->w_h = 0; /* W is refactored with the new Jacobian */
    rt->count.jacobians++;
    return MODEL_OK;
}

/* df/dt at the step start (x0, f0), for every step: unlike df/dx it is not kept from an
 * earlier point.  On a stiff mode W^-1 divides the term h d df/dt of k1 by about h d |J|: for
 * x' = -lambda (x - g(t)) + g'(t), whose df/dt is about lambda g'(t), k1 is then about g' at
 * the time df/dt was taken - with a kept one, the slope of the past, an error the error test
 * holds at the tolerance only by rejecting steps and renewing the Jacobian
 * (tests/test_exporter.py: ExporterTests.ForcedStiff).  None for a model the exporter found
 * autonomous.  Where the model has symbolic directional derivatives with the time
 * (MODEL.directional), df/dt is theirs, at no evaluation: the time's seed 1, the inputs' their
 * slopes, the states' 0.  Else a forward difference, one evaluation; no difference step fits
 * every model: over sqrt(eps) of 1 s, 15 ns near t = 0, the MSL's DifferenceAmplifier
 * (nanosecond ramps, a 0.2 GHz source) rejected nearly every step down to 5e-14 s; over
 * sqrt(eps) of the step, the rounding of f failed AmplifierWithOpAmpDetailed.  The difference
 * is also taken where the symbolic df/dt is not finite (where the model itself fails just
 * after: its evaluation names what is not finite). */
static int time_derivative(Integrator *it, double t) {
    RuntimeData *rt = it->rt;
    ModelInstance *m = it->m;
    if (MODEL.autonomous && !inputs_ramp(m)) {
        memset(rt->dfdt, 0, it->nx * sizeof(double));
        return MODEL_OK;
    }
    if (MODEL.directional && !MODEL.no_output_derivatives) {
        /* the variables at (t, x0), as read_start_point kept them: the Jacobian's
         * differences may have left others */
        m->time = t;
        memcpy(m->r, rt->r_saved, MODEL.n_reals * sizeof(double));
        double *dv = time_seeds(m, 0);
        if (MODEL.directional(m, dv) != MODEL_OK) return MODEL_ERROR;
        int finite = 1;
        for (size_t i = 0; i < it->nx; i++) {
            rt->dfdt[i] = dv[MODEL.derivative_vrs[i]];
            finite = finite && isfinite(rt->dfdt[i]);
        }
        if (finite) return MODEL_OK;
        /* (not finite: the difference, whose evaluation names what is not) */
    }
    double t_plus = t + sqrt(DBL_EPSILON) * fmax(fabs(t), 1.0);
    if (derivatives(it, t_plus, rt->x0, rt->ft) != MODEL_OK) return MODEL_ERROR;
    for (size_t i = 0; i < it->nx; i++) rt->dfdt[i] = (rt->ft[i] - rt->f0[i]) / (t_plus - t);
    return MODEL_OK;
}

/* The LU factors of W = I - w_h*d*J for a step h.  Those of the last step are kept while
 * (1 - W_TOLERANCE) w_h <= h <= w_h (to rounding): a W-method is consistent with any matrix in
 * place of the Jacobian, here the Jacobian scaled by c = w_h / h >= 1.  Only c >= 1 is safe: for
 * a very stiff component the stability function of ode23s with c J instead of J tends to
 * R = 1 - 2 / (d c) + 1 / (2 (d c)^2), which is 0 for c = 1 (L-stable), -0.42 for c = 1 / 0.9,
 * but exceeds 1 (unstable) for c < 0.854.  w depends on the Jacobian and w_h only, which FMU
 * states save: after a restore it is refactored with the same w_h, bit for bit. */
static int factor_w(Integrator *it, double t, double h) {
    RuntimeData *rt = it->rt;
    size_t n = it->nx;
    if (!(h >= (1 - W_TOLERANCE) * rt->w_h && h <= (1 + 1e-9) * rt->w_h)) {
        rt->w_h = h;
        rt->w_factored = 0;
    }
    if (rt->w_factored) return MODEL_OK;
    const double hd = rt->w_h / (2 + sqrt(2.0));
    const size_t nd = rt->n_dynamic;
    for (size_t a = 0; a < nd; a++)
        for (size_t b = 0; b < nd; b++)
            rt->w[a * nd + b] = (a == b) - hd * rt->jacobian[rt->dynamic[a] * n + rt->dynamic[b]];
    rt->count.factorizations++;
    if (lu_factor(rt->w, nd, rt->pivots) != MODEL_OK) {
        rt->w_h = 0;
        model_log_error(it->m, "Rosenbrock23: singular iteration matrix at t = %.17g, h = %g", t,
                        h);
        return MODEL_ERROR;
    }
    rt->w_factored = 1;
    return MODEL_OK;
}

/* Solves W k = b in place (k holds b on entry), W = I - hd J.  With the dynamic states D first and the
 * quadratures Q (zero columns of J) last, W = [W_DD 0; -hd J_QD I]: k_D from the LU factors of
 * W_DD, then k_Q = b_Q + hd J_QD k_D.  A model whose derivatives all depend on every state has
 * D = all states, and this is the plain dense solve. */
static void solve_w(RuntimeData *rt, size_t n, double hd, double *k) {
    const size_t nd = rt->n_dynamic;
    for (size_t a = 0; a < nd; a++) rt->w_rhs[a] = k[rt->dynamic[a]];
    lu_solve(rt->w, nd, rt->pivots, rt->w_rhs);
    for (size_t q = nd; q < n; q++) {
        const double *row = rt->jacobian + rt->dynamic[q] * n;
        double sum = 0;
        for (size_t a = 0; a < nd; a++) sum += row[rt->dynamic[a]] * rt->w_rhs[a];
        k[rt->dynamic[q]] += hd * sum;
    }
    for (size_t a = 0; a < nd; a++) k[rt->dynamic[a]] = rt->w_rhs[a];
}

/* Whether component i of the defect d (stale_jacobian) is more than STALE_PART of the change
 * of f (k2) and moves the state over the step by more than the error test's scale. */
static int missed(const Integrator *it, double h, size_t i, double d) {
    const RuntimeData *rt = it->rt;
    const double scale = it->rtol * fmax(fabs(rt->x0[i]), fabs(rt->xt[i])) + it->atol;
    return fabs(rt->k3[i]) > STALE_PART * fabs(rt->k2[i]) && h * fabs(d) > scale;
}

/* Whether a Jacobian kept from an earlier point is wrong along the step, from the first stage:
 * the change of f over half the step, F1 = f(t + h/2, x0 + h/2 k1) - f0 - h/2 df/dt, is what
 * J h/2 k1 predicts, and the defect d, the difference, is what the kept Jacobian misses of it
 * (plus the curvature of f in x and t, which is of the order of the step's local error).  It is
 * stale when, in some component, d is more than STALE_PART of the change and h W^-1 d, what
 * the defect does to the step, exceeds the error test's scale: then the error estimate, which
 * assumes the exact Jacobian, cannot be trusted with the step.  (The part keeps the curvature
 * of a well-linearised f out: x' = -1e4 (x - sin 2t) + 2 cos 2t, whose f curves in t by 1e4 x
 * what its Jacobian sees, tests/test_exporter.py's ForcedStiff; W^-1 keeps out what a stiff
 * mode damps.)  The case it is for is a Jacobian that jumps with no event to renew it (noEvent,
 * or abs, sign, min, max and the tables of a library model, which do not generate events; MLS
 * 3.7.1): the lash of tests/models/ConvergenceTests.mo's ShaftBacklashKink, whose contact adds
 * a stiffness kb = 1000 while the Jacobian of the free flight is kept (slow_backoff lets a
 * Jacobian that renewals found unchanged live 96 slow steps), gave 2.7 times the error of the
 * same model with events at rtol 1e-4 and 1e-6, 3.6 times on the same physics as Modelica by
 * Example writes it.  The check costs n_states x n_dynamic products and no evaluation (a solve
 * with W for a suspect step); a Jacobian just computed is not checked (a defect there is
 * curvature, or a kink inside the step, which no Jacobian renewal mends). */
static int stale_jacobian(const Integrator *it, double h, double w_hd) {
    RuntimeData *rt = it->rt;
    const size_t n = it->nx, nd = rt->n_dynamic;
    if (rt->jacobian_age == 0) return 0;
    /* k2, k3 and k4 are free until the second stage: the change, the defect, W^-1 defect */
    int suspect = 0;
    for (size_t i = 0; i < n; i++) {
        const double *row = rt->jacobian + i * n;
        double predicted = 0;
        for (size_t a = 0; a < nd; a++) predicted += row[rt->dynamic[a]] * rt->k1[rt->dynamic[a]];
        rt->k2[i] = rt->ft[i] - rt->f0[i] - 0.5 * h * rt->dfdt[i];
        rt->k3[i] = rt->k4[i] = rt->k2[i] - 0.5 * h * predicted;
        if (missed(it, h, i, rt->k3[i])) suspect = 1;
    }
    if (!suspect) return 0; /* (|W^-1 d| is rarely above |d|: the solve only for a suspect) */
    solve_w(rt, n, w_hd, rt->k4);
    for (size_t i = 0; i < n; i++)
        if (missed(it, h, i, rt->k4[i])) return 1;
    return 0;
}

/* One step of ode23s from (t, x0, f0) to t1 = t + h: x1, f1 and *err (the error test ratio);
 * STALE_JACOBIAN, with nothing computed past the first stage, if the kept Jacobian is wrong
 * along the step (stale_jacobian). */
static int rosenbrock23(Integrator *it, double t, double h, double t1, double *err) {
    RuntimeData *rt = it->rt;
    size_t n = it->nx;
    const double d = 1 / (2 + sqrt(2.0)), e32 = 6 + sqrt(2.0), hd = h * d;

    if (factor_w(it, t, h) != MODEL_OK) return MODEL_ERROR;
    const double w_hd = rt->w_h / (2 + sqrt(2.0));
    for (size_t i = 0; i < n; i++) rt->k1[i] = rt->f0[i] + hd * rt->dfdt[i];
    solve_w(rt, n, w_hd, rt->k1);

    for (size_t i = 0; i < n; i++) rt->xt[i] = rt->x0[i] + 0.5 * h * rt->k1[i];
    if (derivatives(it, t + 0.5 * h, rt->xt, rt->ft) != MODEL_OK) return MODEL_ERROR; /* F1 */
    if (stale_jacobian(it, h, w_hd)) return STALE_JACOBIAN;
    for (size_t i = 0; i < n; i++) rt->k2[i] = rt->ft[i] - rt->k1[i];
    solve_w(rt, n, w_hd, rt->k2);
    for (size_t i = 0; i < n; i++) {
        rt->k2[i] += rt->k1[i];
        rt->x1[i] = rt->x0[i] + h * rt->k2[i];
    }
    if (derivatives(it, t1, rt->x1, rt->f1) != MODEL_OK) return MODEL_ERROR; /* F2 */

    for (size_t i = 0; i < n; i++)
        rt->k3[i] = rt->f1[i] - e32 * (rt->k2[i] - rt->ft[i]) - 2 * (rt->k1[i] - rt->f0[i]) +
                    hd * rt->dfdt[i];
    solve_w(rt, n, w_hd, rt->k3);
    for (size_t i = 0; i < n; i++) rt->k4[i] = h / 6 * (rt->k1[i] - 2 * rt->k2[i] + rt->k3[i]);
    *err = error_norm(it, rt->k4);
    return MODEL_OK;
}

/* Rodas4 (Hairer & Wanner, Solving Ordinary Differential Equations II, 2nd ed., Springer 1996,
 * section IV.7, and their code RODAS, whose coefficient set METH = 1 these are): six stages,
 * order 4 with an embedded solution of order 3, L-stable and stiffly accurate.  In the
 * transformed variables of IV.7 (no products with the Jacobian):
 *   (I - h gamma J) u_i = h gamma (f(t + c_i h, x0 + sum_j a_ij u_j) + sum_j C_ij/h u_j
 *                                  + d_i h df/dt),
 * the embedded solution x0 + sum_j a_6j u_j (a_6j = a_5j, a_65 = 1), the solution that plus
 * u_6, so that u_6 is the error estimate; it is O(h^4), hence the step-size exponent 1/4.
 * A Rosenbrock method, not a W-method: its order needs the exact Jacobian, which do_step
 * computes for every step, and W is factored for every step (factor_w_rodas4).
 * (ROS3P, Lang & Verwer 2001, was tried first: its embedded solution agrees with the solution
 * to rounding on every linear constant-coefficient problem, since gamma21 = -1 makes its first
 * two stages equal there, so its error estimate is 0 on the CVT's linear actuators and the
 * steps grow without control - docs/integrators.md.) */
#define RODAS4_GAMMA 0.25
static const double RODAS4_C[6] = {0, 0.386, 0.21, 0.63, 1, 1};
static const double RODAS4_D[6] = {0.25, -0.1043, 0.1035, -0.0362, 0, 0};
static const double RODAS4_A[6][5] = {
    {0, 0, 0, 0, 0},
    {1.544, 0, 0, 0, 0},
    {0.9466785280815826, 0.2557011698983284, 0, 0, 0},
    {3.314825187068521, 2.896124015972201, 0.9986419139977817, 0, 0},
    {1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 0},
    {1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 1}};
static const double RODAS4_CC[6][5] = {
    {0, 0, 0, 0, 0},
    {-5.6688, 0, 0, 0, 0},
    {-2.430093356833875, -0.2063599157091915, 0, 0, 0},
    {-0.1073529058151375, -9.594562251023355, -20.47028614809616, 0, 0},
    {7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160, 0},
    {8.083246795921522, -7.981132988064893, -31.52159432874371, 16.31930543123136,
     -6.058818238834054}};

/* W = I - h gamma J factored for this step (Rodas4 renews it every step); w_h = 0 afterwards
 * tells factor_w that the factors are not those of a Rosenbrock23 step. */
static int factor_w_rodas4(Integrator *it, double t, double hg) {
    RuntimeData *rt = it->rt;
    const size_t n = it->nx, nd = rt->n_dynamic;
    rt->w_h = 0;
    rt->w_factored = 0;
    for (size_t a = 0; a < nd; a++)
        for (size_t b = 0; b < nd; b++)
            rt->w[a * nd + b] = (a == b) - hg * rt->jacobian[rt->dynamic[a] * n + rt->dynamic[b]];
    rt->count.factorizations++;
    if (lu_factor(rt->w, nd, rt->pivots) != MODEL_OK) {
        model_log_error(it->m, "Rodas4: singular iteration matrix at t = %.17g, h = %g", t,
                        hg / RODAS4_GAMMA);
        return MODEL_ERROR;
    }
    return MODEL_OK;
}

/* One step of Rodas4 from (t, x0, f0) to t1 = t + h with the Jacobian and df/dt at t: x1, f1
 * and *err (the error test ratio of u_6). */
static int rodas4(Integrator *it, double t, double h, double t1, double *err) {
    RuntimeData *rt = it->rt;
    const size_t n = it->nx;
    const double hg = h * RODAS4_GAMMA;
    double *u[6] = {rt->k1, rt->k2, rt->k3, rt->k4, rt->k5, rt->k6};

    if (factor_w_rodas4(it, t, hg) != MODEL_OK) return MODEL_ERROR;
    for (int s = 0; s < 6; s++) {
        const double *f = rt->f0; /* stage 1 at (t, x0) */
        if (s > 0) {
            for (size_t i = 0; i < n; i++) {
                double x = rt->x0[i];
                for (int j = 0; j < s; j++) x += RODAS4_A[s][j] * u[j][i];
                rt->xt[i] = x;
            }
            const double ts = (RODAS4_C[s] == 1) ? t1 : t + RODAS4_C[s] * h;
            if (derivatives(it, ts, rt->xt, rt->ft) != MODEL_OK) return MODEL_ERROR;
            f = rt->ft;
        }
        for (size_t i = 0; i < n; i++) {
            double coupling = 0;
            for (int j = 0; j < s; j++) coupling += RODAS4_CC[s][j] * u[j][i];
            u[s][i] = hg * (f[i] + coupling / h + RODAS4_D[s] * h * rt->dfdt[i]);
        }
        solve_w(rt, n, hg, u[s]);
    }
    for (size_t i = 0; i < n; i++) rt->x1[i] = rt->xt[i] + u[5][i]; /* xt: stage 6's point */
    if (derivatives(it, t1, rt->x1, rt->f1) != MODEL_OK) return MODEL_ERROR;
    *err = error_norm(it, u[5]);
    return MODEL_OK;
}

/* Bogacki-Shampine: the 3rd order solution and, if err != NULL, its embedded error estimate. */
static int bogacki_shampine(Integrator *it, double t, double h, double t1, double *err) {
    RuntimeData *rt = it->rt;
    size_t n = it->nx;
    for (size_t i = 0; i < n; i++) rt->xt[i] = rt->x0[i] + 0.5 * h * rt->f0[i];
    if (derivatives(it, t + 0.5 * h, rt->xt, rt->k2) != MODEL_OK) return MODEL_ERROR;
    for (size_t i = 0; i < n; i++) rt->xt[i] = rt->x0[i] + 0.75 * h * rt->k2[i];
    if (derivatives(it, t + 0.75 * h, rt->xt, rt->k3) != MODEL_OK) return MODEL_ERROR;
    for (size_t i = 0; i < n; i++)
        rt->x1[i] =
            rt->x0[i] + h * (2.0 / 9 * rt->f0[i] + 1.0 / 3 * rt->k2[i] + 4.0 / 9 * rt->k3[i]);
    if (derivatives(it, t1, rt->x1, rt->f1) != MODEL_OK) return MODEL_ERROR;
    if (err) {
        for (size_t i = 0; i < n; i++)
            rt->k4[i] = h * (-5.0 / 72 * rt->f0[i] + 1.0 / 12 * rt->k2[i] + 1.0 / 9 * rt->k3[i] -
                             1.0 / 8 * rt->f1[i]);
        *err = error_norm(it, rt->k4);
    }
    return MODEL_OK;
}

static int runge_kutta4(Integrator *it, double t, double h, double t1) {
    RuntimeData *rt = it->rt;
    size_t n = it->nx;
    for (size_t i = 0; i < n; i++) rt->xt[i] = rt->x0[i] + 0.5 * h * rt->f0[i];
    if (derivatives(it, t + 0.5 * h, rt->xt, rt->k2) != MODEL_OK) return MODEL_ERROR;
    for (size_t i = 0; i < n; i++) rt->xt[i] = rt->x0[i] + 0.5 * h * rt->k2[i];
    if (derivatives(it, t + 0.5 * h, rt->xt, rt->k3) != MODEL_OK) return MODEL_ERROR;
    for (size_t i = 0; i < n; i++) rt->xt[i] = rt->x0[i] + h * rt->k3[i];
    if (derivatives(it, t1, rt->xt, rt->k4) != MODEL_OK) return MODEL_ERROR;
    for (size_t i = 0; i < n; i++)
        rt->x1[i] = rt->x0[i] + h / 6 * (rt->f0[i] + 2 * rt->k2[i] + 2 * rt->k3[i] + rt->k4[i]);
    return derivatives(it, t1, rt->x1, rt->f1);
}

/* The cubic Hermite interpolant of the step [t0, t1] (from x0, f0, x1, f1) at t, into xt. */
static void interpolate(Integrator *it, double t0, double t1, double t) {
    RuntimeData *rt = it->rt;
    double h = t1 - t0, s = (t - t0) / h;
    double h00 = (1 + 2 * s) * (1 - s) * (1 - s), h10 = s * (1 - s) * (1 - s);
    double h01 = s * s * (3 - 2 * s), h11 = s * s * (s - 1);
    for (size_t i = 0; i < it->nx; i++)
        rt->xt[i] = h00 * rt->x0[i] + h10 * h * rt->f0[i] + h01 * rt->x1[i] + h11 * h * rt->f1[i];
}

static int crossed(double a, double b) { return (a > 0) != (b > 0); }

/* The indicators the integrator stops at: not those of the loops' relations (model.h). */
#define STOPPING_INDICATORS (MODEL.n_event_indicators - MODEL.n_loop_indicators)

static int any_crossed(const double *za, const double *zb) {
    for (size_t k = 0; k < STOPPING_INDICATORS; k++)
        if (crossed(za[k], zb[k])) return 1;
    return 0;
}

/* Brackets the earliest sign change of the indicators in [t0, t1] (z0 at t0, z1 at t1) to
 * [ta, tb] with tb - ta <= tolerance; returns tb in *t_event and the states there in xt.
 * z0 and z1 are overwritten with the indicators at the bracket ends. */
static int locate_event(Integrator *it, double t0, double t1, double *t_event) {
    RuntimeData *rt = it->rt;
    ModelInstance *m = it->m;
    const size_t nz = MODEL.n_event_indicators;
    double *za = rt->z0, *zb = rt->z1;
    double ta = t0, tb = t1;
    double tolerance = fmax(EVENT_TIME_TOLERANCE * fmax(1.0, fabs(t1)), 4 * DBL_EPSILON * fabs(t1));
    int last_side = 0, repeats = 0;

    while (tb - ta > tolerance) {
        double tm = tb;
        if (repeats >= 2) {
            tm = 0.5 * (ta + tb);
        } else {
            for (size_t k = 0; k < STOPPING_INDICATORS; k++) /* earliest secant root */
                if (crossed(za[k], zb[k])) tm = fmin(tm, ta + (tb - ta) * za[k] / (za[k] - zb[k]));
        }
        tm = fmin(fmax(tm, ta + 0.5 * tolerance), tb - 0.5 * tolerance);

        interpolate(it, t0, t1, tm);
        if (derivatives(it, tm, rt->xt, rt->ft) != MODEL_OK) return MODEL_ERROR;
        int side = any_crossed(za, m->z) ? 1 : -1;
        if (side > 0) {
            tb = tm;
            memcpy(zb, m->z, nz * sizeof(double));
        } else {
            ta = tm;
            memcpy(za, m->z, nz * sizeof(double));
        }
        repeats = (side == last_side) ? repeats + 1 : 1;
        last_side = side;
    }
    *t_event = tb;
    interpolate(it, t0, t1, tb);
    return MODEL_OK;
}

/* After an accepted Rosenbrock23 step whose error test allows the next step to be `growth` times
 * as large; `limited`: the step was cut shorter than the error control asked for (by the
 * communication point or solver.step).
 * The error estimate of ode23s assumes the exact Jacobian: one that has become inaccurate makes
 * the estimate too large, and the steps shrink to a crawl while every one of them passes (the
 * error test never fails, so a Jacobian renewed only after rejected steps would be kept for
 * ever: VehicleCVT took 27 steps per 10 ms communication step with its Jacobian of t = 0).  The
 * step size controller settles where growth = 1, so a Jacobian from an earlier point is renewed
 * when SLOW_STEPS steps with it could not grow by SLOW_GROWTH, counted across communication
 * points; a step of full length that could grow by more than FAST_GROWTH shows that the
 * Jacobian does not hold it back and resets the count (a step cut short has a small error
 * whatever the Jacobian, and shows nothing).  Steps also stay short, with an exact Jacobian,
 * while they follow a fast transient (the response to new inputs); a renewal that finds the
 * Jacobian unchanged shows that, and the count that renews it doubles (slow_backoff, up to
 * SLOW_BACKOFF_MAX times, back to SLOW_STEPS once a renewal finds it changed). */
static void jacobian_policy(RuntimeData *rt, double growth, int limited) {
    if (rt->jacobian_age++ == 0 || (growth > FAST_GROWTH && !limited)) {
        rt->slow_steps = 0;
    } else if (growth < SLOW_GROWTH && ++rt->slow_steps >= SLOW_STEPS << rt->slow_backoff) {
        rt->jacobian_valid = 0;
        rt->slow_steps = 0;
    }
}

/* err^(1/(q+1)) for an error estimate of order q + 1 in h: the step-size factor of the error
 * control is 0.8 / this.  The 3(2) pairs estimate O(h^3), Rodas4 O(h^4). */
static double error_root(int method, double err) {
    return method == SOLVER_RODAS4 ? sqrt(sqrt(err)) : cbrt(err);
}

/* Leaves the instance at the last accepted point and reports why the step was discarded, in one
 * message with status fmi2Discard: the integrator's reason and the model error kept while it was
 * quiet (which variable is not finite, which block failed, at which time), if there was one. */
static fmi2Status discard(Integrator *it, double t, double h, const char *reason) {
    ModelInstance *m = it->m;
    RuntimeData *rt = it->rt;
    memcpy(m->r, rt->r_saved, MODEL.n_reals * sizeof(double));
    m->time = t;
    m->needs_evaluation = 1; /* indicators and conditions are re-evaluated on demand */
    rt->quiet = 0;
    log_message(m, fmi2Discard, LOG_STATUS_DISCARD,
                "fmi2DoStep: step discarded at t = %.17g (the step of h = %g from there failed): "
                "%s%s%s", t, h, reason, rt->message[0] ? ": " : "", rt->message);
    rt->message[0] = '\0';
    return fmi2Discard;
}

fmi2Status terminated_step(ModelInstance *m) {
    const RuntimeData *rt = RUNTIME(m);
    log_message(m, fmi2Discard, LOG_STATUS_DISCARD,
                "fmi2DoStep: the model called terminate() at t = %.17g: %s (the simulation ends "
                "there: fmi2GetBooleanStatus(fmi2Terminated) is true, and "
                "fmi2GetRealStatus(fmi2LastSuccessfulTime) that time)", m->time,
                MODEL.terminate_messages[rt->terminate_requested - 1]);
    return fmi2Discard;
}

/* The event iteration at an event at m->time (the states are those there), with both limits
 * of the delayed values recorded; changed: whether it changed the dynamics (event_iteration).
 * Returns fmi2Error (logged) if the iteration fails. */
static fmi2Status handle_event(ModelInstance *m, const char *kind, int *changed) {
    RuntimeData *rt = RUNTIME(m);
    log_info(m, "fmi2DoStep: %s event at t = %.17g", kind, m->time);
    rt->count.events++;
    if (record_delays(m, 1) != MODEL_OK || event_iteration(m, changed) != MODEL_OK ||
        record_delays(m, 1) != MODEL_OK) {
        log_message(m, fmi2Error, LOG_STATUS_ERROR,
                    "fmi2DoStep: the event iteration at the %s event at t = %.17g failed", kind,
                    m->time);
        return fmi2Error;
    }
    return fmi2OK;
}

/* Events without time advancing, counted across events: more than MAX_STALLED_EVENTS is
 * chattering (fmi2Error, logged). */
static int stalled(ModelInstance *m, int *stalled_events, double t_before, double t_event) {
    *stalled_events = (t_event - t_before <= 1e3 * EVENT_TIME_TOLERANCE * fmax(1.0, fabs(t_before)))
                          ? *stalled_events + 1 : 0;
    if (*stalled_events <= MAX_STALLED_EVENTS) return 0;
    model_log_error(m, "%d events without time advancing at t = %.17g (chattering)",
                    MAX_STALLED_EVENTS, t_event);
    return 1;
}

fmi2Status do_step(ModelInstance *m, double t_start, double t_end) {
    RuntimeData *rt = RUNTIME(m);
    /* the setters and fmi2SetFMUstate refuse values of the solver parameters outside their
     * ranges (fmi2_api.c) */
    const int method = m->i[MODEL.solver_method_vr];
    const double solver_step = m->r[MODEL.solver_step_vr];
    const int max_steps = m->i[MODEL.solver_max_steps_vr];
    const int fixed_step = SOLVER_IS_FIXED_STEP(method);
    Integrator it = {m, rt, MODEL.n_states, m->tolerance, m->tolerance};
    const double h_max = solver_step > 0 ? solver_step : INFINITY;
    char reason[256];

    /* fixed-step grid: n_steps equal steps, the next grid point has index k */
    double n_steps = 1, k = 1;
    if (fixed_step && solver_step > 0)
        n_steps = fmax(1.0, ceil((t_end - t_start) / solver_step - 1e-9));

    m->mode = MODE_CONTINUOUS;
    double t = t_start;
    int stalled_events = 0, rejected_in_a_row = 0, steps = 0;
    read_start_point(&it);
    if (n_steps > max_steps) {
        snprintf(reason, sizeof(reason), "solver.step divides the communication step into "
                 "%.17g steps, more than solver.maxSteps = %d", n_steps, max_steps);
        return discard(&it, t, solver_step, reason);
    }
    /* The inputs jump at communication points: the first step of a communication step meets
     * the transient they start (a CVT's actuators following a new ratio reference), which the
     * last steps of the previous one, on which the step size grew, did not.  So the first step
     * starts at most at the size the first step of the last communication step allowed;
     * starting from the grown size cost the CVT two rejected steps and a Jacobian per
     * communication step. */
    int first_step = !fixed_step;
    if (first_step && rt->h > 0 && rt->h_restart > 0) rt->h = fmin(rt->h, rt->h_restart);

    for (;;) {
        /* a time event due now (also at t_end: it belongs to this step) */
        const double t_next = next_time_event(m);
        if (time_reached(t, t_next)) {
            int changed;
            m->time = t;
            if (handle_event(m, "time", &changed) != fmi2OK) return fmi2Error;
            if (rt->terminate_requested) return terminated_step(m);
            if (stalled(m, &stalled_events, t, t)) return fmi2Error;
            if (changed) { /* the dynamics may have changed */
                rt->jacobian_valid = 0;
                rt->h = 0;
            }
            read_start_point(&it);
            continue;
        }
        if (t >= t_end) break;
        /* the step ends at the next time event at the latest */
        const double t_stop = fmin(t_end, t_next);
        const double h_min = 16 * DBL_EPSILON * fmax(fabs(t), 1.0);
        double h, target, requested = 0;
        if (++steps > max_steps) { /* tried steps, accepted or not */
            snprintf(reason, sizeof(reason), "more than solver.maxSteps = %d steps in this "
                     "communication step (too stiff a model for an explicit solver.method, or "
                     "too tight a tolerance?)", max_steps);
            return discard(&it, t, fixed_step ? t_end - t : rt->h, reason);
        }
        const double grid = (k >= n_steps) ? t_end : t_start + k * (t_end - t_start) / n_steps;
        if (fixed_step) {
            target = fmin(grid, t_stop);
            h = target - t;
        } else {
            if (rt->h <= 0) rt->h = fmax(h_min, initial_step(&it, fmin(h_max, t_end - t_start)));
            requested = rt->h;
            h = fmin(rt->h, fmax(h_max, h_min)); /* a step that advances the time */
            /* no sliver of a step before t_stop */
            if (1.1 * h >= t_stop - t && t_stop - t <= h_max) h = t_stop - t;
            target = (h == t_stop - t) ? t_stop : t + h;
        }

        /* try the step; model errors are expected now, and retried */
        double err = 0;
        int status;
        const unsigned long pieces = rt->count.piece_solves;
        rt->quiet = 1;
        rt->message[0] = '\0';
        switch (method) {
        case SOLVER_ROSENBROCK23:
            status = MODEL_OK;
            if (!rt->jacobian_valid) status = compute_jacobian(&it, t);
            if (status == MODEL_OK) status = time_derivative(&it, t);
            if (status == MODEL_OK) status = rosenbrock23(&it, t, h, target, &err);
            break;
        case SOLVER_RODAS4:
            status = compute_jacobian(&it, t);
            rt->jacobian_valid = 0; /* (a Jacobian of every step, kept for none) */
            if (status == MODEL_OK) status = time_derivative(&it, t);
            if (status == MODEL_OK) status = rodas4(&it, t, h, target, &err);
            break;
        case SOLVER_BS32_ADAPTIVE: status = bogacki_shampine(&it, t, h, target, &err); break;
        case SOLVER_BS3_FIXED: status = bogacki_shampine(&it, t, h, target, NULL); break;
        default: status = runge_kutta4(&it, t, h, target); break;
        }

        if (status == STALE_JACOBIAN) { /* tried again at the same size with a new Jacobian */
            rt->quiet = 0;
            rt->count.rejected++;
            memcpy(m->r, rt->r_saved, MODEL.n_reals * sizeof(double));
            rt->jacobian_valid = 0;
            continue;
        }
        if (status != MODEL_OK || err > 1) {
            rt->quiet = 0;
            rt->count.rejected++;
            if (fixed_step)
                return discard(&it, t, h, "the model cannot be evaluated after a fixed step "
                               "(an explicit method diverges when its step exceeds the "
                               "stability limit of the model's fastest mode: try a smaller "
                               "solver.step, or the adaptive solver.method 1 or 2)");
            memcpy(m->r, rt->r_saved, MODEL.n_reals * sizeof(double));
            if (status != MODEL_OK) {
                rt->h = 0.25 * h;
                rt->jacobian_valid = 0;
            } else {
                rt->h = h * fmax(0.2, 0.8 / error_root(method, err));
                /* the second rejection in a row with a Jacobian from an earlier point: it may be
                 * what fails (a W-method with a poor Jacobian loses its stability) */
                if (method == SOLVER_ROSENBROCK23 && ++rejected_in_a_row >= 2 &&
                    rt->jacobian_age > 0)
                    rt->jacobian_valid = 0;
            }
            if (rt->h < h_min)
                return discard(&it, t, h, status != MODEL_OK
                                           ? "the model cannot be evaluated even with the "
                                             "smallest step"
                                           : "the error test fails even with the smallest step");
            continue;
        }
        rejected_in_a_row = 0;
        /* A block went to another piece of its relations (a Schmitt trigger's output to its
         * other limit): the Jacobian is of the piece before, and the W-method's steps with it
         * barely move the states yet pass their error test (the oscillator of
         * MslNeedsTests stopped at its first switch). */
        if (rt->count.piece_solves != pieces) rt->jacobian_valid = 0;
        if (!fixed_step) { /* a step cut short by t_end or a time event does not shrink the next */
            double growth = err > 0 ? fmin(5.0, 0.8 / error_root(method, err)) : 5.0;
            rt->h = (target == t_stop) ? fmax(h * growth, rt->h) : h * growth;
            if (first_step) rt->h_restart = h * growth;
            first_step = 0;
            if (method == SOLVER_ROSENBROCK23)
                jacobian_policy(rt, growth, h < 0.9 * requested);
        }

        rt->count.steps++;
        memcpy(rt->z1, m->z, MODEL.n_event_indicators * sizeof(double));
        if (!any_crossed(rt->z0, rt->z1)) {
            rt->quiet = 0;
            t = target;
            if (target == grid) k += fixed_step;
            stalled_events = 0;
            if (record_delays(m, 0) != MODEL_OK) return fmi2Error; /* logged */
            read_start_point(&it);
            continue;
        }

        double t_event;
        int located = locate_event(&it, t, target, &t_event);
        if (located == MODEL_OK && MODEL.n_delays > 0) /* the values just before the event */
            located = derivatives(&it, t_event, rt->xt, rt->ft);
        rt->quiet = 0;
        if (located != MODEL_OK)
            return discard(&it, t, target - t, "the model cannot be evaluated while locating a "
                                               "state event");
        for (size_t i = 0; i < it.nx; i++) m->r[MODEL.state_vrs[i]] = rt->xt[i];
        m->time = t_event;
        if (handle_event(m, "state", NULL) != fmi2OK) return fmi2Error;
        if (rt->terminate_requested) return terminated_step(m);
        if (stalled(m, &stalled_events, t, t_event)) return fmi2Error;
        rt->jacobian_valid = 0; /* the dynamics may have changed */
        rt->h = 0;
        if (t_event >= target && target == grid) k += fixed_step;
        t = t_event;
        read_start_point(&it);
    }
    m->time = t_end;
    log_info(m, "fmi2DoStep: at t = %.17g: %lu steps, %lu rejected, %lu evaluations, %lu "
             "Jacobians, %lu factorizations, %lu events since the start; linear blocks: %lu "
             "solves, %lu factorizations", t_end, rt->count.steps,
             rt->count.rejected, rt->count.evaluations, rt->count.jacobians,
             rt->count.factorizations, rt->count.events, rt->count.linear_solves,
             rt->count.linear_factorizations);
    return fmi2OK;
}
