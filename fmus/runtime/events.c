/* events.c - relations, model evaluation and the event iteration.
 *
 * Relations are "frozen" between events (MODE_CONTINUOUS): they return the value stored at the
 * last event and only update their event indicator z, whose sign change the integrator (ours in
 * cosimulation.c, or the importer's for Model Exchange) locates.  At an event (MODE_EVENT) they
 * are computed from their operands.
 *
 * z > 0 exactly when the relation is true.  At equality, where lhs - rhs is 0, z is one rounding
 * unit on the side of the relation's value (negative for < and >, positive for <= and >=): an
 * indicator that is never exactly zero makes every root an importer reports, the point where the
 * sign has changed, a point where the relation has changed.  (With z = 0 there, CVode may stop
 * exactly at x == 0.5 for x < 0.5, where the relation is still false, and never see the crossing
 * again.) */
#include <float.h>
#include <math.h>
#include <string.h>
#include "runtime.h"

#define MAX_EVENT_ITERATIONS 100

/* difference: lhs - rhs oriented so that it is positive when the relation is true */
static int relation(ModelInstance *m, size_t k, double difference, double lhs, double rhs,
                    int value) {
    if (k >= MODEL.n_event_indicators) { /* a bug in model.c: never write past z and rel */
        model_log_error(m, "relation %zu does not exist (the model has %zu event indicators)", k,
                        MODEL.n_event_indicators);
        return value;
    }
    if (difference == 0) {
        double unit = fmax(DBL_EPSILON * fmax(fabs(lhs), fabs(rhs)), DBL_MIN);
        difference = value ? unit : -unit;
    }
    m->z[k] = difference;
    if (m->mode == MODE_EVENT) m->rel[k] = value;
    return m->rel[k];
}

int rel_gt(ModelInstance *m, size_t k, double lhs, double rhs) {
    return relation(m, k, lhs - rhs, lhs, rhs, lhs > rhs);
}

int rel_ge(ModelInstance *m, size_t k, double lhs, double rhs) {
    return relation(m, k, lhs - rhs, lhs, rhs, lhs >= rhs);
}

int rel_lt(ModelInstance *m, size_t k, double lhs, double rhs) {
    return relation(m, k, rhs - lhs, lhs, rhs, lhs < rhs);
}

int rel_le(ModelInstance *m, size_t k, double lhs, double rhs) {
    return relation(m, k, rhs - lhs, lhs, rhs, lhs <= rhs);
}

/* States, derivatives and outputs must be finite: a NaN would otherwise travel silently into
 * the importer's solver or into the connected FMUs. */
static int check_finite(ModelInstance *m) {
    const RuntimeData *rt = RUNTIME(m);
    for (size_t k = 0; k < rt->n_checked; k++) {
        fmi2ValueReference vr = rt->checked[k];
        if (!isfinite(m->r[vr])) {
            model_log_error(m, "%s = %g is not finite at t = %.17g", MODEL.real_names[vr],
                            m->r[vr], m->time);
            return MODEL_ERROR;
        }
    }
    return MODEL_OK;
}

int evaluate_model(ModelInstance *m) {
    RuntimeData *rt = RUNTIME(m);
    rt->count.evaluations++;
    if (rt->parameters_changed) {
        if (MODEL.calculate_parameters(m) != MODEL_OK) return MODEL_ERROR;
        rt->parameters_changed = 0;
    }
    if (MODEL.evaluate(m) != MODEL_OK || check_finite(m) != MODEL_OK) return MODEL_ERROR;
    m->needs_evaluation = 0;
    return MODEL_OK;
}

/* pre() of the discrete variables and of the when-conditions is what the previous event
 * iteration (or the initialisation) ended with.  It is saved then, and not at the start of the
 * next iteration, because in Model Exchange the importer may evaluate the model in event mode
 * (fmi2GetReal) before fmi2NewDiscreteStates: that evaluation already sees the new relations. */
static void save_discrete_pre(ModelInstance *m) {
    for (size_t vr = 0; vr < MODEL.n_reals; vr++)
        if (MODEL.real_kinds[vr] == 'x') m->pre_r[vr] = m->r[vr];
    memcpy(m->pre_i, m->i, MODEL.n_integers * sizeof(int));
    memcpy(m->pre_b, m->b, MODEL.n_booleans * sizeof(int));
    memcpy(m->pre_cond, m->cond, MODEL.n_when_conditions * sizeof(int));
}

void start_values_set(ModelInstance *m) {
    memcpy(m->pre_r, m->r, MODEL.n_reals * sizeof(double));
    memcpy(m->pre_i, m->i, MODEL.n_integers * sizeof(int));
    memcpy(m->pre_b, m->b, MODEL.n_booleans * sizeof(int));
}

int initialize_model(ModelInstance *m) {
    /* pre() of a variable during initialisation is its start value (again in MODEL.initialize
     * for start values computed from parameters) */
    start_values_set(m);
    m->mode = MODE_EVENT;
    RUNTIME(m)->parameters_changed = 0;
    if (MODEL.calculate_parameters(m) != MODEL_OK || MODEL.initialize(m) != MODEL_OK ||
        check_finite(m) != MODEL_OK)
        return MODEL_ERROR;
    /* pre_cond = cond: no when-clause fires at the start merely because its condition is true */
    save_discrete_pre(m);
    m->needs_evaluation = 0;
    return MODEL_OK;
}

int event_iteration_step(ModelInstance *m, int *changed, int *states_changed) {
    /* pre() of a continuous variable is its left limit at this instant (reinit(v, pre(v))) */
    for (size_t vr = 0; vr < MODEL.n_reals; vr++)
        if (MODEL.real_kinds[vr] != 'x') m->pre_r[vr] = m->r[vr];

    m->mode = MODE_EVENT;
    int status = evaluate_model(m);
    if (status == MODEL_OK) status = MODEL.fire_when_clauses(m);
    m->mode = MODE_CONTINUOUS;
    if (status != MODEL_OK) return MODEL_ERROR;

    *states_changed = 0;
    for (size_t k = 0; k < MODEL.n_states; k++) {
        fmi2ValueReference vr = MODEL.state_vrs[k];
        if (m->r[vr] != m->pre_r[vr]) *states_changed = 1; /* reinit() */
    }
    *changed = *states_changed;
    for (size_t vr = 0; vr < MODEL.n_reals && !*changed; vr++)
        if (MODEL.real_kinds[vr] == 'x' && m->r[vr] != m->pre_r[vr]) *changed = 1;
    for (size_t vr = 0; vr < MODEL.n_integers && !*changed; vr++)
        if (m->i[vr] != m->pre_i[vr]) *changed = 1;
    for (size_t vr = 0; vr < MODEL.n_booleans && !*changed; vr++)
        if (m->b[vr] != m->pre_b[vr]) *changed = 1;
    save_discrete_pre(m);

    /* the continuous variables were computed with the old discrete values */
    if (*changed) m->needs_evaluation = 1;
    return MODEL_OK;
}

int event_iteration(ModelInstance *m, int *changed_any) {
    RuntimeData *rt = RUNTIME(m);
    const size_t nz = MODEL.n_event_indicators;
    memcpy(rt->rel_saved, m->rel, nz * sizeof(int));
    int any = rt->parameters_changed;
    for (int k = 0; k < MAX_EVENT_ITERATIONS; k++) {
        int changed, states_changed;
        if (event_iteration_step(m, &changed, &states_changed) != MODEL_OK) return MODEL_ERROR;
        any |= changed;
        if (!changed) {
            if (changed_any)
                *changed_any = any || memcmp(rt->rel_saved, m->rel, nz * sizeof(int)) != 0;
            return MODEL_OK;
        }
    }
    model_log_error(m, "event iteration does not converge at t = %.17g (%d iterations)", m->time,
                    MAX_EVENT_ITERATIONS);
    return MODEL_ERROR;
}
