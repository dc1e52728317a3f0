/* newton.c - the algebraic blocks: solve_nonlinear, damped Newton with a finite-difference
 * Jacobian, and solve_linear, one LU solve with the exporter's symbolic Jacobian for the blocks it
 * has proven linear.
 *
 * Convergence is judged on the scaled Newton correction, which unlike the residual has the units
 * of the unknowns: converged when |dx_i| <= NEWTON_TOLERANCE * max(|x_i|, nominal_i) for all i;
 * that last correction is then applied too (one more residual call, which leaves the model's
 * variables at the solution), so linear blocks are solved to rounding error.  The tolerance is
 * tight because variables computed explicitly from the unknowns of a torn block can amplify
 * their error by orders of magnitude.
 * The Jacobian (forward differences) is kept while the corrections shrink by at least
 * CHORD_CONTRACTION per step and the residual decreases: a linear block, whose finite-difference
 * Jacobian is exact to ~1e-8, converges with one Jacobian in at most n + 4 residual calls.
 * A step that does not decrease the 2-norm of the residual is halved (up to NEWTON_MAX_HALVINGS
 * times) after a fresh Jacobian: as far as 2^-40 of the step, because a limiter's linear region
 * can be that narrow against it (MSL's IdealizedOpAmpLimited: 2 mV of an 8 V step from one
 * limit to the other, which 2^-10 still jumps across).  When a fresh Jacobian no longer reduces the correction, or
 * the residual cannot be reduced any more, the iterate is accepted if the correction is below
 * NEWTON_NOISE_TOLERANCE: the residual is then at its rounding floor (an ill-conditioned block).
 *
 * Where Newton fails even so, the block is solved on each smooth piece of its residual
 * (solve_on_pieces), up to NEWTON_MAX_HELD_RELATIONS relations without an event.  At an event
 * of Model Exchange, where those relations get the values they keep until the next one
 * (events.c: loop_gt ...), a solution on their boundary gives way to one of another piece
 * off it, if there is one: the boundary is where the piece the importer came on ended.
 *
 * Workspace (m->newton_work, n * (n + 6) doubles): Jacobian n*n, f, f_trial, dx, x_trial,
 * x_guess, x_best. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "runtime.h"

#define NEWTON_MAX_ITERATIONS 50
#define NEWTON_MAX_HALVINGS 40
#define NEWTON_TOLERANCE 1e-12
#define NEWTON_NOISE_TOLERANCE 1e-6
#define CHORD_CONTRACTION 0.25
#define NEWTON_MAX_HELD_RELATIONS 8
#define RELATION_BOUNDARY 1e-8 /* |difference| <= this * (|lhs| + |rhs|): on the boundary */

static double nominal_of(const double *nominal, size_t i) {
    return (nominal && nominal[i] != 0) ? fabs(nominal[i]) : 1.0;
}

/* max_i |dx_i| / max(|x_i|, nominal_i) */
static double scaled_norm(const double *dx, const double *x, const double *nominal, size_t n) {
    double result = 0;
    for (size_t i = 0; i < n; i++) {
        double scale = fmax(fabs(x[i]), nominal_of(nominal, i));
        result = fmax(result, fabs(dx[i]) / scale);
    }
    return result;
}

/* The 2-norm of the residual, or infinity if the residual function failed or is not finite. */
static double residual_norm(ModelInstance *m, ResidualFunction residual, const double *x,
                            double *f, size_t n) {
    if (residual(m, x, f) != MODEL_OK) return INFINITY;
    double sum = 0;
    for (size_t i = 0; i < n; i++) sum += f[i] * f[i];
    return isfinite(sum) ? sqrt(sum) : INFINITY;
}

/* Logs "<kind> block <description> failed at t = ...: <reason>; unknowns: <name> = <value>, ..."
 * (reason says why, and after how many iterations). */
static void report_failure(ModelInstance *m, const char *kind, const char *description, size_t n,
                           const double *x, const char *const *names, const char *reason) {
    char unknowns[600] = "";
    size_t used = 0;
    for (size_t i = 0; i < n && used < sizeof(unknowns); i++) {
        int written = snprintf(unknowns + used, sizeof(unknowns) - used, "%s%s = %g",
                               i ? ", " : "", names ? names[i] : "?", x[i]);
        if (written < 0) break;
        used += (size_t)written;
    }
    model_log_error(m, "%s block %s failed at t = %.17g: %s; unknowns: %s", kind, description,
                    m->time, reason, unknowns);
}

static int too_large(ModelInstance *m, const char *kind, const char *description, size_t n) {
    if (n <= MODEL.max_block_size) return 0;
    model_log_error(m, "%s block %s has %zu unknowns, more than max_block_size = %zu", kind,
                    description, n, MODEL.max_block_size);
    return 1;
}

/* The Jacobian at x (residual f there) by one-sided differences, forward (side 1) or backward
 * (side -1), one column per unknown, LU-factored in place in the workspace.  Returns MODEL_OK,
 * or MODEL_ERROR with *reason. */
static int factored_jacobian(ModelInstance *m, size_t n, const double *x, const double *f,
                             const double *nominal, ResidualFunction residual, double side,
                             const char **reason) {
    double *jacobian = m->newton_work, *f_trial = jacobian + n * n + n;
    double *x_trial = f_trial + 2 * n;
    for (size_t j = 0; j < n; j++) {
        memcpy(x_trial, x, n * sizeof(double));
        x_trial[j] += side * sqrt(DBL_EPSILON) * fmax(fabs(x[j]), nominal_of(nominal, j));
        double delta = x_trial[j] - x[j]; /* the step actually representable */
        if (!isfinite(residual_norm(m, residual, x_trial, f_trial, n))) {
            *reason = "the residual is not finite near the iterate";
            return MODEL_ERROR;
        }
        for (size_t i = 0; i < n; i++) jacobian[i * n + j] = (f_trial[i] - f[i]) / delta;
    }
    if (lu_factor(jacobian, n, RUNTIME(m)->newton_pivots) != MODEL_OK) {
        *reason = "singular Jacobian";
        return MODEL_ERROR;
    }
    return MODEL_OK;
}

/* Newton's correction at x is below NEWTON_NOISE_TOLERANCE but the residual does not decrease:
 * whether x is at the residual's rounding floor (the correction from the backward differences
 * is as small) or on a kink of a piecewise residual, where the derivative on the other side
 * points elsewhere (a limiter at its limit: the correction from inside its linear region is
 * tiny, the root is on the other limit).  Leaves the backward differences' factored Jacobian
 * and correction in the workspace (Jacobian and dx), from which Newton goes on at a kink. */
static int at_rounding_floor(ModelInstance *m, size_t n, const double *x, const double *f,
                             const double *nominal, ResidualFunction residual) {
    const char *reason;
    double *dx = m->newton_work + n * n + 2 * n;
    if (factored_jacobian(m, n, x, f, nominal, residual, -1, &reason) != MODEL_OK) return 0;
    for (size_t i = 0; i < n; i++) dx[i] = -f[i];
    lu_solve(m->newton_work, n, RUNTIME(m)->newton_pivots, dx);
    return scaled_norm(dx, x, nominal, n) <= NEWTON_NOISE_TOLERANCE;
}

/* Damped Newton from x (above).  Returns MODEL_OK with x the solution and the model's variables
 * at it, or MODEL_ERROR with *reason, the residual's norm and the iterations taken. */
static int newton(ModelInstance *m, size_t n, double *x, const double *nominal,
                  ResidualFunction residual, const char **reason, double *norm_out,
                  int *iterations) {
    double *jacobian = m->newton_work;
    double *f = jacobian + n * n, *f_trial = f + n, *dx = f_trial + n, *x_trial = dx + n;
    int *pivots = RUNTIME(m)->newton_pivots;
    int iteration = 0;

    *reason = "no convergence";
    double norm = residual_norm(m, residual, x, f, n);
    if (!isfinite(norm)) {
        *reason = "the residual is not finite at the initial guess";
        goto failed;
    }
    int fresh = 0, refresh = 1, at_x = 1; /* at_x: the residual was last evaluated at x */
    double previous_correction = INFINITY, fresh_correction = INFINITY;
    while (norm > 0) {
        if (++iteration > NEWTON_MAX_ITERATIONS) goto failed;

        if (refresh) {
            if (factored_jacobian(m, n, x, f, nominal, residual, 1, reason) != MODEL_OK)
                goto failed;
            fresh = 1;
            refresh = 0;
            at_x = 0;
        }
        for (size_t i = 0; i < n; i++) dx[i] = -f[i];
        lu_solve(jacobian, n, pivots, dx);
        double correction = scaled_norm(dx, x, nominal, n);
        if (correction <= NEWTON_TOLERANCE) { /* small enough to be reliable: apply it */
            for (size_t i = 0; i < n; i++) x[i] += dx[i];
            at_x = 0;
            break;
        }
        if (fresh) { /* two new Jacobians in a row that do not help: the rounding floor */
            if (correction <= NEWTON_NOISE_TOLERANCE &&
                correction > CHORD_CONTRACTION * fresh_correction) {
                if (at_rounding_floor(m, n, x, f, nominal, residual)) break;
                correction = scaled_norm(dx, x, nominal, n); /* a kink: from its other side */
            }
            fresh_correction = correction;
        }

        /* damped step: halve it until the residual decreases */
        double lambda = 1, trial_norm = INFINITY;
        for (int halving = 0; halving <= NEWTON_MAX_HALVINGS; halving++, lambda *= 0.5) {
            for (size_t i = 0; i < n; i++) x_trial[i] = x[i] + lambda * dx[i];
            trial_norm = residual_norm(m, residual, x_trial, f_trial, n);
            if (trial_norm < norm || !fresh) break; /* an old Jacobian is renewed first */
        }
        if (!(trial_norm < norm)) {
            at_x = 0;
            if (!fresh) {
                refresh = 1;
                continue;
            }
            if (correction <= NEWTON_NOISE_TOLERANCE && at_rounding_floor(m, n, x, f, nominal,
                                                                          residual))
                break;
            *reason = "the residual does not decrease along the Newton direction";
            goto failed;
        }
        memcpy(x, x_trial, n * sizeof(double));
        memcpy(f, f_trial, n * sizeof(double));
        norm = trial_norm;
        at_x = 1;
        refresh = correction > CHORD_CONTRACTION * previous_correction;
        previous_correction = correction;
        fresh = 0;
    }
    if (!at_x) residual(m, x, f); /* leave the model's variables at the solution */
    return MODEL_OK;

failed:
    *norm_out = norm;
    *iterations = iteration;
    return MODEL_ERROR;
}

/* Evaluates the block's residual at x afresh and returns whether one of its loop relations
 * evaluated there (events.c: loop_gt ...) is on its boundary. */
static int on_a_boundary(ModelInstance *m, size_t n, const double *x, ResidualFunction residual,
                         size_t first_relation, size_t n_relations) {
    RuntimeData *rt = RUNTIME(m);
    for (size_t k = first_relation; k < first_relation + n_relations; k++)
        rt->relation_difference[k] = NAN; /* (a relation in a branch not taken stays NaN) */
    residual(m, x, m->newton_work + n * n);
    for (size_t k = first_relation; k < first_relation + n_relations; k++)
        if (fabs(rt->relation_difference[k]) <= RELATION_BOUNDARY * rt->relation_scale[k])
            return 1;
    return 0;
}

/* Newton failed from the guess: the block is tried on each smooth piece of its residual, with
 * its n_relations relations without an event held at each combination of values.  A piece's
 * solution counts only where Newton with the relations free converges from it (so it solves
 * the model's equations, on a piece that is consistent with it); of those, the one nearest the
 * guess is taken: where a circuit with hysteresis has several, the one it is closest to (and
 * where the guess's branch has ended, as when a Schmitt trigger switches, the only one).
 * off_boundary: only a solution none of whose relations is on its boundary counts.
 * Returns MODEL_OK with x that solution and the model's variables at it, else MODEL_ERROR. */
static int solve_on_pieces(ModelInstance *m, size_t n, double *x, const double *x_guess,
                           double *x_best, const double *nominal, ResidualFunction residual,
                           size_t first_relation, size_t n_relations, int off_boundary) {
    unsigned char *held = m->held_relations + first_relation;
    const char *reason;
    double norm, best = INFINITY;
    int iterations;
    for (unsigned long pieces = 1ul << n_relations, piece = 0; piece < pieces; piece++) {
        for (size_t k = 0; k < n_relations; k++) held[k] = (unsigned char)(1 + ((piece >> k) & 1));
        memcpy(x, x_guess, n * sizeof(double));
        int solved = newton(m, n, x, nominal, residual, &reason, &norm, &iterations);
        memset(held, 0, n_relations);
        if (solved != MODEL_OK ||
            newton(m, n, x, nominal, residual, &reason, &norm, &iterations) != MODEL_OK ||
            (off_boundary && on_a_boundary(m, n, x, residual, first_relation, n_relations)))
            continue;
        double *dx = m->newton_work + n * n + 2 * n; /* (free after newton()) */
        for (size_t i = 0; i < n; i++) dx[i] = x[i] - x_guess[i];
        double distance = scaled_norm(dx, x_guess, nominal, n); /* scaled as corrections are */
        if (distance < best) {
            best = distance;
            memcpy(x_best, x, n * sizeof(double));
        }
    }
    if (!(best < INFINITY)) return MODEL_ERROR;
    memcpy(x, x_best, n * sizeof(double));
    residual(m, x, m->newton_work + n * n); /* leave the model's variables at the solution */
    RUNTIME(m)->count.piece_solves++;
    return MODEL_OK;
}

/* Whether a block may be solved on another piece of its relations than Newton from the guess
 * reaches: not between the steps of an importer's integrator in Model Exchange, where the
 * relations keep the piece of the last event (events.c: loop_gt ...) and the trial points
 * would each choose another (before the events, OpAmps.SignalGenerator was 29.9 V off with
 * fmpy's CVode, and no message); there the block fails, as an error. */
static int may_change_piece(const ModelInstance *m) {
    return !(m->type == fmi2ModelExchange && m->fmi_state == STATE_CONTINUOUS_TIME_MODE);
}

/* An event of Model Exchange after the initialisation, where the loops' relations take the
 * values they keep until the next one (events.c: loop_gt ...). */
static int at_an_importers_event(const ModelInstance *m) {
    return m->type == fmi2ModelExchange && m->fmi_state == STATE_EVENT_MODE;
}

int solve_nonlinear(ModelInstance *m, const char *description, size_t n, double *x,
                    const double *nominal, const char *const *names, ResidualFunction residual,
                    size_t first_relation, size_t n_relations) {
    if (too_large(m, "nonlinear", description, n)) return MODEL_ERROR;
    double *x_guess = m->newton_work + n * n + 4 * n, *x_best = x_guess + n;
    const char *reason;
    double norm;
    int iterations;

    memcpy(x_guess, x, n * sizeof(double));
    if (newton(m, n, x, nominal, residual, &reason, &norm, &iterations) == MODEL_OK) {
        if (n_relations && n_relations <= NEWTON_MAX_HELD_RELATIONS &&
            at_an_importers_event(m) &&
            on_a_boundary(m, n, x, residual, first_relation, n_relations)) {
            /* where the piece the integrator came on ends (a Schmitt trigger's fold), the
             * solution there is on the boundary of its relations, and the one after it is
             * another piece's: the importer would go on on the boundary's other side, the
             * unstable branch, without an event to stop it (v_out past its limit) */
            memcpy(x_guess, x, n * sizeof(double));
            if (solve_on_pieces(m, n, x, x_guess, x_best, nominal, residual, first_relation,
                                n_relations, 1) != MODEL_OK) {
                memcpy(x, x_guess, n * sizeof(double));
                residual(m, x, m->newton_work + n * n);
            }
        }
        return MODEL_OK;
    }
    const int change = may_change_piece(m);
    int pieces = change && n_relations > 0 && n_relations <= NEWTON_MAX_HELD_RELATIONS;
    if (pieces && solve_on_pieces(m, n, x, x_guess, x_best, nominal, residual, first_relation,
                                  n_relations, 0) == MODEL_OK)
        return MODEL_OK;
    char why[300];
    snprintf(why, sizeof(why), "%s (residual norm %g after %d iterations)%s", reason, norm,
             iterations, pieces ? "; nor on any piece of its relations without an event"
                      : !n_relations ? ""
                      : !change ? "; in Model Exchange's continuous-time mode not tried on the other "
                                  "pieces of its relations without an event"
                                : "; too many relations without an event to try its pieces");
    report_failure(m, "nonlinear", description, n, x, names, why);
    /* never leave NaNs from a failed iterate behind as the next initial guess */
    memcpy(x, x_guess, n * sizeof(double));
    residual(m, x, m->newton_work + n * n);
    return MODEL_ERROR;
}

int solve_linear(ModelInstance *m, size_t slot, const char *description, size_t n, double *x,
                 const char *const *names, ResidualFunction residual, JacobianFunction jacobian) {
    if (too_large(m, "linear", description, n)) return MODEL_ERROR;
    RuntimeData *rt = RUNTIME(m);
    if (slot >= MODEL.n_linear_blocks || MODEL.linear_block_sizes[slot] != n) {
        model_log_error(m, "linear block %s: slot %zu of %zu linear blocks does not hold %zu "
                        "unknowns", description, slot, MODEL.n_linear_blocks, n);
        return MODEL_ERROR;
    }
    double *a = m->newton_work, *f = a + n * n, *x_guess = f + n;
    double *kept = rt->linear_cache + rt->linear_offsets[slot], *lu = kept + n * n;
    int *pivots = rt->linear_pivots + rt->linear_pivot_offsets[slot];
    const char *reason;

    memcpy(x_guess, x, n * sizeof(double));
    if (!isfinite(residual_norm(m, residual, x, f, n))) {
        reason = "the residual is not finite at the initial guess";
        goto failed;
    }
    if (jacobian(m, a) != MODEL_OK) {
        reason = "the Jacobian could not be evaluated";
        goto failed;
    }
    rt->count.linear_solves++;
    if (!rt->linear_factored[slot] || memcmp(a, kept, n * n * sizeof(double)) != 0) {
        rt->count.linear_factorizations++;
        rt->linear_factored[slot] = 0;
        memcpy(kept, a, n * n * sizeof(double));
        memcpy(lu, a, n * n * sizeof(double));
        if (lu_factor(lu, n, pivots) != MODEL_OK) {
            reason = "singular (or not finite) Jacobian";
            goto failed;
        }
        rt->linear_factored[slot] = 1;
    }
    lu_solve(lu, n, pivots, f); /* the correction from the guess to the solution, negated */
    for (size_t i = 0; i < n; i++) x[i] -= f[i];
    if (!isfinite(residual_norm(m, residual, x, f, n))) {
        reason = "the residual is not finite at the solution";
        goto failed;
    }
    return MODEL_OK;

failed:
    report_failure(m, "linear", description, n, x, names, reason);
    memcpy(x, x_guess, n * sizeof(double));
    residual(m, x, f);
    return MODEL_ERROR;
}

void mixed_trials_begin(ModelInstance *m) {
    RuntimeData *rt = RUNTIME(m);
    if (rt->trying++ == 0) rt->trial_message[0] = '\0';
}

void mixed_trials_end(ModelInstance *m) {
    RUNTIME(m)->trying--;
}

void mixed_search_failed(ModelInstance *m, const char *description, const char *decided) {
    RuntimeData *rt = RUNTIME(m);
    model_log_error(m, "mixed block %s: no combination of %s gives Reals that are solvable and "
                    "give those values again, at t = %.17g%s%s", description, decided, m->time,
                    rt->trial_message[0] ? "; the first try: " : "", rt->trial_message);
}

unsigned mixed_changes(unsigned a, unsigned b) {
    unsigned count = 0;
    for (unsigned bits = a ^ b; bits; bits &= bits - 1) count++;
    return count;
}
