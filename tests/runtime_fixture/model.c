/* A hand-written model.c in the form the exporter prints, to test the runtime on its own.
 *
 *   model RuntimeFixture
 *     parameter Real k = 1, threshold = 0.5, xmin = -1, g = 9.81, e = 0.7, b = 0;
 *     final parameter Real mk = -k;
 *     input Real u(start = 0, min = -10, max = 10);
 *     Real x(start = 1, fixed = true), h(start = 1, fixed = true), v(start = 0, fixed = true);
 *     output Real y = x + u, s = sqrt(x - xmin);
 *     output Integer above = if u > 0.5 then 1 else 0;
 *     Real w(start = 0.5), v1, v2, lin_calls;  // w^2 + w = x + b;  3 v1 + v2 = x, v1 - v2 = 1
 *     discrete Real t_low(start = -1), t_bounce(start = -1);
 *     Integer count(start = 0), bounces(start = 0);
 *     Boolean low = x < threshold;
 *   equation
 *     der(x) = mk * x;  der(h) = v;  der(v) = -g;
 *     when low then count = pre(count) + 1; t_low = time; end when;
 *     when h < 0 then reinit(v, -e * pre(v)); bounces = pre(bounces) + 1; t_bounce = time;
 *     end when;
 *   end RuntimeFixture;
 *
 * lin_calls counts the residual calls of the last solve of the linear block (a test checks that
 * a linear block costs one Jacobian).  b < -1/4 - x leaves w^2 + w = x + b without a real root,
 * for the test of a Newton failure.  xmin > x makes s = sqrt(x - xmin) NaN. */
#include <math.h>
#include "model.h"

enum { X, DER_X, H, DER_H, V, DER_V, K, THRESHOLD, XMIN, G, E, MK, U, Y, S, W, V1, V2,
       LIN_CALLS, T_LOW, T_BOUNCE, SOLVER_STEP, B, N_REALS };
enum { COUNT, BOUNCES, ABOVE, SOLVER_METHOD, SOLVER_MAX_STEPS, N_INTEGERS };
enum { LOW, N_BOOLEANS };

static const fmi2ValueReference state_vrs[] = {X, H, V};
static const fmi2ValueReference derivative_vrs[] = {DER_X, DER_H, DER_V};

static const char *const real_names[] = {
    "x", "der(x)", "h", "der(h)", "v", "der(v)", "k", "threshold", "xmin", "g", "e", "mk",
    "u", "y", "s", "w", "v1", "v2", "lin_calls", "t_low", "t_bounce", "solver.step", "b"};
static const char *const integer_names[] = {"count", "bounces", "above", "solver.method",
                                            "solver.maxSteps"};
static const char *const boolean_names[] = {"low"};

/* the ranges of the Reals: u has min = -10 and max = 10, no other one has a range */
#define NO ((double)INFINITY)
static const double real_min[N_REALS] = {
    /* x der h der v der k thr xmin g e mk */ -NO, -NO, -NO, -NO, -NO, -NO, -NO, -NO, -NO, -NO,
    -NO, -NO,
    /* u */ -10,
    /* y s w v1 v2 lc tl tb step b */ -NO, -NO, -NO, -NO, -NO, -NO, -NO, -NO, -NO, -NO};
static const double real_max[N_REALS] = {
    NO, NO, NO, NO, NO, NO, NO, NO, NO, NO, NO, NO, /* u */ 10, NO, NO, NO, NO, NO, NO, NO, NO,
    NO, NO};

static void set_start_values(ModelInstance *m) {
    double *r = m->r;
    r[X] = 1;
    r[H] = 1;
    r[V] = 0;
    r[K] = 1;
    r[THRESHOLD] = 0.5;
    r[XMIN] = -1;
    r[G] = 9.81;
    r[E] = 0.7;
    r[U] = 0;
    r[W] = 0.5;
    r[T_LOW] = -1;
    r[T_BOUNCE] = -1;
    r[SOLVER_STEP] = 1e-3;
    r[B] = 0;
    m->i[COUNT] = 0;
    m->i[BOUNCES] = 0;
    m->i[SOLVER_METHOD] = SOLVER_ROSENBROCK23;
    m->i[SOLVER_MAX_STEPS] = 100000;
    m->b[LOW] = 0;
}

static int calculate_parameters(ModelInstance *m) {
    m->r[MK] = -m->r[K];
    return MODEL_OK;
}

static int residual_w(ModelInstance *m, const double *x, double *res) {
    m->r[W] = x[0];
    res[0] = x[0] * x[0] + x[0] - m->r[X] - m->r[B];
    return MODEL_OK;
}

static int residual_v(ModelInstance *m, const double *x, double *res) {
    m->r[V1] = x[0];
    m->r[V2] = x[1];
    m->r[LIN_CALLS] += 1;
    res[0] = 3 * x[0] + x[1] - m->r[X];
    res[1] = x[0] - x[1] - 1;
    return MODEL_OK;
}

static int evaluate(ModelInstance *m) {
    double *r = m->r;
    r[DER_X] = r[MK] * r[X];
    r[DER_H] = r[V];
    r[DER_V] = -r[G];
    r[Y] = r[X] + r[U];
    r[S] = sqrt(r[X] - r[XMIN]);

    static const char *const w_names[] = {"w"};
    static const double w_nominal[] = {1};
    double w[1] = {r[W]};
    if (solve_nonlinear(m, "w^2 + w = x + b", 1, w, w_nominal, w_names, residual_w, 0, 0) != MODEL_OK)
        return MODEL_ERROR;

    static const char *const v_names[] = {"v1", "v2"};
    static const double v_nominal[] = {1, 1};
    double v[2] = {r[V1], r[V2]};
    r[LIN_CALLS] = 0;
    if (solve_nonlinear(m, "3 v1 + v2 = x, v1 - v2 = 1", 2, v, v_nominal, v_names,
                        residual_v, 0, 0) != MODEL_OK)
        return MODEL_ERROR;

    m->b[LOW] = rel_lt(m, 0, r[X], r[THRESHOLD]);
    m->cond[0] = m->b[LOW];
    m->cond[1] = rel_lt(m, 1, r[H], 0);
    m->i[ABOVE] = rel_gt(m, 2, r[U], 0.5) ? 1 : 0;
    return MODEL_OK;
}

static int initialize(ModelInstance *m) {
    return evaluate(m); /* all states are fixed: the initial equations are the equations */
}

static int fire_when_clauses(ModelInstance *m) {
    if (m->cond[0] && !m->pre_cond[0]) {
        m->i[COUNT] = m->pre_i[COUNT] + 1;
        m->r[T_LOW] = m->time;
    }
    if (m->cond[1] && !m->pre_cond[1]) {
        m->r[V] = -m->r[E] * m->pre_r[V];
        m->i[BOUNCES] = m->pre_i[BOUNCES] + 1;
        m->r[T_BOUNCE] = m->time;
    }
    return MODEL_OK;
}

const ModelDefinition MODEL = {
    .guid = "{8c4e810f-3df3-4a00-8276-176fa3c9f000}",
    .n_reals = N_REALS,
    .n_integers = N_INTEGERS,
    .n_booleans = N_BOOLEANS,
    .n_states = 3,
    .state_vrs = state_vrs,
    .derivative_vrs = derivative_vrs,
    .n_event_indicators = 3,
    .n_when_conditions = 2,
    .max_block_size = 2,
    /*            x der h der v der k thr xmin g e mk u y s w v1 v2 lc tl tb step b */
    .real_kinds = "sdsdsdpppppcioollllxxpp",
    .integer_kinds = "xxopp",
    .boolean_kinds = "x",
    .real_names = real_names,
    .integer_names = integer_names,
    .boolean_names = boolean_names,
    .real_min = real_min,
    .real_max = real_max,
    .solver_method_vr = SOLVER_METHOD,
    .solver_step_vr = SOLVER_STEP,
    .solver_max_steps_vr = SOLVER_MAX_STEPS,
    .set_start_values = set_start_values,
    .calculate_parameters = calculate_parameters,
    .initialize = initialize,
    .evaluate = evaluate,
    .fire_when_clauses = fire_when_clauses,
};
