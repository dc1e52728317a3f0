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
 * Workspace (m->newton_work, n * (n + 6) doubles): Jacobian n*n, f, f_trial, dx, x_trial,
 * x_guess. */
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

int solve_nonlinear(ModelInstance *m, const char *description, size_t n, double *x,
                    const double *nominal, const char *const *names, ResidualFunction residual) {
    if (too_large(m, "nonlinear", description, n)) return MODEL_ERROR;
    double *jacobian = m->newton_work;
    double *f = jacobian + n * n, *f_trial = f + n, *dx = f_trial + n, *x_trial = dx + n;
    double *x_guess = x_trial + n;
    int *pivots = RUNTIME(m)->newton_pivots;
    const char *reason = "no convergence";
    int iteration = 0;

    memcpy(x_guess, x, n * sizeof(double));
    double norm = residual_norm(m, residual, x, f, n);
    if (!isfinite(norm)) {
        reason = "the residual is not finite at the initial guess";
        goto failed;
    }

    int fresh = 0, refresh = 1, at_x = 1; /* at_x: the residual was last evaluated at x */
    double previous_correction = INFINITY, fresh_correction = INFINITY;
    while (norm > 0) {
        if (++iteration > NEWTON_MAX_ITERATIONS) goto failed;

        if (refresh) { /* forward differences, one column per unknown */
            for (size_t j = 0; j < n; j++) {
                memcpy(x_trial, x, n * sizeof(double));
                x_trial[j] += sqrt(DBL_EPSILON) * fmax(fabs(x[j]), nominal_of(nominal, j));
                double delta = x_trial[j] - x[j]; /* the step actually representable */
                if (!isfinite(residual_norm(m, residual, x_trial, f_trial, n))) {
                    reason = "the residual is not finite near the iterate";
                    goto failed;
                }
                for (size_t i = 0; i < n; i++) jacobian[i * n + j] = (f_trial[i] - f[i]) / delta;
            }
            if (lu_factor(jacobian, n, pivots) != MODEL_OK) {
                reason = "singular Jacobian";
                goto failed;
            }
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
                correction > CHORD_CONTRACTION * fresh_correction)
                break;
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
            if (correction <= NEWTON_NOISE_TOLERANCE) break;
            reason = "the residual does not decrease along the Newton direction";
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

failed:;
    char why[200];
    snprintf(why, sizeof(why), "%s (residual norm %g after %d iterations)", reason, norm,
             iteration);
    report_failure(m, "nonlinear", description, n, x, names, why);
    /* never leave NaNs from a failed iterate behind as the next initial guess */
    memcpy(x, x_guess, n * sizeof(double));
    residual(m, x, f);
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
