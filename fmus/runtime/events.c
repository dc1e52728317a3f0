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
 * again.)
 *
 * Time events need no indicator: a relation of time with a threshold that changes only at
 * events (time_ge ...) and a sample (sample_tick) tell the runtime when they change next
 * (next_time_event), and the integrators step to that time.  At an event after the
 * initialisation a time relation takes the value it has just after the event time (time > T
 * is true at T: its event is at T, and the value at T itself would leave it false there, to
 * change an instant later); during the initialisation its plain value.  A sample is true in the
 * event iterations at its instants start + j*interval, computed from j with one rounding
 * (fma), so that the instants do not drift however many there are; once the event iteration at
 * an instant has converged, the sample moves on to its next instant, and one more iteration,
 * with the sample false, follows (its when-clauses see it fall before it rises again). */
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

/* loop_gt ... (model.h): difference > 0 where the relation holds */
static int loop_relation(ModelInstance *m, size_t piece, size_t k, double difference, double lhs,
                         double rhs, int value) {
    RuntimeData *rt = RUNTIME(m);
    rt->relation_difference[piece] = difference;
    rt->relation_scale[piece] = fabs(lhs) + fabs(rhs);
    if (m->held_relations[piece]) return m->held_relations[piece] - 1;
    const int kept = relation(m, k, difference, lhs, rhs, value);
    return m->type == fmi2ModelExchange && m->mode != MODE_EVENT ? kept : value;
}

int loop_gt(ModelInstance *m, size_t piece, size_t k, double lhs, double rhs) {
    return loop_relation(m, piece, k, lhs - rhs, lhs, rhs, lhs > rhs);
}

int loop_ge(ModelInstance *m, size_t piece, size_t k, double lhs, double rhs) {
    return loop_relation(m, piece, k, lhs - rhs, lhs, rhs, lhs >= rhs);
}

int loop_lt(ModelInstance *m, size_t piece, size_t k, double lhs, double rhs) {
    return loop_relation(m, piece, k, rhs - lhs, lhs, rhs, lhs < rhs);
}

int loop_le(ModelInstance *m, size_t piece, size_t k, double lhs, double rhs) {
    return loop_relation(m, piece, k, rhs - lhs, lhs, rhs, lhs <= rhs);
}

int time_reached(double t, double T) {
    return t >= T - TIME_EVENT_TOLERANCE * fmax(1.0, fabs(T));
}

/* rising: the relation is time > threshold or time >= threshold (false before, true after);
 * exact: its value at the initialisation */
static int time_relation(ModelInstance *m, size_t k, double time, double threshold, int rising,
                         int exact) {
    RuntimeData *rt = RUNTIME(m);
    if (k >= MODEL.n_time_events) { /* a bug in model.c: never write past the arrays */
        model_log_error(m, "time event %zu does not exist (the model has %zu)", k,
                        MODEL.n_time_events);
        rt->service_failed = 1;
        return 0;
    }
    if (m->mode == MODE_EVENT) {
        int after = time_reached(time, threshold); /* just after an event at the threshold */
        rt->threshold[k] = threshold;
        rt->time_value[k] = m->is_initial ? exact : (rising ? after : !after);
        rt->time_pending[k] = !after; /* it changes at the threshold, still to come */
    }
    return rt->time_value[k];
}

int time_gt(ModelInstance *m, size_t k, double time, double threshold) {
    return time_relation(m, k, time, threshold, 1, time > threshold);
}

int time_ge(ModelInstance *m, size_t k, double time, double threshold) {
    return time_relation(m, k, time, threshold, 1, time >= threshold);
}

int time_lt(ModelInstance *m, size_t k, double time, double threshold) {
    return time_relation(m, k, time, threshold, 0, time < threshold);
}

int time_le(ModelInstance *m, size_t k, double time, double threshold) {
    return time_relation(m, k, time, threshold, 0, time <= threshold);
}

/* The instant j of a sample: start + j*interval with one rounding. */
static double sample_instant(const RuntimeData *rt, size_t k, double j) {
    return fma(j, rt->sample_interval[k], rt->sample_start[k]);
}

/* The first instant j >= 0 of sample k not reached at time t (strictly after t). */
static double instant_after(const RuntimeData *rt, size_t k, double t) {
    double j = fmax(0.0, floor((t - rt->sample_start[k]) / rt->sample_interval[k]));
    while (j > 0 && !time_reached(t, sample_instant(rt, k, j - 1))) j--;
    while (time_reached(t, sample_instant(rt, k, j))) j++;
    return j;
}

int sample_tick(ModelInstance *m, size_t k, double start, double interval) {
    RuntimeData *rt = RUNTIME(m);
    if (k >= MODEL.n_samples || !(interval > 0) || !isfinite(interval) || !isfinite(start)) {
        if (k >= MODEL.n_samples)
            model_log_error(m, "sample %zu does not exist (the model has %zu)", k,
                            MODEL.n_samples);
        else
            model_log_error(m, "sample(start = %g, interval = %g) at t = %.17g: the interval "
                            "must be positive and both finite", start, interval, m->time);
        rt->service_failed = 1;
        return 0;
    }
    if (m->mode != MODE_EVENT) return 0;
    rt->sample_start[k] = start;
    rt->sample_interval[k] = interval;
    if (m->is_initial) { /* the first instant at or after the start time comes next */
        double j = instant_after(rt, k, m->time);
        rt->sample_next[k] = (j > 0 && sample_instant(rt, k, j - 1) >= m->time) ? j - 1 : j;
        return 0;
    }
    return time_reached(m->time, sample_instant(rt, k, rt->sample_next[k]));
}

/* After an event iteration has converged: the samples whose instant it was move on to their
 * next.  Returns whether one did (its value falls: one more iteration).  A time relation whose
 * threshold has come is no longer pending: it has been evaluated, or it is in a branch not
 * taken (where it is evaluated afresh at the event that takes the branch). */
static int advance_time_events(ModelInstance *m) {
    RuntimeData *rt = RUNTIME(m);
    int advanced = 0;
    for (size_t k = 0; k < MODEL.n_time_events; k++)
        if (rt->time_pending[k] && time_reached(m->time, rt->threshold[k]))
            rt->time_pending[k] = 0;
    for (size_t k = 0; k < MODEL.n_samples; k++) {
        if (rt->sample_interval[k] > 0 &&
            time_reached(m->time, sample_instant(rt, k, rt->sample_next[k]))) {
            rt->sample_next[k] = fmax(rt->sample_next[k] + 1, instant_after(rt, k, m->time));
            advanced = 1;
        }
    }
    return advanced;
}

double next_time_event(ModelInstance *m) {
    const RuntimeData *rt = RUNTIME(m);
    double next = INFINITY;
    for (size_t k = 0; k < MODEL.n_time_events; k++)
        if (rt->time_pending[k]) next = fmin(next, rt->threshold[k]);
    for (size_t k = 0; k < MODEL.n_samples; k++)
        if (rt->sample_interval[k] > 0)
            next = fmin(next, sample_instant(rt, k, rt->sample_next[k]));
    return next;
}

int when_edge(ModelInstance *m, size_t k, int condition) {
    if (k >= MODEL.n_when_conditions) {
        model_log_error(m, "when-condition %zu does not exist (the model has %zu)", k,
                        MODEL.n_when_conditions);
        RUNTIME(m)->service_failed = 1;
        return 0;
    }
    m->cond[k] = condition != 0;
    /* not while the initialisation is solved (MLS 8.6: no when-statement is active there), but
     * one whose condition reads initial() in the event iteration that ends it, as a
     * when-equation's does */
    const int active = !m->is_initial ||
        (RUNTIME(m)->initial_event && MODEL.initial_conditions && MODEL.initial_conditions[k]);
    return m->mode == MODE_EVENT && active && m->cond[k] && !m->pre_cond[k];
}

int assertion_failed(ModelInstance *m, size_t k) {
    RuntimeData *rt = RUNTIME(m);
    if (k >= MODEL.n_assertions) {
        model_log_error(m, "assertion %zu does not exist", k);
        return MODEL_ERROR;
    }
    const ModelAssertion *a = &MODEL.assertions[k];
    if (!a->warning) {
        model_log_error(m, "%s: assert failed at t = %.17g: %s", a->where, m->time, a->message);
        return MODEL_ERROR;
    }
    if (!rt->assertion_warned[k]) {
        rt->assertion_warned[k] = 1;
        log_message(m, fmi2Warning, LOG_STATUS_WARNING, "%s: assert (level warning) at t = "
                    "%.17g: %s (not reported again)", a->where, m->time, a->message);
    }
    return MODEL_OK;
}

void request_terminate(ModelInstance *m, size_t k) {
    RuntimeData *rt = RUNTIME(m);
    if (k >= MODEL.n_terminate_messages) {
        model_log_error(m, "terminate message %zu does not exist", k);
        rt->service_failed = 1;
        return;
    }
    if (!rt->terminate_requested) {
        rt->terminate_requested = (int)k + 1;
        log_message(m, fmi2OK, LOG_TERMINATE, "terminate() at t = %.17g: %s", m->time,
                    MODEL.terminate_messages[k]);
    }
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

/* A generated function's status, failed also if a runtime service it called (sample_tick,
 * delayed, request_terminate) failed. */
static int checked(ModelInstance *m, int status) {
    RuntimeData *rt = RUNTIME(m);
    if (rt->service_failed) status = MODEL_ERROR;
    rt->service_failed = 0;
    return status;
}

int inputs_ramp(const ModelInstance *m) {
    const RuntimeData *rt = RUNTIME(m);
    for (size_t k = 0; k < rt->n_inputs; k++)
        if (rt->input_slope[k] != 0) return 1;
    return 0;
}

double *time_seeds(ModelInstance *m, int along_states) {
    const RuntimeData *rt = RUNTIME(m);
    double *dv = rt->seeds;
    memset(dv, 0, (MODEL.n_reals + 1) * sizeof(double));
    if (along_states)
        for (size_t j = 0; j < MODEL.n_states; j++)
            dv[MODEL.state_vrs[j]] = m->r[MODEL.derivative_vrs[j]];
    for (size_t k = 0; k < rt->n_inputs; k++) dv[rt->input_vrs[k]] = rt->input_slope[k];
    dv[MODEL.n_reals] = 1;
    return dv;
}

/* The inputs that ramp over the step at m->time (first order: what fmi2SetRealInputDerivatives
 * gives); the others keep what fmi2SetReal set. */
static void ramp_inputs(ModelInstance *m) {
    const RuntimeData *rt = RUNTIME(m);
    for (size_t k = 0; k < rt->n_inputs; k++)
        if (rt->input_slope[k] != 0)
            m->r[rt->input_vrs[k]] =
                rt->input_base[k] + rt->input_slope[k] * (m->time - rt->input_time[k]);
}

int evaluate_model(ModelInstance *m) {
    RuntimeData *rt = RUNTIME(m);
    rt->count.evaluations++;
    ramp_inputs(m);
    if (rt->parameters_changed) {
        if (MODEL.calculate_parameters(m) != MODEL_OK) return MODEL_ERROR;
        rt->parameters_changed = 0;
    }
    if (checked(m, MODEL.evaluate(m)) != MODEL_OK || check_finite(m) != MODEL_OK)
        return MODEL_ERROR;
    m->needs_evaluation = 0;
    return MODEL_OK;
}

/* pre() of the discrete variables and of the when-conditions is what the previous event
 * iteration (or the initialisation) ended with.  It is saved then, and not at the start of the
 * next iteration, because in Model Exchange the importer may evaluate the model in event mode
 * (fmi2GetReal) before fmi2NewDiscreteStates: that evaluation already sees the new relations.
 * The pre() values it replaces are kept as before_* (model.h): change() and edge() of a
 * variable that a when-clause assigns see in them what it was before that clause fired. */
static void save_discrete_pre(ModelInstance *m) {
    const RuntimeData *rt = RUNTIME(m);
    for (size_t k = 0; k < rt->n_discrete_reals; k++) {
        fmi2ValueReference vr = rt->discrete_reals[k];
        m->before_r[vr] = m->pre_r[vr];
        m->pre_r[vr] = m->r[vr];
    }
    memcpy(m->before_i, m->pre_i, MODEL.n_integers * sizeof(int));
    memcpy(m->before_b, m->pre_b, MODEL.n_booleans * sizeof(int));
    memcpy(m->pre_i, m->i, MODEL.n_integers * sizeof(int));
    memcpy(m->pre_b, m->b, MODEL.n_booleans * sizeof(int));
    memcpy(m->pre_cond, m->cond, MODEL.n_when_conditions * sizeof(int));
}

void start_values_set(ModelInstance *m) {
    memcpy(m->pre_r, m->r, MODEL.n_reals * sizeof(double));
    memcpy(m->pre_i, m->i, MODEL.n_integers * sizeof(int));
    memcpy(m->pre_b, m->b, MODEL.n_booleans * sizeof(int));
    memcpy(m->before_r, m->r, MODEL.n_reals * sizeof(double));
    memcpy(m->before_i, m->i, MODEL.n_integers * sizeof(int));
    memcpy(m->before_b, m->b, MODEL.n_booleans * sizeof(int));
}

int initialize_model(ModelInstance *m) {
    /* pre() of a variable during initialisation is its start value (again in MODEL.initialize
     * for start values computed from parameters) */
    start_values_set(m);
    m->mode = MODE_EVENT;
    m->is_initial = 1;
    RUNTIME(m)->parameters_changed = 0;
    RUNTIME(m)->terminate_requested = 0; /* the initialisation is done afresh */
    if (MODEL.calculate_parameters(m) != MODEL_OK) return MODEL_ERROR;
    if (MODEL.uses_homotopy) {
        /* MLS 3.7.4.4: the simplified model first; its continuous Reals are where the actual
         * one's solve starts (pre() still holds the start values: the discrete variables go
         * back to them).  Where the simplified one fails, the actual one starts as it would
         * without it, from the start values */
        RuntimeData *rt = RUNTIME(m);
        const int quiet = rt->quiet;
        rt->quiet = 1;   /* a failure of the simplified model is no error of the FMU */
        m->is_homotopy = 1;
        const int simplified = MODEL.initialize(m) == MODEL_OK && check_finite(m) == MODEL_OK;
        m->is_homotopy = 0;
        rt->quiet = quiet;
        if (!simplified) {
            log_info(m, "homotopy: the initialization of the simplified model failed (%s); the "
                     "actual model is solved from the start values", rt->message);
            memcpy(m->r, m->pre_r, MODEL.n_reals * sizeof(double));
        }
        rt->message[0] = '\0';
        for (size_t k = 0; k < rt->n_discrete_reals; k++)
            m->r[rt->discrete_reals[k]] = m->pre_r[rt->discrete_reals[k]];
        memcpy(m->i, m->pre_i, MODEL.n_integers * sizeof(int));
        memcpy(m->b, m->pre_b, MODEL.n_booleans * sizeof(int));
    }
    if (checked(m, MODEL.initialize(m)) != MODEL_OK || check_finite(m) != MODEL_OK)
        return MODEL_ERROR;
    /* pre_cond = cond: no when-clause fires at the start merely because its condition is true */
    save_discrete_pre(m);
    m->needs_evaluation = 0;
    if (!MODEL.initial_conditions) return MODEL_OK;
    /* but one whose condition reads initial() does (MLS 8.6): initial() was false before, and
     * the event iteration of the initialisation fires it */
    for (size_t k = 0; k < MODEL.n_when_conditions; k++)
        if (MODEL.initial_conditions[k]) m->pre_cond[k] = 0;
    RUNTIME(m)->initial_event = 1;
    const int status = event_iteration(m, NULL);
    RUNTIME(m)->initial_event = 0;
    return status;
}

int event_iteration_step(ModelInstance *m, int *changed, int *states_changed) {
    const RuntimeData *rt = RUNTIME(m);
    /* pre() of a continuous variable is its left limit at this instant (reinit(v, pre(v))):
     * every Real but the discrete ones (in ascending order), copied in the runs between them */
    size_t from = 0;
    for (size_t k = 0; k <= rt->n_discrete_reals; k++) {
        size_t to = k < rt->n_discrete_reals ? rt->discrete_reals[k] : MODEL.n_reals;
        if (to > from) memcpy(m->pre_r + from, m->r + from, (to - from) * sizeof(double));
        from = to + 1;
    }

    m->mode = MODE_EVENT;
    int status = evaluate_model(m);
    if (status == MODEL_OK) status = checked(m, MODEL.fire_when_clauses(m));
    m->mode = MODE_CONTINUOUS;
    if (status != MODEL_OK) return MODEL_ERROR;

    *states_changed = 0;
    for (size_t k = 0; k < MODEL.n_states; k++) {
        fmi2ValueReference vr = MODEL.state_vrs[k];
        if (m->r[vr] != m->pre_r[vr]) *states_changed = 1; /* reinit() */
    }
    *changed = *states_changed;
    for (size_t k = 0; k < rt->n_discrete_reals && !*changed; k++)
        if (m->r[rt->discrete_reals[k]] != m->pre_r[rt->discrete_reals[k]]) *changed = 1;
    for (size_t vr = 0; vr < MODEL.n_integers && !*changed; vr++)
        if (m->i[vr] != m->pre_i[vr]) *changed = 1;
    for (size_t vr = 0; vr < MODEL.n_booleans && !*changed; vr++)
        if (m->b[vr] != m->pre_b[vr]) *changed = 1;
    save_discrete_pre(m);
    /* converged: the time events of this instant are done (a sample falls: iterate again) */
    if (!*changed && !m->is_initial && advance_time_events(m)) *changed = 1;

    /* the continuous variables were computed with the old discrete values */
    if (*changed) m->needs_evaluation = 1;
    return MODEL_OK;
}

int event_iteration(ModelInstance *m, int *changed_any) {
    RuntimeData *rt = RUNTIME(m);
    const size_t nz = MODEL.n_event_indicators, nt = MODEL.n_time_events;
    memcpy(rt->rel_saved, m->rel, nz * sizeof(int));
    memcpy(rt->time_value_saved, rt->time_value, nt * sizeof(int));
    int any = rt->parameters_changed;
    for (int k = 0; k < MAX_EVENT_ITERATIONS; k++) {
        int changed, states_changed;
        if (event_iteration_step(m, &changed, &states_changed) != MODEL_OK) return MODEL_ERROR;
        any |= changed;
        if (!changed) {
            if (changed_any)
                *changed_any = any || memcmp(rt->rel_saved, m->rel, nz * sizeof(int)) != 0 ||
                               memcmp(rt->time_value_saved, rt->time_value, nt * sizeof(int));
            return MODEL_OK;
        }
    }
    model_log_error(m, "event iteration does not converge at t = %.17g (%d iterations)", m->time,
                    MAX_EVENT_ITERATIONS);
    return MODEL_ERROR;
}
