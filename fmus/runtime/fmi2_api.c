/* fmi2_api.c - the FMI 2.0 API for Model Exchange and Co-Simulation, and its state machine.
 *
 * Every function first checks that it may be called in the instance's state (the tables of the
 * FMI 2.0.x standard, sections 3.2.3 and 4.2.4, as in the Reference FMUs).  A call in the wrong
 * state, with an invalid value reference, a NULL argument or a value the FMU refuses (a Real
 * that is not finite, a time that is not finite or beyond MAX_TIME, a communication point that
 * is not the FMU's time, a step past stopTime, a solver parameter out of its range, an FMU state
 * that this instance cannot have saved) returns fmi2Error, logs what was wrong and leaves the
 * instance as it was.  A parameter set outside its min/max is refused with fmi2Discard (the
 * strategy FMI 2.0 gives for an FMU that checks min/max); any other variable set outside them
 * (an input driven there by a master, a start value) is used, with one warning per variable.
 * A failure of the model itself (a Newton block, a NaN, an event iteration) puts the instance
 * into the error state, from which only the getters (with the values as they were at the
 * error), fmi2Reset, fmi2SetFMUstate and fmi2FreeInstance lead on.
 *
 * Evaluation is lazy: the setters only mark the instance, the getters evaluate when needed. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "runtime.h"

#define UNUSED(x) (void)(x)

#define ALL_STATES                                                                             \
    (STATE_INSTANTIATED | STATE_INITIALIZATION_MODE | STATE_EVENT_MODE |                      \
     STATE_CONTINUOUS_TIME_MODE | STATE_STEP_COMPLETE | STATE_STEP_FAILED | STATE_TERMINATED | \
     STATE_ERROR)
#define GETTER_STATES (ALL_STATES & ~STATE_INSTANTIATED)
#define ANY_TYPE (-1)

/* ---- the state machine ---- */

static const char *state_name(int state) {
    switch (state) {
    case STATE_INSTANTIATED: return "instantiated";
    case STATE_INITIALIZATION_MODE: return "initializationMode";
    case STATE_EVENT_MODE: return "eventMode";
    case STATE_CONTINUOUS_TIME_MODE: return "continuousTimeMode";
    case STATE_STEP_COMPLETE: return "stepComplete";
    case STATE_STEP_FAILED: return "stepFailed";
    case STATE_TERMINATED: return "terminated";
    default: return "error";
    }
}

static int allowed(ModelInstance *m, const char *function, int states, int type) {
    if (!m) return 0;
    if (type != ANY_TYPE && (int)m->type != type) {
        log_message(m, fmi2Error, LOG_STATUS_ERROR, "%s: not allowed in %s", function,
                    m->type == fmi2ModelExchange ? "Model Exchange" : "Co-Simulation");
        return 0;
    }
    if (!(m->fmi_state & states)) {
        log_message(m, fmi2Error, LOG_STATUS_ERROR, "%s: not allowed in state %s", function,
                    state_name(m->fmi_state));
        return 0;
    }
    return 1;
}

#define CHECK(function, states, type)                                 \
    ModelInstance *m = (ModelInstance *)c;                            \
    if (!allowed(m, function, states, type)) return fmi2Error

static int null_argument(ModelInstance *m, const char *function, const char *name,
                         const void *pointer) {
    if (pointer) return 0;
    log_message(m, fmi2Error, LOG_STATUS_ERROR, "%s: %s is NULL", function, name);
    return 1;
}

static fmi2Status wrong_size(ModelInstance *m, const char *function, const char *name,
                             size_t given, size_t expected) {
    log_message(m, fmi2Error, LOG_STATUS_ERROR, "%s: %s = %zu, but the model has %zu", function,
                name, given, expected);
    return fmi2Error;
}

static fmi2Status model_failed(ModelInstance *m) {
    m->fmi_state = STATE_ERROR;
    return fmi2Error;
}

/* ---- times and solver parameters the FMU refuses ---- */

/* Beyond MAX_TIME the spacing of doubles exceeds 1e-7 s and events are located only to
 * 1e-12 |t| = 1 ms (cosimulation.c): such a time is a mistake, not a simulation. */
#define MAX_TIME 1e9
/* A communication point may differ from the FMU's time, and a step may end past stopTime, by
 * the rounding of the importer's time arithmetic: TIME_TOLERANCE * max(1, |t|), absolute below
 * 1 s and relative above (1e-5 s at t = 1e7 s). */
#define TIME_TOLERANCE 1e-12
#define STRINGIFY(x) #x
#define TEXT(x) STRINGIFY(x)

static double time_tolerance(double t) { return TIME_TOLERANCE * fmax(1.0, fabs(t)); }

/* Why t is not a time the FMU accepts (NULL: it is). */
static const char *time_problem(double t) {
    if (!isfinite(t)) return "not finite";
    return fabs(t) > MAX_TIME ? "beyond the times the FMU accepts, |t| <= " TEXT(MAX_TIME) " s"
                              : NULL;
}

static int valid_time(ModelInstance *m, const char *function, const char *name, double t) {
    const char *problem = time_problem(t);
    if (problem)
        log_message(m, fmi2Error, LOG_STATUS_ERROR, "%s: %s = %.17g is %s", function, name, t,
                    problem);
    return problem == NULL;
}

/* Why a value of a solver parameter is refused (NULL: it is not). */
static const char *solver_method_problem(int method) {
    return (method >= SOLVER_METHOD_FIRST && method <= SOLVER_METHOD_LAST)
               ? NULL
               : "is not one of " SOLVER_METHOD_CHOICES;
}

static const char *solver_step_problem(double step) {
    if (!isfinite(step)) return "is not finite";
    if (step < 0) return "is negative (0: one step per communication step)";
    if (step > 0 && step < SOLVER_STEP_MIN)
        return "is below the smallest step, " SOLVER_STEP_MIN_TEXT " s (0: one step per "
               "communication step)";
    return NULL;
}

static const char *solver_max_steps_problem(int max_steps) {
    return max_steps >= SOLVER_MAX_STEPS_MIN ? NULL : "is not at least " TEXT(SOLVER_MAX_STEPS_MIN);
}

/* The first solver parameter in r and i that the runtime refuses, described in buffer; NULL:
 * none (the start values of model.c, and those of an FMU state, are checked with it). */
static const char *solver_parameters_problem(const double *r, const int *i, char *buffer,
                                             size_t size) {
    const fmi2ValueReference method = MODEL.solver_method_vr, step = MODEL.solver_step_vr,
                             max_steps = MODEL.solver_max_steps_vr;
    const char *problem;
    if ((problem = solver_method_problem(i[method])))
        snprintf(buffer, size, "%s = %d %s", MODEL.integer_names[method], i[method], problem);
    else if ((problem = solver_step_problem(r[step])))
        snprintf(buffer, size, "%s = %g %s", MODEL.real_names[step], r[step], problem);
    else if ((problem = solver_max_steps_problem(i[max_steps])))
        snprintf(buffer, size, "%s = %d %s", MODEL.integer_names[max_steps], i[max_steps],
                 problem);
    return problem ? buffer : NULL;
}

/* Brings the variables up to date after fmi2Set*, fmi2SetTime, fmi2SetContinuousStates, for a
 * get (or fmi2DoStep) in `function`.  In the error state the variables keep the values they had
 * when the error occurred: FMI 2.0 allows the getters there for diagnosis, and evaluating again
 * would only fail again. */
static fmi2Status update(ModelInstance *m, const char *function) {
    if (!m->needs_evaluation || m->fmi_state == STATE_ERROR) return fmi2OK;
    int status;
    switch (m->fmi_state) {
    case STATE_INITIALIZATION_MODE: status = initialize_model(m); break;
    case STATE_STEP_COMPLETE: { /* new inputs or parameters at a communication point: an event */
        /* Rosenbrock23 keeps its Jacobian across a change of continuous inputs (it is a
         * W-method, and renews a Jacobian that has become inaccurate), not across a change of
         * the dynamics */
        int changed = 1;
        status = record_delays(m, 1); /* both limits of what the new inputs change */
        if (status == MODEL_OK) status = event_iteration(m, &changed);
        if (status == MODEL_OK) status = record_delays(m, 1);
        if (changed) RUNTIME(m)->jacobian_valid = 0;
        break;
    }
    case STATE_EVENT_MODE:
        m->mode = MODE_EVENT;
        status = evaluate_model(m);
        break;
    case STATE_CONTINUOUS_TIME_MODE: {
        /* between events the importer can retry with a smaller step (FMI 2.0, 2.1.3
         * fmi2Discard): the model's message is logged with that status, not as an error */
        RuntimeData *rt = RUNTIME(m);
        m->mode = MODE_CONTINUOUS;
        rt->quiet = 1;
        rt->message[0] = '\0';
        status = evaluate_model(m);
        rt->quiet = 0;
        if (status == MODEL_OK) return fmi2OK;
        log_message(m, fmi2Discard, LOG_STATUS_DISCARD,
                    "%s: %s (discarded: the importer may retry with a smaller step)", function,
                    rt->message);
        rt->message[0] = '\0';
        return fmi2Discard;
    }
    default:
        m->mode = MODE_CONTINUOUS;
        status = evaluate_model(m);
        break;
    }
    return status == MODEL_OK ? fmi2OK : model_failed(m);
}

/* ---- instances ---- */

/* The next count elements of size bytes in a block; blocks hold doubles first, then ints. */
static void *carve(char **cursor, size_t count, size_t size) {
    void *p = *cursor;
    *cursor += count * size;
    return p;
}

/* External objects: each is made by calculate_parameters() and destroyed here (at a reset and
 * when the instance is freed) or when it is made again. */
static void destroy_objects(ModelInstance *m) {
    for (size_t k = 0; m->objects && k < MODEL.n_objects; k++)
        if (m->objects[k]) {
            MODEL.destroy_object(m, k);
            m->objects[k] = NULL;
        }
}

void replace_object(ModelInstance *m, size_t k, void *object) {
    if (m->objects[k]) MODEL.destroy_object(m, k);
    m->objects[k] = object;
}

static void reset_instance(ModelInstance *m) {
    RuntimeData *rt = RUNTIME(m);
    memset(rt->persistent, 0, rt->persistent_size);
    for (size_t k = 0; k < MODEL.n_time_events; k++) rt->threshold[k] = NAN; /* none yet */
    /* An indicator no evaluation has written yet (its relation skipped by && or ?:) is that of a
     * false relation at equality, never exactly zero: CVode deactivates a root function that
     * is 0 where it starts, and one that becomes nonzero later is reactivated at its new value,
     * so that the crossing it then makes is never seen (MSL Translational.Examples.Friction in
     * Model Exchange: no event once the mass starts to slide). */
    for (size_t k = 0; k < MODEL.n_event_indicators; k++) m->z[k] = -DBL_MIN;
    m->time = 0;
    m->mode = MODE_CONTINUOUS;
    m->tolerance = DEFAULT_TOLERANCE;
    m->stop_time = 0;
    m->stop_time_defined = 0;
    m->fmi_state = STATE_INSTANTIATED;
    m->needs_evaluation = 1;
    rt->h = 0;
    rt->jacobian_valid = 0;
    rt->jacobian_age = 0;
    rt->slow_steps = 0;
    rt->slow_backoff = 0;
    rt->h_restart = 0;
    rt->w_h = 0;
    rt->w_factored = 0;
    rt->parameters_changed = 1;
    rt->states_changed = 0;
    rt->terminate_requested = 0;
    rt->quiet = 0;
    rt->message[0] = '\0';
    rt->service_failed = 0;
    m->is_initial = 0;
    m->is_terminal = 0;
    memset(&rt->count, 0, sizeof(rt->count));
    memset(rt->range_warned, 0, MODEL.n_reals + MODEL.n_integers);
    memset(rt->assertion_warned, 0, MODEL.n_assertions);
    destroy_objects(m); /* made again from the parameters by the next initialisation */
    MODEL.set_start_values(m);
}

static void free_instance(ModelInstance *m) {
    const fmi2CallbackFunctions *cb = m->callbacks;
    RuntimeData *rt = RUNTIME(m);
    destroy_objects(m);
    cb->freeMemory(m->objects);
    if (rt) {
        cb->freeMemory(rt->persistent);
        cb->freeMemory(rt->scratch);
        cb->freeMemory(rt);
    }
    cb->freeMemory((void *)m->instance_name);
    cb->freeMemory(m);
}

/* A model.c that contradicts itself must not make the runtime write out of bounds. */
static const char *inconsistency(void) {
    if (MODEL.solver_method_vr >= MODEL.n_integers) return "solver_method_vr >= n_integers";
    if (MODEL.solver_step_vr >= MODEL.n_reals) return "solver_step_vr >= n_reals";
    if (MODEL.solver_max_steps_vr >= MODEL.n_integers) return "solver_max_steps_vr >= n_integers";
    if (!MODEL.real_min != !MODEL.real_max) return "only one of real_min and real_max is given";
    if (!MODEL.integer_min != !MODEL.integer_max)
        return "only one of integer_min and integer_max is given";
    for (size_t k = 0; k < MODEL.n_states; k++)
        if (MODEL.state_vrs[k] >= MODEL.n_reals || MODEL.derivative_vrs[k] >= MODEL.n_reals)
            return "a state or derivative value reference >= n_reals";
    if (MODEL.n_linear_blocks > 0 && !MODEL.linear_block_sizes)
        return "n_linear_blocks > 0 without linear_block_sizes";
    for (size_t k = 0; k < MODEL.n_linear_blocks; k++)
        if (MODEL.linear_block_sizes[k] > MODEL.max_block_size)
            return "a linear block larger than max_block_size";
    return NULL;
}

static void allocate_blocks(ModelInstance *m) {
    const fmi2CallbackFunctions *cb = m->callbacks;
    RuntimeData *rt = RUNTIME(m);
    const size_t nr = MODEL.n_reals, ni = MODEL.n_integers, nb = MODEL.n_booleans;
    const size_t nx = MODEL.n_states, nz = MODEL.n_event_indicators;
    const size_t nc = MODEL.n_when_conditions, nn = MODEL.max_block_size;

    rt->n_checked = rt->n_discrete_reals = rt->n_inputs = 0;
    for (size_t vr = 0; vr < nr; vr++) {
        if (strchr("sdo", MODEL.real_kinds[vr])) rt->n_checked++;
        if (MODEL.real_kinds[vr] == 'x') rt->n_discrete_reals++;
        if (MODEL.real_kinds[vr] == 'i') rt->n_inputs++;
    }
    const size_t nu = rt->n_inputs;
    const size_t nl = MODEL.n_linear_blocks;
    size_t linear_doubles = 0, linear_ints = 0;
    for (size_t k = 0; k < nl; k++) {
        linear_doubles += 2 * MODEL.linear_block_sizes[k] * MODEL.linear_block_sizes[k];
        linear_ints += MODEL.linear_block_sizes[k];
    }

    const size_t nt = MODEL.n_time_events, ns = MODEL.n_samples, nd = MODEL.n_delays;
    rt->persistent_size = (3 * nr + nz + nx * nx + nt + 3 * ns + 2 * nd +
                           2 * nd * DELAY_CAPACITY + 3 * nu) * sizeof(double) +
                          (3 * ni + 3 * nb + nz + 2 * nc + 2 * nt + 3 * nd) * sizeof(int);
    size_t scratch_size = (nn * (nn + 6) + linear_doubles + 14 * nx + nx * nx + 2 * nz + 2 * nr +
                           1 + 2 * MODEL.n_block_relations) *
                              sizeof(double) +
                          (nx + nn + linear_ints + nz + nt) * sizeof(int) +
                          (rt->n_checked + rt->n_discrete_reals + nu) *
                              sizeof(fmi2ValueReference) +
                          (nx + 2 * nl) * sizeof(size_t) + nr + ni +
                          MODEL.n_assertions + nl + MODEL.n_block_relations;
    rt->persistent = cb->allocateMemory(1, rt->persistent_size);
    rt->scratch = cb->allocateMemory(1, scratch_size + 1);
    if (!rt->persistent || !rt->scratch) return;

    char *p = rt->persistent;
    m->r = carve(&p, nr, sizeof(double));
    m->pre_r = carve(&p, nr, sizeof(double));
    m->z = carve(&p, nz, sizeof(double));
    rt->jacobian = carve(&p, nx * nx, sizeof(double));
    rt->threshold = carve(&p, nt, sizeof(double));
    rt->sample_start = carve(&p, ns, sizeof(double));
    rt->sample_interval = carve(&p, ns, sizeof(double));
    rt->sample_next = carve(&p, ns, sizeof(double));
    rt->delay_value = carve(&p, nd, sizeof(double));
    rt->delay_max = carve(&p, nd, sizeof(double));
    rt->delay_times = carve(&p, nd * DELAY_CAPACITY, sizeof(double));
    rt->delay_values = carve(&p, nd * DELAY_CAPACITY, sizeof(double));
    m->before_r = carve(&p, nr, sizeof(double));
    rt->input_base = carve(&p, nu, sizeof(double));
    rt->input_slope = carve(&p, nu, sizeof(double));
    rt->input_time = carve(&p, nu, sizeof(double));
    m->i = carve(&p, ni, sizeof(int));
    m->pre_i = carve(&p, ni, sizeof(int));
    m->b = carve(&p, nb, sizeof(int));
    m->pre_b = carve(&p, nb, sizeof(int));
    m->rel = carve(&p, nz, sizeof(int));
    m->cond = carve(&p, nc, sizeof(int));
    m->pre_cond = carve(&p, nc, sizeof(int));
    rt->time_value = carve(&p, nt, sizeof(int));
    rt->time_pending = carve(&p, nt, sizeof(int));
    rt->delay_first = carve(&p, nd, sizeof(int));
    rt->delay_count = carve(&p, nd, sizeof(int));
    rt->delay_dropped = carve(&p, nd, sizeof(int));
    m->before_i = carve(&p, ni, sizeof(int));
    m->before_b = carve(&p, nb, sizeof(int));

    p = rt->scratch;
    m->newton_work = carve(&p, nn * (nn + 6), sizeof(double));
    rt->linear_cache = carve(&p, linear_doubles, sizeof(double));
    double **vectors[] = {&rt->x0, &rt->f0, &rt->x1, &rt->f1, &rt->xt,
                          &rt->ft, &rt->k1, &rt->k2, &rt->k3, &rt->k4, &rt->k5, &rt->k6,
                          &rt->dfdt};
    for (size_t k = 0; k < sizeof(vectors) / sizeof(vectors[0]); k++)
        *vectors[k] = carve(&p, nx, sizeof(double));
    rt->w = carve(&p, nx * nx, sizeof(double));
    rt->w_rhs = carve(&p, nx, sizeof(double));
    rt->dynamic = carve(&p, nx, sizeof(size_t));
    rt->linear_offsets = carve(&p, nl, sizeof(size_t));
    rt->linear_pivot_offsets = carve(&p, nl, sizeof(size_t));
    for (size_t k = 0, doubles = 0, ints = 0; k < nl; k++) {
        rt->linear_offsets[k] = doubles;
        rt->linear_pivot_offsets[k] = ints;
        doubles += 2 * MODEL.linear_block_sizes[k] * MODEL.linear_block_sizes[k];
        ints += MODEL.linear_block_sizes[k];
    }
    rt->n_dynamic = 0; /* the dynamic states first, then the quadratures */
    for (size_t j = 0; j < nx; j++)
        if (!MODEL.zero_jacobian_column || !MODEL.zero_jacobian_column[j])
            rt->dynamic[rt->n_dynamic++] = j;
    for (size_t j = 0, q = rt->n_dynamic; j < nx; j++)
        if (MODEL.zero_jacobian_column && MODEL.zero_jacobian_column[j]) rt->dynamic[q++] = j;
    rt->z0 = carve(&p, nz, sizeof(double));
    rt->z1 = carve(&p, nz, sizeof(double));
    rt->r_saved = carve(&p, nr, sizeof(double));
    rt->seeds = carve(&p, nr + 1, sizeof(double));
    rt->relation_difference = carve(&p, MODEL.n_block_relations, sizeof(double));
    rt->relation_scale = carve(&p, MODEL.n_block_relations, sizeof(double));
    rt->pivots = carve(&p, nx, sizeof(int));
    rt->rel_saved = carve(&p, nz, sizeof(int));
    rt->time_value_saved = carve(&p, nt, sizeof(int));
    rt->newton_pivots = carve(&p, nn, sizeof(int));
    rt->linear_pivots = carve(&p, linear_ints, sizeof(int));
    rt->checked = carve(&p, rt->n_checked, sizeof(fmi2ValueReference));
    rt->discrete_reals = carve(&p, rt->n_discrete_reals, sizeof(fmi2ValueReference));
    rt->input_vrs = carve(&p, nu, sizeof(fmi2ValueReference));
    size_t k = 0, d = 0, u = 0;
    for (size_t vr = 0; vr < nr; vr++) {
        if (strchr("sdo", MODEL.real_kinds[vr])) rt->checked[k++] = (fmi2ValueReference)vr;
        if (MODEL.real_kinds[vr] == 'x') rt->discrete_reals[d++] = (fmi2ValueReference)vr;
        if (MODEL.real_kinds[vr] == 'i') rt->input_vrs[u++] = (fmi2ValueReference)vr;
    }
    rt->range_warned = carve(&p, nr + ni, 1);
    rt->assertion_warned = carve(&p, MODEL.n_assertions, 1);
    rt->linear_factored = carve(&p, nl, 1);
    memset(rt->linear_factored, 0, nl);
    m->held_relations = carve(&p, MODEL.n_block_relations, 1);
    memset(m->held_relations, 0, MODEL.n_block_relations);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    UNUSED(fmuResourceLocation);
    UNUSED(visible);
    if (!functions || !functions->logger || !functions->allocateMemory || !functions->freeMemory)
        return NULL;
    const char *name = instanceName ? instanceName : "";
    const char *problem = inconsistency();
    char message[512];
    if (!fmuGUID || strcmp(fmuGUID, MODEL.guid) != 0) {
        snprintf(message, sizeof(message), "fmi2Instantiate: wrong GUID %s, expected %s",
                 fmuGUID ? fmuGUID : "NULL", MODEL.guid);
        problem = message;
    } else if (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation) {
        problem = "fmi2Instantiate: fmuType must be fmi2ModelExchange or fmi2CoSimulation";
    }
    if (problem) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, LOG_ERROR, "%s",
                          problem);
        return NULL;
    }

    ModelInstance *m = functions->allocateMemory(1, sizeof(ModelInstance));
    if (!m) return NULL;
    m->callbacks = functions;
    m->type = fmuType;
    m->logging_on = loggingOn;
    char *name_copy = functions->allocateMemory(strlen(name) + 1, 1);
    if (name_copy) strcpy(name_copy, name);
    m->instance_name = name_copy;
    m->solver = functions->allocateMemory(1, sizeof(RuntimeData));
    if (m->solver) allocate_blocks(m);
    if (MODEL.n_objects) m->objects = functions->allocateMemory(MODEL.n_objects, sizeof(void *));
    if (!name_copy || !m->solver || !RUNTIME(m)->persistent || !RUNTIME(m)->scratch ||
        (MODEL.n_objects && !m->objects)) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, LOG_ERROR, "%s",
                          "fmi2Instantiate: out of memory");
        free_instance(m);
        return NULL;
    }
    reset_instance(m);
    if (solver_parameters_problem(m->r, m->i, message, sizeof(message))) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, LOG_ERROR,
                          "fmi2Instantiate: model.c starts with %s", message);
        free_instance(m);
        return NULL;
    }
    log_info(m, "fmi2Instantiate: %s instance of %s",
             fmuType == fmi2ModelExchange ? "Model Exchange" : "Co-Simulation", MODEL.guid);
    return m;
}

void fmi2FreeInstance(fmi2Component c) {
    if (c) free_instance((ModelInstance *)c);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    CHECK("fmi2SetDebugLogging", ALL_STATES, ANY_TYPE);
    if (nCategories > 0 && null_argument(m, "fmi2SetDebugLogging", "categories", categories))
        return fmi2Error;
    /* only LOG_SWITCHABLE is switched; the other categories are always logged */
    static const char *const known[LOG_CATEGORY_COUNT] = LOG_CATEGORY_NAMES;
    int info = nCategories == 0;
    for (size_t k = 0; k < nCategories; k++) {
        const char *category = categories[k] ? categories[k] : "NULL";
        size_t j = 0;
        while (j < LOG_CATEGORY_COUNT && strcmp(category, known[j]) != 0) j++;
        if (j == LOG_CATEGORY_COUNT) {
            log_message(m, fmi2Error, LOG_STATUS_ERROR, "fmi2SetDebugLogging: unknown category %s",
                        category);
            return fmi2Error;
        }
        if (strcmp(category, LOG_SWITCHABLE) == 0) info = 1;
    }
    m->logging_on = loggingOn && info;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined,
                               fmi2Real stopTime) {
    CHECK("fmi2SetupExperiment", STATE_INSTANTIATED, ANY_TYPE);
    if (toleranceDefined && !(tolerance > 0 && tolerance < 1)) {
        log_message(m, fmi2Error, LOG_STATUS_ERROR,
                    "fmi2SetupExperiment: tolerance = %g is not a relative tolerance in (0, 1)",
                    tolerance);
        return fmi2Error;
    }
    if (!valid_time(m, "fmi2SetupExperiment", "startTime", startTime) ||
        (stopTimeDefined && !valid_time(m, "fmi2SetupExperiment", "stopTime", stopTime)))
        return fmi2Error;
    if (stopTimeDefined && stopTime < startTime) {
        log_message(m, fmi2Error, LOG_STATUS_ERROR,
                    "fmi2SetupExperiment: stopTime = %.17g is before startTime = %.17g", stopTime,
                    startTime);
        return fmi2Error;
    }
    m->tolerance = toleranceDefined ? tolerance : DEFAULT_TOLERANCE;
    m->time = startTime;
    m->stop_time_defined = stopTimeDefined != fmi2False;
    m->stop_time = stopTimeDefined ? stopTime : 0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK("fmi2EnterInitializationMode", STATE_INSTANTIATED, ANY_TYPE);
    m->fmi_state = STATE_INITIALIZATION_MODE;
    m->needs_evaluation = 1;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK("fmi2ExitInitializationMode", STATE_INITIALIZATION_MODE, ANY_TYPE);
    RuntimeData *rt = RUNTIME(m);
    if (m->needs_evaluation && initialize_model(m) != MODEL_OK) return model_failed(m);
    /* the event at the start time: consistent discrete variables (the first iteration sets
     * pre_cond = cond, so a when-clause fires at the start only if its condition changes during
     * the iteration: initial() falls, a time event or sample at the start time comes) */
    m->is_initial = 0;
    m->needs_evaluation = 1;
    if (event_iteration(m, NULL) != MODEL_OK || record_delays(m, 1) != MODEL_OK)
        return model_failed(m);
    rt->h = 0;
    rt->jacobian_valid = 0;
    rt->w_h = 0;
    rt->states_changed = 0;
    m->fmi_state = m->type == fmi2ModelExchange ? STATE_EVENT_MODE : STATE_STEP_COMPLETE;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK("fmi2Terminate",
          STATE_EVENT_MODE | STATE_CONTINUOUS_TIME_MODE | STATE_STEP_COMPLETE | STATE_STEP_FAILED,
          ANY_TYPE);
    if (MODEL.uses_terminal) { /* the last event: terminal() is true in it */
        m->is_terminal = 1;
        m->needs_evaluation = 1;
        if (event_iteration(m, NULL) != MODEL_OK) {
            log_message(m, fmi2Error, LOG_STATUS_ERROR,
                        "fmi2Terminate: the event iteration at the end (terminal()) at t = %.17g "
                        "failed", m->time);
            return model_failed(m);
        }
    }
    m->fmi_state = STATE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    CHECK("fmi2Reset", ALL_STATES, ANY_TYPE);
    reset_instance(m);
    return fmi2OK;
}

/* ---- getting and setting variables ---- */

static const char *kind_name(char kind) {
    switch (kind) {
    case 'p': return "parameter";
    case 'c': return "calculated parameter";
    case 'i': return "input";
    case 'o': return "output";
    case 's': return "state";
    case 'd': return "state derivative";
    case 'l': return "local variable";
    case 'x': return "discrete local variable";
    default: return "constant";
    }
}

/* A value reference of the Reals, Integers or Booleans (by their kinds) as the importer
 * numbers it, for messages. */
static unsigned shown_vr(const ModelInstance *m, const char *kinds, fmi2ValueReference vr) {
    const int type = kinds == MODEL.real_kinds ? 0 : kinds == MODEL.integer_kinds ? 1 : 2;
    return vr + m->vr_shown_offset[type];
}

/* Checks the arguments of fmi2Get*: pointers and value references. */
static fmi2Status check_get(ModelInstance *m, const char *function, const fmi2ValueReference vr[],
                            size_t nvr, const void *value, size_t n, const char *type) {
    if (nvr == 0) return fmi2OK;
    if (null_argument(m, function, "vr[]", vr) || null_argument(m, function, "value[]", value))
        return fmi2Error;
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] >= n) {
            log_message(m, fmi2Error, LOG_STATUS_ERROR,
                        "%s: invalid value reference %u (the model has %zu %s variables)",
                        function, vr[k], n, type);
            return fmi2Error;
        }
    }
    return update(m, function);
}

/* FMI 2.0 tables: who may be set when.  Inputs always (the masks restrict them further);
 * tunable parameters except in continuous-time mode.  Before the end of the initialisation also
 * the variables that may have initial = "exact" or "approx" (their start values): states,
 * locals (guesses of iteration variables) and discrete locals (pre() at the start), but not
 * what the initialisation would overwrite (MODEL.*_calculated; check_set refuses it with a
 * message): a state or discrete local whose start is computed from parameters, a local the
 * evaluation computes that is no Newton block's iteration variable.  States change
 * afterwards only through fmi2SetContinuousStates.  Outputs, derivatives, calculated
 * parameters and constants can never be set. */
static int settable(const ModelInstance *m, char kind) {
    switch (kind) {
    case 'i': return 1;
    case 'p': return m->fmi_state != STATE_CONTINUOUS_TIME_MODE;
    case 's':
    case 'l':
    case 'x': return (m->fmi_state & (STATE_INSTANTIATED | STATE_INITIALIZATION_MODE)) != 0;
    default: return 0;
    }
}

static fmi2Status check_set(ModelInstance *m, const char *function, const fmi2ValueReference vr[],
                            size_t nvr, const void *value, size_t n, const char *type,
                            const char *kinds, const char *const *names, const char *calculated) {
    if (nvr == 0) return fmi2OK;
    if (null_argument(m, function, "vr[]", vr) || null_argument(m, function, "value[]", value))
        return fmi2Error;
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] >= n) {
            log_message(m, fmi2Error, LOG_STATUS_ERROR,
                        "%s: invalid value reference %u (the model has %zu %s variables)",
                        function, vr[k], n, type);
            return fmi2Error;
        }
        if (!settable(m, kinds[vr[k]])) {
            log_message(m, fmi2Error, LOG_STATUS_ERROR,
                        "%s: cannot set %s (value reference %u, %s) in state %s", function,
                        names[vr[k]], shown_vr(m, kinds, vr[k]), kind_name(kinds[vr[k]]),
                        state_name(m->fmi_state));
            return fmi2Error;
        }
        if (calculated && calculated[vr[k]] == '1') {
            log_message(m, fmi2Error, LOG_STATUS_ERROR,
                        "%s: cannot set %s (value reference %u, %s): it is computed (initial = "
                        "\"calculated\": from parameters, or by the equations), and the "
                        "initialisation would overwrite it; set the parameters it depends on "
                        "instead", function,
                        names[vr[k]], shown_vr(m, kinds, vr[k]), kind_name(kinds[vr[k]]));
            return fmi2Error;
        }
    }
    return fmi2OK;
}

/* Values fmi2SetReal and fmi2SetInteger refuse, all checked before any is set: a Real that is
 * not finite (a NaN input would otherwise act like some number, silently) and the solver
 * parameters' values that cosimulation.c cannot take.  Logs the first, naming the variable. */
static fmi2Status refused_value(ModelInstance *m, const char *function,
                                const fmi2ValueReference vr, const char *kinds,
                                const char *const *names, const char *value, const char *problem) {
    log_message(m, fmi2Error, LOG_STATUS_ERROR, "%s: %s = %s %s (value reference %u, %s)",
                function, names[vr], value, problem, shown_vr(m, kinds, vr),
                kind_name(kinds[vr]));
    return fmi2Error;
}

/* A number as it was written: the shortest of %.15g, %.16g and %.17g that reads back as the
 * same double (0.95, not 0.94999999999999996; 1.0000000000000002, not 1). */
static void shortest(char *text, size_t size, double value) {
    for (int digits = 15; digits <= 17; digits++) {
        snprintf(text, size, "%.*g", digits, value);
        if (strtod(text, NULL) == value) return;
    }
}

/* A parameter's value outside its range (min and max of the modelDescription): refused with
 * fmi2Discard, which FMI 2.0 gives for a parameter set outside min/max ("the call was not
 * successful", the instance as before it), and logged naming the variable, the value and the
 * bound it breaks.  Other variables (inputs, start values) are only warned about: FMI 2.0 leaves
 * inputs to the FMU, and a master's solver may drive an input slightly out of range. */
static fmi2Status refused_range(ModelInstance *m, const char *function, fmi2ValueReference vr,
                                const char *kinds, const char *const *names, double value,
                                double min, double max) {
    char v[32], bound[32], low[32], high[32];
    shortest(v, sizeof(v), value);
    shortest(bound, sizeof(bound), value < min ? min : max);
    shortest(low, sizeof(low), min);
    shortest(high, sizeof(high), max);
    log_message(m, fmi2Discard, LOG_STATUS_DISCARD,
                "%s: %s = %s is %s its %s %s (value reference %u, %s; its range [%s, %s] is min "
                "and max in modelDescription.xml): a parameter is not set outside its range, "
                "and nothing of this call was set", function, names[vr], v,
                value < min ? "below" : "above", value < min ? "min" : "max", bound,
                shown_vr(m, kinds, vr), kind_name(kinds[vr]), low, high);
    return fmi2Discard;
}

static fmi2Status check_real_values(ModelInstance *m, const fmi2ValueReference vr[], size_t nvr,
                                    const fmi2Real value[]) {
    for (size_t k = 0; k < nvr; k++) {
        const char *problem = !isfinite(value[k])           ? "is not finite"
                              : vr[k] == MODEL.solver_step_vr ? solver_step_problem(value[k])
                                                              : NULL;
        if (problem) {
            char text[32];
            snprintf(text, sizeof(text), "%g", value[k]);
            return refused_value(m, "fmi2SetReal", vr[k], MODEL.real_kinds, MODEL.real_names,
                                 text, problem);
        }
    }
    for (size_t k = 0; MODEL.real_min && k < nvr; k++)
        if (MODEL.real_kinds[vr[k]] == 'p' &&
            (value[k] < MODEL.real_min[vr[k]] || value[k] > MODEL.real_max[vr[k]]))
            return refused_range(m, "fmi2SetReal", vr[k], MODEL.real_kinds, MODEL.real_names,
                                 value[k], MODEL.real_min[vr[k]], MODEL.real_max[vr[k]]);
    return fmi2OK;
}

static fmi2Status check_integer_values(ModelInstance *m, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer value[]) {
    for (size_t k = 0; k < nvr; k++) {
        const char *problem = vr[k] == MODEL.solver_method_vr ? solver_method_problem(value[k])
                              : vr[k] == MODEL.solver_max_steps_vr
                                  ? solver_max_steps_problem(value[k])
                                  : NULL;
        if (problem) {
            char text[16];
            snprintf(text, sizeof(text), "%d", value[k]);
            return refused_value(m, "fmi2SetInteger", vr[k], MODEL.integer_kinds,
                                 MODEL.integer_names, text, problem);
        }
    }
    for (size_t k = 0; MODEL.integer_min && k < nvr; k++)
        if (MODEL.integer_kinds[vr[k]] == 'p' &&
            (value[k] < MODEL.integer_min[vr[k]] || value[k] > MODEL.integer_max[vr[k]]))
            return refused_range(m, "fmi2SetInteger", vr[k], MODEL.integer_kinds,
                                 MODEL.integer_names, value[k], MODEL.integer_min[vr[k]],
                                 MODEL.integer_max[vr[k]]);
    return fmi2OK;
}

/* A value of another variable than a parameter (parameters are refused above) set outside its
 * range is used, with one warning per variable: an input a master drives out of range must not
 * log at every step.  Returns fmi2Warning if it warned.  `warned` is the variable's flag. */
static fmi2Status range_warning(ModelInstance *m, const char *function, const char *name,
                                unsigned char *warned, double value, double min, double max) {
    if (*warned || (value >= min && value <= max)) return fmi2OK;
    *warned = 1;
    char v[32], low[32], high[32];
    shortest(v, sizeof(v), value);
    shortest(low, sizeof(low), min);
    shortest(high, sizeof(high), max);
    log_message(m, fmi2Warning, LOG_STATUS_WARNING,
                "%s: %s = %s is outside its range [%s, %s] (min and max in "
                "modelDescription.xml); the value is used, and further values of %s outside the "
                "range are not reported", function, name, v, low, high, name);
    return fmi2Warning;
}

/* A set value that differs from the current one: re-evaluate before the next get; after a
 * tunable parameter, recompute the calculated parameters too. */
static void mark_changed(ModelInstance *m, char kind) {
    m->needs_evaluation = 1;
    if (kind == 'p') RUNTIME(m)->parameters_changed = 1;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    CHECK("fmi2GetReal", GETTER_STATES, ANY_TYPE);
    fmi2Status status = check_get(m, "fmi2GetReal", vr, nvr, value, MODEL.n_reals, "Real");
    if (status != fmi2OK) return status;
    for (size_t k = 0; k < nvr; k++) value[k] = m->r[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    CHECK("fmi2GetInteger", GETTER_STATES, ANY_TYPE);
    fmi2Status status =
        check_get(m, "fmi2GetInteger", vr, nvr, value, MODEL.n_integers, "Integer");
    if (status != fmi2OK) return status;
    for (size_t k = 0; k < nvr; k++) value[k] = m->i[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    CHECK("fmi2GetBoolean", GETTER_STATES, ANY_TYPE);
    fmi2Status status =
        check_get(m, "fmi2GetBoolean", vr, nvr, value, MODEL.n_booleans, "Boolean");
    if (status != fmi2OK) return status;
    for (size_t k = 0; k < nvr; k++) value[k] = m->b[vr[k]] ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    CHECK("fmi2GetString", GETTER_STATES, ANY_TYPE);
    return check_get(m, "fmi2GetString", vr, nvr, value, 0, "String");
}

/* The position of input vr among the Real inputs (RuntimeData.input_vrs, ascending). */
static size_t input_index(const ModelInstance *m, fmi2ValueReference vr) {
    const RuntimeData *rt = RUNTIME(m);
    size_t lo = 0, hi = rt->n_inputs;
    while (lo < hi) {
        const size_t mid = lo + (hi - lo) / 2;
        if (rt->input_vrs[mid] < vr) lo = mid + 1; else hi = mid;
    }
    return lo;
}

/* Input vr is held from now on: fmi2SetReal gives it a value without a slope. */
static void end_ramp(ModelInstance *m, fmi2ValueReference vr) {
    RuntimeData *rt = RUNTIME(m);
    const size_t k = input_index(m, vr);
    rt->input_base[k] = rt->input_slope[k] = rt->input_time[k] = 0;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    CHECK("fmi2SetReal",
          STATE_INSTANTIATED | STATE_INITIALIZATION_MODE | STATE_EVENT_MODE |
              STATE_CONTINUOUS_TIME_MODE | STATE_STEP_COMPLETE,
          ANY_TYPE);
    if (check_set(m, "fmi2SetReal", vr, nvr, value, MODEL.n_reals, "Real", MODEL.real_kinds,
                  MODEL.real_names, MODEL.real_calculated) != fmi2OK)
        return fmi2Error;
    const fmi2Status refused = check_real_values(m, vr, nvr, value);
    if (refused != fmi2OK) return refused;
    fmi2Status status = fmi2OK;
    for (size_t k = 0; k < nvr; k++) {
        if (MODEL.real_min &&
            range_warning(m, "fmi2SetReal", MODEL.real_names[vr[k]],
                          &RUNTIME(m)->range_warned[vr[k]], value[k], MODEL.real_min[vr[k]],
                          MODEL.real_max[vr[k]]) != fmi2OK)
            status = fmi2Warning;
        if (MODEL.real_kinds[vr[k]] == 'i') end_ramp(m, vr[k]); /* held unless a slope follows */
        if (m->r[vr[k]] == value[k]) continue;
        m->r[vr[k]] = value[k];
        mark_changed(m, MODEL.real_kinds[vr[k]]);
    }
    return status;
}

#define SETTER_STATES \
    (STATE_INSTANTIATED | STATE_INITIALIZATION_MODE | STATE_EVENT_MODE | STATE_STEP_COMPLETE)

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    CHECK("fmi2SetInteger", SETTER_STATES, ANY_TYPE);
    if (check_set(m, "fmi2SetInteger", vr, nvr, value, MODEL.n_integers, "Integer",
                  MODEL.integer_kinds, MODEL.integer_names, MODEL.integer_calculated) != fmi2OK)
        return fmi2Error;
    const fmi2Status refused = check_integer_values(m, vr, nvr, value);
    if (refused != fmi2OK) return refused;
    fmi2Status status = fmi2OK;
    for (size_t k = 0; k < nvr; k++) {
        if (MODEL.integer_min &&
            range_warning(m, "fmi2SetInteger", MODEL.integer_names[vr[k]],
                          &RUNTIME(m)->range_warned[MODEL.n_reals + vr[k]], value[k],
                          MODEL.integer_min[vr[k]], MODEL.integer_max[vr[k]]) != fmi2OK)
            status = fmi2Warning;
        if (m->i[vr[k]] == value[k]) continue;
        m->i[vr[k]] = value[k];
        mark_changed(m, MODEL.integer_kinds[vr[k]]);
    }
    return status;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    CHECK("fmi2SetBoolean", SETTER_STATES, ANY_TYPE);
    if (check_set(m, "fmi2SetBoolean", vr, nvr, value, MODEL.n_booleans, "Boolean",
                  MODEL.boolean_kinds, MODEL.boolean_names, MODEL.boolean_calculated) != fmi2OK)
        return fmi2Error;
    for (size_t k = 0; k < nvr; k++) {
        int v = value[k] ? 1 : 0;
        if (m->b[vr[k]] == v) continue;
        m->b[vr[k]] = v;
        mark_changed(m, MODEL.boolean_kinds[vr[k]]);
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    CHECK("fmi2SetString", SETTER_STATES, ANY_TYPE);
    return check_set(m, "fmi2SetString", vr, nvr, value, 0, "String", "", NULL, NULL);
}

/* ---- FMU states: a header with the scalars, then a copy of the persistent block ---- */

#define STATE_MAGIC 0x464d5553u /* "FMUS" */

typedef struct {
    unsigned int magic, guid_hash;
    size_t size; /* of header and data */
    double time, tolerance, stop_time, h, w_h;
    int type, fmi_state, mode, needs_evaluation, stop_time_defined, jacobian_valid, jacobian_age,
        slow_steps, parameters_changed, states_changed, terminate_requested, slow_backoff;
    double h_restart;
} FmuState;

static unsigned int guid_hash(void) { /* FNV-1a: a state of another model is rejected */
    unsigned int hash = 2166136261u;
    for (const char *s = MODEL.guid; *s; s++) hash = (hash ^ (unsigned char)*s) * 16777619u;
    return hash;
}

static size_t state_size(const ModelInstance *m) {
    return sizeof(FmuState) + RUNTIME(m)->persistent_size;
}

/* Is this a state of this model, instance type and size? Logs if not. */
static int valid_state(ModelInstance *m, const char *function, const FmuState *s) {
    if (s->magic != STATE_MAGIC || s->guid_hash != guid_hash() || s->size != state_size(m) ||
        s->type != (int)m->type) {
        log_message(m, fmi2Error, LOG_STATUS_ERROR,
                    "%s: the FMU state does not belong to this model and instance type",
                    function);
        return 0;
    }
    return 1;
}

/* The states an instance of each type can be in. */
#define CO_SIMULATION_STATES                                                                \
    (STATE_INSTANTIATED | STATE_INITIALIZATION_MODE | STATE_STEP_COMPLETE | STATE_STEP_FAILED | \
     STATE_TERMINATED | STATE_ERROR)
#define MODEL_EXCHANGE_STATES                                                             \
    (STATE_INSTANTIATED | STATE_INITIALIZATION_MODE | STATE_EVENT_MODE |                  \
     STATE_CONTINUOUS_TIME_MODE | STATE_TERMINATED | STATE_ERROR)

static int all_flags(const int *values, size_t n) { /* all 0 or 1 */
    for (size_t k = 0; k < n; k++)
        if (values[k] != 0 && values[k] != 1) return 0;
    return 1;
}

static int all_finite(const double *values, size_t n) {
    for (size_t k = 0; k < n; k++)
        if (!isfinite(values[k])) return 0;
    return 1;
}

/* buffer, with the formatted text in it */
static const char *describe(char *buffer, size_t size, const char *format, ...) {
    va_list args;
    va_start(args, format);
    vsnprintf(buffer, size, format, args);
    va_end(args);
    return buffer;
}

/* Why the content of s cannot be a state of this instance, described in why (NULL: it can).
 * Every field is checked against what the runtime itself can have saved, so that a forged or
 * corrupted state can neither lock the instance (a state-machine state in which no call is
 * allowed) nor unlock calls that the state's history forbids (initialisation mode again, with
 * the memory of a simulation), nor hand the integrators values they cannot take (times,
 * tolerance, steps; parameters and inputs the setters refuse).  s->magic, guid_hash, size and
 * type are checked by valid_state. */
static const char *state_problem(const ModelInstance *m, const FmuState *s, char *why,
                                 size_t size) {
    const RuntimeData *rt = RUNTIME(m);
    const int model_exchange = m->type == fmi2ModelExchange;
    const int allowed = model_exchange ? MODEL_EXCHANGE_STATES : CO_SIMULATION_STATES;
    const int before_simulation = s->fmi_state & (STATE_INSTANTIATED | STATE_INITIALIZATION_MODE);
    const int flags[] = {s->mode, s->needs_evaluation, s->stop_time_defined, s->jacobian_valid,
                         s->parameters_changed, s->states_changed};
    const char *problem;
    if (!(s->fmi_state & allowed) || (s->fmi_state & (s->fmi_state - 1)))
        return describe(why, size, "fmiState = %d is not a state of a %s instance",
                        s->fmi_state, model_exchange ? "Model Exchange" : "Co-Simulation");
    if (!all_flags(flags, sizeof(flags) / sizeof(flags[0])))
        return describe(why, size, "mode, needsEvaluation, stopTimeDefined, jacobianValid, "
                        "parametersChanged, statesChanged = %d, %d, %d, %d, %d, %d are not all "
                        "0 or 1", flags[0], flags[1], flags[2], flags[3], flags[4], flags[5]);
    if ((problem = time_problem(s->time)))
        return describe(why, size, "time = %.17g is %s", s->time, problem);
    if (!(s->tolerance > 0 && s->tolerance < 1))
        return describe(why, size, "tolerance = %g is not in (0, 1)", s->tolerance);
    if (!s->stop_time_defined && s->stop_time != 0)
        return describe(why, size, "stopTime = %.17g, but no stop time is defined",
                        s->stop_time);
    if (s->stop_time_defined && (problem = time_problem(s->stop_time)))
        return describe(why, size, "stopTime = %.17g is %s", s->stop_time, problem);
    if (!model_exchange && s->stop_time_defined &&
        s->time > s->stop_time + time_tolerance(s->stop_time)) /* fmi2DoStep stops there */
        return describe(why, size, "time = %.17g is past stopTime = %.17g", s->time,
                        s->stop_time);
    if (!(s->h >= 0 && isfinite(s->h) && s->w_h >= 0 && isfinite(s->w_h) &&
          s->h_restart >= 0 && isfinite(s->h_restart)) ||
        s->jacobian_age < 0 || s->slow_steps < 0 || s->slow_backoff < 0 ||
        s->slow_backoff > SLOW_BACKOFF_MAX)
        return describe(why, size, "the integrator's steps h = %g, w_h = %g, hRestart = %g or "
                        "counters %d, %d, %d are out of range", s->h, s->w_h, s->h_restart,
                        s->jacobian_age, s->slow_steps, s->slow_backoff);
    /* only Co-Simulation integrates, after the initialisation; only Model Exchange has events
     * that reinitialise states, and not before it */
    if ((model_exchange || before_simulation) &&
        (s->h != 0 || s->w_h != 0 || s->h_restart != 0 || s->jacobian_valid ||
         s->jacobian_age || s->slow_steps || s->slow_backoff))
        return describe(why, size, "an instance in state %s has not integrated, but this state "
                        "has an integration step h = %g", state_name(s->fmi_state), s->h);
    if ((!model_exchange || before_simulation) && s->states_changed)
        return describe(why, size, "an instance in state %s has had no event that changed its "
                        "states", state_name(s->fmi_state));
    if (s->terminate_requested < 0 || (size_t)s->terminate_requested > MODEL.n_terminate_messages ||
        (before_simulation && s->fmi_state == STATE_INSTANTIATED && s->terminate_requested))
        return describe(why, size, "terminateRequested = %d is not 0 or the number of one of the "
                        "model's %zu terminate() messages", s->terminate_requested,
                        MODEL.n_terminate_messages);
    /* fmi2Reset leaves an instance that has never been evaluated */
    if (s->fmi_state == STATE_INSTANTIATED &&
        (!s->needs_evaluation || !s->parameters_changed || s->mode != MODE_CONTINUOUS))
        return describe(why, size, "an instance in state instantiated has never been "
                        "evaluated, but this state says it has");

    /* the persistent block, laid out as the instance's own */
    const char *data = (const char *)(s + 1), *block = rt->persistent;
#define IN_STATE(type, field) ((const type *)(data + ((const char *)(field) - block)))
    const double *r = IN_STATE(double, m->r);
    /* the setters refuse non-finite parameters and inputs; states, derivatives and outputs are
     * checked at every evaluation, so a Co-Simulation instance has finite ones unless it
     * failed (in Model Exchange the importer sets the states) */
    const int evaluated_finite = !model_exchange && s->fmi_state != STATE_ERROR;
    for (size_t vr = 0; vr < MODEL.n_reals; vr++) {
        const char kind = MODEL.real_kinds[vr];
        if (!isfinite(r[vr]) &&
            (kind == 'p' || kind == 'i' || (evaluated_finite && strchr("sdo", kind))))
            return describe(why, size, "%s = %g is not finite (%s)", MODEL.real_names[vr],
                            r[vr], kind_name(kind));
    }
    if (solver_parameters_problem(r, IN_STATE(int, m->i), why, size)) return why;
    if (!all_flags(IN_STATE(int, m->b), MODEL.n_booleans) ||
        !all_flags(IN_STATE(int, m->pre_b), MODEL.n_booleans) ||
        !all_flags(IN_STATE(int, m->before_b), MODEL.n_booleans) ||
        !all_flags(IN_STATE(int, m->rel), MODEL.n_event_indicators) ||
        !all_flags(IN_STATE(int, m->cond), MODEL.n_when_conditions) ||
        !all_flags(IN_STATE(int, m->pre_cond), MODEL.n_when_conditions) ||
        !all_flags(IN_STATE(int, rt->time_value), MODEL.n_time_events) ||
        !all_flags(IN_STATE(int, rt->time_pending), MODEL.n_time_events))
        return describe(why, size, "a Boolean, relation or when-condition is neither 0 nor 1");
    for (size_t k = 0; k < MODEL.n_samples; k++) {
        const double start = IN_STATE(double, rt->sample_start)[k],
                     interval = IN_STATE(double, rt->sample_interval)[k],
                     next = IN_STATE(double, rt->sample_next)[k];
        if (!isfinite(start) || !(interval >= 0) || !isfinite(interval) || !(next >= 0) ||
            next != floor(next) || next > 0x1p53)
            return describe(why, size, "sample %zu has start = %g, interval = %g and next "
                            "instant number %g, not finite, positive (or 0: not yet "
                            "evaluated) and a whole number", k, start, interval, next);
    }
    if ((problem = delay_history_problem(IN_STATE(double, rt->delay_times),
                                         IN_STATE(double, rt->delay_values),
                                         IN_STATE(int, rt->delay_first),
                                         IN_STATE(int, rt->delay_count),
                                         IN_STATE(int, rt->delay_dropped), s->time)))
        return describe(why, size, "%s", problem);
    for (size_t k = 0; k < MODEL.n_delays; k++)
        if (!(IN_STATE(double, rt->delay_max)[k] >= 0) ||
            !isfinite(IN_STATE(double, rt->delay_max)[k]))
            return describe(why, size, "delay %zu has delayMax = %g", k,
                            IN_STATE(double, rt->delay_max)[k]);
    for (size_t k = 0; k < rt->n_inputs; k++) {
        const double base = IN_STATE(double, rt->input_base)[k],
                     slope = IN_STATE(double, rt->input_slope)[k],
                     since = IN_STATE(double, rt->input_time)[k];
        if (!isfinite(base) || !isfinite(slope) || time_problem(since) ||
            (slope == 0 && (base != 0 || since != 0)) ||
            (slope != 0 && (model_exchange || since > s->time)))
            return describe(why, size, "input %s ramps from %g at t = %.17g with slope %g, "
                            "which fmi2SetRealInputDerivatives cannot have set",
                            MODEL.real_names[rt->input_vrs[k]], base, since, slope);
    }
    if (s->jacobian_valid &&
        !all_finite(IN_STATE(double, rt->jacobian), MODEL.n_states * MODEL.n_states))
        return describe(why, size, "the integrator's Jacobian is not finite");
#undef IN_STATE
    return NULL;
}

/* Is s, a state of this model and instance type (valid_state), one this instance can take?
 * Logs why not. */
static int acceptable_state(ModelInstance *m, const char *function, const FmuState *s) {
    char problem[512];
    if (!state_problem(m, s, problem, sizeof(problem))) return 1;
    log_message(m, fmi2Error, LOG_STATUS_ERROR,
                "%s: the FMU state is refused, %s (the instance is left as it was)", function,
                problem);
    return 0;
}

static void save_state(const ModelInstance *m, FmuState *s) {
    const RuntimeData *rt = RUNTIME(m);
    s->magic = STATE_MAGIC;
    s->guid_hash = guid_hash();
    s->size = state_size(m);
    s->time = m->time;
    s->tolerance = m->tolerance;
    s->stop_time = m->stop_time;
    s->h = rt->h;
    s->w_h = rt->w_h;
    s->type = (int)m->type;
    s->fmi_state = m->fmi_state;
    s->mode = (int)m->mode;
    s->needs_evaluation = m->needs_evaluation;
    s->stop_time_defined = m->stop_time_defined;
    s->jacobian_valid = rt->jacobian_valid;
    s->jacobian_age = rt->jacobian_age;
    s->slow_steps = rt->slow_steps;
    s->slow_backoff = rt->slow_backoff;
    s->h_restart = rt->h_restart;
    s->parameters_changed = rt->parameters_changed;
    s->states_changed = rt->states_changed;
    s->terminate_requested = rt->terminate_requested;
    memcpy(s + 1, rt->persistent, rt->persistent_size);
}

static void restore_state(ModelInstance *m, const FmuState *s) {
    RuntimeData *rt = RUNTIME(m);
    m->time = s->time;
    m->tolerance = s->tolerance;
    m->stop_time = s->stop_time;
    rt->h = s->h;
    rt->w_h = s->w_h;
    rt->w_factored = 0; /* refactored from the restored Jacobian and w_h when needed */
    m->fmi_state = s->fmi_state;
    m->mode = (EvaluationMode)s->mode;
    m->needs_evaluation = s->needs_evaluation;
    m->stop_time_defined = s->stop_time_defined;
    rt->jacobian_valid = s->jacobian_valid;
    rt->jacobian_age = s->jacobian_age;
    rt->slow_steps = s->slow_steps;
    rt->slow_backoff = s->slow_backoff;
    rt->h_restart = s->h_restart;
    rt->parameters_changed = s->parameters_changed;
    rt->states_changed = s->states_changed;
    rt->terminate_requested = s->terminate_requested;
    m->is_initial = s->fmi_state == STATE_INITIALIZATION_MODE;
    m->is_terminal = MODEL.uses_terminal && s->fmi_state == STATE_TERMINATED;
    memcpy(rt->persistent, s + 1, rt->persistent_size);
}

/* A state to write into: the importer's earlier one (which it may hand back for reuse), or a new
 * allocation. */
static FmuState *state_buffer(ModelInstance *m, const char *function, fmi2FMUstate *FMUstate) {
    if (*FMUstate) return valid_state(m, function, *FMUstate) ? *FMUstate : NULL;
    FmuState *s = m->callbacks->allocateMemory(1, state_size(m));
    if (!s) log_message(m, fmi2Error, LOG_ERROR, "%s: out of memory", function);
    return s;
}

/* External objects keep state of their own (a table's current interval and next event), which
 * an FMU state does not hold: such a model cannot get and set its state (its
 * modelDescription.xml says so). */
static int objects_refuse_state(ModelInstance *m, const char *function) {
    if (!MODEL.n_objects) return 0;
    log_message(m, fmi2Error, LOG_STATUS_ERROR, "%s: the model has external objects (MLS 12.9.7), "
                "whose own state an FMU state cannot hold (canGetAndSetFMUstate is false)",
                function);
    return 1;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK("fmi2GetFMUstate", ALL_STATES, ANY_TYPE);
    if (objects_refuse_state(m, "fmi2GetFMUstate")) return fmi2Error;
    if (null_argument(m, "fmi2GetFMUstate", "FMUstate", FMUstate)) return fmi2Error;
    FmuState *s = state_buffer(m, "fmi2GetFMUstate", FMUstate);
    if (!s) return fmi2Error;
    save_state(m, s);
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    CHECK("fmi2SetFMUstate", ALL_STATES, ANY_TYPE);
    if (objects_refuse_state(m, "fmi2SetFMUstate")) return fmi2Error;
    if (null_argument(m, "fmi2SetFMUstate", "FMUstate", FMUstate) ||
        !valid_state(m, "fmi2SetFMUstate", FMUstate) ||
        !acceptable_state(m, "fmi2SetFMUstate", FMUstate))
        return fmi2Error;
    restore_state(m, FMUstate);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK("fmi2FreeFMUstate", ALL_STATES, ANY_TYPE);
    if (null_argument(m, "fmi2FreeFMUstate", "FMUstate", FMUstate)) return fmi2Error;
    m->callbacks->freeMemory(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    CHECK("fmi2SerializedFMUstateSize", ALL_STATES, ANY_TYPE);
    if (null_argument(m, "fmi2SerializedFMUstateSize", "FMUstate", FMUstate) ||
        null_argument(m, "fmi2SerializedFMUstateSize", "size", size) ||
        !valid_state(m, "fmi2SerializedFMUstateSize", FMUstate))
        return fmi2Error;
    *size = state_size(m);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size) {
    CHECK("fmi2SerializeFMUstate", ALL_STATES, ANY_TYPE);
    if (null_argument(m, "fmi2SerializeFMUstate", "FMUstate", FMUstate) ||
        null_argument(m, "fmi2SerializeFMUstate", "serializedState", serializedState) ||
        !valid_state(m, "fmi2SerializeFMUstate", FMUstate))
        return fmi2Error;
    if (size != state_size(m))
        return wrong_size(m, "fmi2SerializeFMUstate", "size", size, state_size(m));
    memcpy(serializedState, FMUstate, size);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    CHECK("fmi2DeSerializeFMUstate", ALL_STATES, ANY_TYPE);
    if (null_argument(m, "fmi2DeSerializeFMUstate", "serializedState", serializedState) ||
        null_argument(m, "fmi2DeSerializeFMUstate", "FMUstate", FMUstate))
        return fmi2Error;
    if (size != state_size(m))
        return wrong_size(m, "fmi2DeSerializeFMUstate", "size", size, state_size(m));
    /* checked in a copy (the bytes need not be aligned), so that a state refused never
     * overwrites the importer's earlier one it hands back for reuse */
    FmuState *s = m->callbacks->allocateMemory(1, size);
    if (!s) {
        log_message(m, fmi2Error, LOG_ERROR, "fmi2DeSerializeFMUstate: out of memory");
        return fmi2Error;
    }
    memcpy(s, serializedState, size);
    if (!valid_state(m, "fmi2DeSerializeFMUstate", s) ||
        !acceptable_state(m, "fmi2DeSerializeFMUstate", s) ||
        (*FMUstate && !valid_state(m, "fmi2DeSerializeFMUstate", *FMUstate))) {
        m->callbacks->freeMemory(s);
        return fmi2Error;
    }
    if (*FMUstate) {
        memcpy(*FMUstate, s, size);
        m->callbacks->freeMemory(s);
    } else {
        *FMUstate = s;
    }
    return fmi2OK;
}

/* The derivatives of Reals the evaluation computes (outputs, derivatives, locals) in the
 * direction dvKnown of states and inputs, at the current point, from model.c's symbolic
 * derivatives (MODEL.directional): the evaluation is what they differentiate.  In
 * Initialization Mode too where the initialisation is that evaluation from the start values
 * (no initial equations): the initial unknowns are then the evaluation's unknowns, the states'
 * start values and the inputs its knowns.  Where the initialisation solves a problem of its
 * own, its own steps' derivatives (MODEL.directional_initial), whose knowns are the inputs and
 * the states whose start is given (a start it computes is no known); refused with a message
 * where model.c has none. */
/* The seeds of model.c's directional function, all zero: one slot per Real and one more, the
 * time's (model.h: directional).  The instance's own memory, not the importer's allocateMemory
 * at every call: an importer's callback can cost more than the derivatives (fmpy's goes
 * through Python, about 1 us for each allocation and each free). */
static double *directional_seeds(ModelInstance *m) {
    double *dv = RUNTIME(m)->seeds;
    memset(dv, 0, (MODEL.n_reals + 1) * sizeof(double));
    return dv;
}

/* Propagates the seeds in dv and writes the derivatives of vr[0..n) to out; the
 * relations keep the values the evaluation gave them (the derivative of the branch taken).
 * fmi2Error with a message naming `function` and `what` where model.c cannot form them. */
static fmi2Status directional_result(ModelInstance *m, double *dv, const fmi2ValueReference *vr,
                                     size_t n, fmi2Real *out,
                                     int (*propagate)(ModelInstance *m, double *dv),
                                     const char *function, const char *what) {
    const EvaluationMode mode = m->mode;
    m->mode = MODE_CONTINUOUS;
    const int failed = propagate(m, dv) != MODEL_OK;
    m->mode = mode;
    if (failed) {
        log_message(m, fmi2Error, LOG_STATUS_ERROR, "%s: %s cannot be computed at t = %.17g",
                    function, what, m->time);
        return fmi2Error;
    }
    for (size_t k = 0; k < n; k++) out[k] = dv[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    CHECK("fmi2GetDirectionalDerivative",
          STATE_INITIALIZATION_MODE | STATE_EVENT_MODE | STATE_CONTINUOUS_TIME_MODE |
              STATE_STEP_COMPLETE | STATE_STEP_FAILED | STATE_TERMINATED,
          ANY_TYPE);
    if (!MODEL.directional) {
        log_message(m, fmi2Error, LOG_STATUS_ERROR,
                    "fmi2GetDirectionalDerivative: not supported (providesDirectionalDerivative "
                    "= false)%s%s", MODEL.no_directional ? ": " : "",
                    MODEL.no_directional ? MODEL.no_directional : "");
        return fmi2Error;
    }
    /* the initialisation's own derivatives, where it solves a problem of its own */
    const int initial = m->fmi_state == STATE_INITIALIZATION_MODE && MODEL.initial_equations;
    if (initial && !MODEL.directional_initial) {
        log_message(m, fmi2Error, LOG_STATUS_ERROR,
                    "fmi2GetDirectionalDerivative: not in Initialization Mode for this model: its "
                    "initial unknowns come from an initialisation problem of its own (initial "
                    "equations or fixed start values it solves for), whose derivatives the FMU "
                    "does not provide%s%s; they are available after fmi2ExitInitializationMode",
                    MODEL.no_directional_initial ? ": " : "",
                    MODEL.no_directional_initial ? MODEL.no_directional_initial : "");
        return fmi2Error;
    }
    if ((nKnown > 0 && (null_argument(m, "fmi2GetDirectionalDerivative", "vKnown_ref[]",
                                      vKnown_ref) ||
                        null_argument(m, "fmi2GetDirectionalDerivative", "dvKnown[]", dvKnown))) ||
        (nUnknown > 0 &&
         (null_argument(m, "fmi2GetDirectionalDerivative", "vUnknown_ref[]", vUnknown_ref) ||
          null_argument(m, "fmi2GetDirectionalDerivative", "dvUnknown[]", dvUnknown))))
        return fmi2Error;
    for (size_t k = 0; k < nKnown; k++) {
        const fmi2ValueReference vr = vKnown_ref[k];
        if (vr >= MODEL.n_reals || !strchr("si", MODEL.real_kinds[vr])) {
            log_message(m, fmi2Error, LOG_STATUS_ERROR,
                        "fmi2GetDirectionalDerivative: known value reference %u%s%s%s is not "
                        "a continuous state or an input (Real)", vr,
                        vr < MODEL.n_reals ? " (" : "",
                        vr < MODEL.n_reals ? MODEL.real_names[vr] : "",
                        vr < MODEL.n_reals ? ")" : "");
            return fmi2Error;
        }
        if (initial && MODEL.real_calculated && MODEL.real_calculated[vr] == '1') {
            log_message(m, fmi2Error, LOG_STATUS_ERROR,
                        "fmi2GetDirectionalDerivative: %s is no known in Initialization Mode: "
                        "the initialisation computes it (its start is no given value)",
                        MODEL.real_names[vr]);
            return fmi2Error;
        }
        if (!isfinite(dvKnown[k])) {
            log_message(m, fmi2Error, LOG_STATUS_ERROR,
                        "fmi2GetDirectionalDerivative: the seed of %s is not finite",
                        MODEL.real_names[vr]);
            return fmi2Error;
        }
    }
    for (size_t k = 0; k < nUnknown; k++) {
        if (vUnknown_ref[k] >= MODEL.n_reals) {
            log_message(m, fmi2Error, LOG_STATUS_ERROR,
                        "fmi2GetDirectionalDerivative: invalid value reference %u (the model has "
                        "%zu Real variables)", vUnknown_ref[k], MODEL.n_reals);
            return fmi2Error;
        }
    }
    fmi2Status status = update(m, "fmi2GetDirectionalDerivative");
    if (status != fmi2OK) return status;
    double *dv = directional_seeds(m);
    for (size_t k = 0; k < nKnown; k++) dv[vKnown_ref[k]] += dvKnown[k]; /* the time's: 0 */
    return directional_result(m, dv, vUnknown_ref, nUnknown, dvUnknown,
                              initial ? MODEL.directional_initial : MODEL.directional,
                              "fmi2GetDirectionalDerivative", "the directional derivatives");
}

/* ---- Model Exchange ---- */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    CHECK("fmi2EnterEventMode", STATE_EVENT_MODE | STATE_CONTINUOUS_TIME_MODE, fmi2ModelExchange);
    if (MODEL.n_delays > 0 && m->fmi_state == STATE_CONTINUOUS_TIME_MODE) {
        /* the left limit of the delayed values at the event */
        fmi2Status status = update(m, "fmi2EnterEventMode");
        if (status != fmi2OK) return status;
        if (record_delays(m, 1) != MODEL_OK) return model_failed(m);
    }
    m->fmi_state = STATE_EVENT_MODE;
    m->needs_evaluation = 1; /* relations are no longer frozen */
    RUNTIME(m)->states_changed = 0;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    CHECK("fmi2NewDiscreteStates", STATE_EVENT_MODE, fmi2ModelExchange);
    if (null_argument(m, "fmi2NewDiscreteStates", "eventInfo", eventInfo)) return fmi2Error;
    int changed, states_changed;
    if (event_iteration_step(m, &changed, &states_changed) != MODEL_OK) return model_failed(m);
    /* reported for the whole event, for importers that look only at the last call */
    RUNTIME(m)->states_changed |= states_changed;
    eventInfo->newDiscreteStatesNeeded = changed;
    eventInfo->terminateSimulation = RUNTIME(m)->terminate_requested != 0;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = RUNTIME(m)->states_changed;
    const double next = next_time_event(m);
    eventInfo->nextEventTimeDefined = isfinite(next);
    eventInfo->nextEventTime = isfinite(next) ? next : 0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    CHECK("fmi2EnterContinuousTimeMode", STATE_EVENT_MODE, fmi2ModelExchange);
    if (MODEL.n_delays > 0) { /* the right limit of the delayed values at the event */
        fmi2Status status = update(m, "fmi2EnterContinuousTimeMode");
        if (status != fmi2OK) return status;
        if (record_delays(m, 1) != MODEL_OK) return model_failed(m);
    }
    m->fmi_state = STATE_CONTINUOUS_TIME_MODE;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation) {
    UNUSED(noSetFMUStatePriorToCurrentPoint);
    CHECK("fmi2CompletedIntegratorStep", STATE_CONTINUOUS_TIME_MODE, fmi2ModelExchange);
    if (null_argument(m, "fmi2CompletedIntegratorStep", "enterEventMode", enterEventMode) ||
        null_argument(m, "fmi2CompletedIntegratorStep", "terminateSimulation", terminateSimulation))
        return fmi2Error;
    if (MODEL.n_delays > 0) { /* an accepted point of the delayed values' history */
        fmi2Status status = update(m, "fmi2CompletedIntegratorStep");
        if (status != fmi2OK) return status;
        if (record_delays(m, 0) != MODEL_OK) return model_failed(m);
    }
    /* no step events; but a time event the importer has stepped over is due now */
    *enterEventMode = time_reached(m->time, next_time_event(m));
    *terminateSimulation = RUNTIME(m)->terminate_requested != 0;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    CHECK("fmi2SetTime", STATE_EVENT_MODE | STATE_CONTINUOUS_TIME_MODE, fmi2ModelExchange);
    if (!valid_time(m, "fmi2SetTime", "time", time)) return fmi2Error;
    m->time = time;
    m->needs_evaluation = 1;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    CHECK("fmi2SetContinuousStates", STATE_CONTINUOUS_TIME_MODE, fmi2ModelExchange);
    if (nx != MODEL.n_states)
        return wrong_size(m, "fmi2SetContinuousStates", "nx", nx, MODEL.n_states);
    if (nx > 0 && null_argument(m, "fmi2SetContinuousStates", "x[]", x)) return fmi2Error;
    for (size_t k = 0; k < nx; k++) m->r[MODEL.state_vrs[k]] = x[k];
    m->needs_evaluation = 1;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    CHECK("fmi2GetDerivatives",
          STATE_EVENT_MODE | STATE_CONTINUOUS_TIME_MODE | STATE_TERMINATED | STATE_ERROR,
          fmi2ModelExchange);
    if (nx != MODEL.n_states)
        return wrong_size(m, "fmi2GetDerivatives", "nx", nx, MODEL.n_states);
    if (nx > 0 && null_argument(m, "fmi2GetDerivatives", "derivatives[]", derivatives))
        return fmi2Error;
    fmi2Status status = update(m, "fmi2GetDerivatives");
    if (status != fmi2OK) return status;
    for (size_t k = 0; k < nx; k++) derivatives[k] = m->r[MODEL.derivative_vrs[k]];
    return fmi2OK;
}

#define ME_GETTER_STATES                                                                  \
    (STATE_INITIALIZATION_MODE | STATE_EVENT_MODE | STATE_CONTINUOUS_TIME_MODE |        \
     STATE_TERMINATED | STATE_ERROR)

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    CHECK("fmi2GetEventIndicators", ME_GETTER_STATES, fmi2ModelExchange);
    if (ni != MODEL.n_event_indicators)
        return wrong_size(m, "fmi2GetEventIndicators", "ni", ni, MODEL.n_event_indicators);
    if (ni > 0 && null_argument(m, "fmi2GetEventIndicators", "eventIndicators[]", eventIndicators))
        return fmi2Error;
    fmi2Status status = update(m, "fmi2GetEventIndicators");
    if (status != fmi2OK) return status;
    memcpy(eventIndicators, m->z, ni * sizeof(double));
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    CHECK("fmi2GetContinuousStates", ME_GETTER_STATES, fmi2ModelExchange);
    if (nx != MODEL.n_states)
        return wrong_size(m, "fmi2GetContinuousStates", "nx", nx, MODEL.n_states);
    if (nx > 0 && null_argument(m, "fmi2GetContinuousStates", "x[]", x)) return fmi2Error;
    if (m->fmi_state == STATE_INITIALIZATION_MODE) { /* the initial equations may set states */
        fmi2Status status = update(m, "fmi2GetContinuousStates");
        if (status != fmi2OK) return status;
    }
    for (size_t k = 0; k < nx; k++) x[k] = m->r[MODEL.state_vrs[k]];
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    CHECK("fmi2GetNominalsOfContinuousStates",
          STATE_INSTANTIATED | STATE_EVENT_MODE | STATE_CONTINUOUS_TIME_MODE | STATE_TERMINATED |
              STATE_ERROR,
          fmi2ModelExchange);
    if (nx != MODEL.n_states)
        return wrong_size(m, "fmi2GetNominalsOfContinuousStates", "nx", nx, MODEL.n_states);
    if (nx > 0 && null_argument(m, "fmi2GetNominalsOfContinuousStates", "x_nominal[]", x_nominal))
        return fmi2Error;
    /* the declared nominal values (an importer's integrator scales its absolute tolerances by
     * them: fmpy's CVode takes rtol * nominal) */
    for (size_t k = 0; k < nx; k++) x_nominal[k] = MODEL.state_nominals ? MODEL.state_nominals[k] : 1.0;
    return fmi2OK;
}

/* ---- Co-Simulation ---- */

/* Checks the arguments of fmi2SetRealInputDerivatives and fmi2GetRealOutputDerivatives: the
 * pointers, every value reference a Real of one of `kinds` (`what` names them in the message)
 * and every order 1 (`why` says why not another).  Returns fmi2Error, logged, or fmi2OK. */
static fmi2Status check_derivative_arguments(ModelInstance *m, const char *function,
                                             const fmi2ValueReference vr[], size_t nvr,
                                             const fmi2Integer order[], const void *value,
                                             const char *kinds, const char *what,
                                             const char *why) {
    if (nvr > 0 && (null_argument(m, function, "vr[]", vr) ||
                    null_argument(m, function, "order[]", order) ||
                    null_argument(m, function, "value[]", value)))
        return fmi2Error;
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] >= MODEL.n_reals || !strchr(kinds, MODEL.real_kinds[vr[k]])) {
            log_message(m, fmi2Error, LOG_STATUS_ERROR,
                        "%s: value reference %u%s%s%s is not a Real %s", function,
                        shown_vr(m, MODEL.real_kinds, vr[k]), vr[k] < MODEL.n_reals ? " (" : "",
                        vr[k] < MODEL.n_reals ? MODEL.real_names[vr[k]] : "",
                        vr[k] < MODEL.n_reals ? ")" : "", what);
            return fmi2Error;
        }
        if (order[k] != 1) {
            log_message(m, fmi2Error, LOG_STATUS_ERROR,
                        "%s: derivative of order %d of %s refused: %s", function, (int)order[k],
                        MODEL.real_names[vr[k]], why);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

/* First-order input derivatives (canInterpolateInputs): from the current time on, input vr[k]
 * is its value now plus value[k] * (t - now) at every evaluation of the integration, until
 * fmi2SetReal sets it again (then it is held) or this function gives it another slope (from
 * the value it has reached).  Higher orders are refused: the FMU does not use them. */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    CHECK("fmi2SetRealInputDerivatives",
          STATE_INSTANTIATED | STATE_INITIALIZATION_MODE | STATE_STEP_COMPLETE, fmi2CoSimulation);
    if (check_derivative_arguments(m, "fmi2SetRealInputDerivatives", vr, nvr, order, value, "i",
                                   "input", "the FMU interpolates its inputs to first order only"))
        return fmi2Error;
    for (size_t k = 0; k < nvr; k++) {
        if (!isfinite(value[k])) {
            log_message(m, fmi2Error, LOG_STATUS_ERROR,
                        "fmi2SetRealInputDerivatives: the derivative of %s = %g is not finite",
                        MODEL.real_names[vr[k]], value[k]);
            return fmi2Error;
        }
    }
    RuntimeData *rt = RUNTIME(m);
    for (size_t k = 0; k < nvr; k++) {
        const size_t j = input_index(m, vr[k]);
        const double now = rt->input_slope[j] != 0
            ? rt->input_base[j] + rt->input_slope[j] * (m->time - rt->input_time[j])
            : m->r[vr[k]];
        rt->input_slope[j] = value[k];
        rt->input_base[j] = value[k] != 0 ? now : 0;
        rt->input_time[j] = value[k] != 0 ? m->time : 0;
        m->r[vr[k]] = now;
    }
    return fmi2OK;
}

/* First-order output derivatives (maxOutputDerivativeOrder = 1): dy/dt at the current time,
 * exactly (to rounding) from model.c's symbolic directional derivatives, with the states
 * moving along their derivatives, the inputs along their slopes (zero where held) and the
 * time by 1: dy/dt = dy/dx xdot + dy/du udot + dy/dt.  Relations keep the branch they have
 * taken.  Orders other than 1 are refused, naming the variable and the order. */
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    CHECK("fmi2GetRealOutputDerivatives",
          STATE_STEP_COMPLETE | STATE_STEP_FAILED | STATE_TERMINATED | STATE_ERROR,
          fmi2CoSimulation);
    if (!MODEL.directional || MODEL.no_output_derivatives) {
        const char *why = MODEL.directional ? MODEL.no_output_derivatives : MODEL.no_directional;
        log_message(m, fmi2Error, LOG_STATUS_ERROR,
                    "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder = "
                    "0)%s%s", why ? ": " : "", why ? why : "");
        return fmi2Error;
    }
    /* an output, or a state (an output state is a state to the runtime) */
    if (check_derivative_arguments(m, "fmi2GetRealOutputDerivatives", vr, nvr, order, value, "os",
                                   "output", "maxOutputDerivativeOrder = 1"))
        return fmi2Error;
    fmi2Status status = update(m, "fmi2GetRealOutputDerivatives");
    if (status != fmi2OK) return status;
    return directional_result(m, time_seeds(m, 1), vr, nvr, value, MODEL.directional,
                              "fmi2GetRealOutputDerivatives", "the derivatives");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    UNUSED(noSetFMUStatePriorToCurrentPoint);
    CHECK("fmi2DoStep", STATE_STEP_COMPLETE, fmi2CoSimulation);
    if (!(communicationStepSize > 0) || !isfinite(communicationStepSize)) {
        log_message(m, fmi2Error, LOG_STATUS_ERROR,
                    "fmi2DoStep: communicationStepSize = %g must be positive",
                    communicationStepSize);
        return fmi2Error;
    }
    if (!valid_time(m, "fmi2DoStep", "currentCommunicationPoint", currentCommunicationPoint))
        return fmi2Error;
    if (!(fabs(currentCommunicationPoint - m->time) <= time_tolerance(m->time))) {
        log_message(m, fmi2Error, LOG_STATUS_ERROR,
                    "fmi2DoStep: currentCommunicationPoint = %.17g, but the FMU is at t = %.17g",
                    currentCommunicationPoint, m->time);
        return fmi2Error;
    }
    const double t_end = currentCommunicationPoint + communicationStepSize;
    if (!valid_time(m, "fmi2DoStep", "the end of the step", t_end)) return fmi2Error;
    /* FMI 2.0: "If the environment tries to compute past stopTime the FMU has to return
     * fmi2Status = fmi2Error" */
    if (m->stop_time_defined && t_end > m->stop_time + time_tolerance(m->stop_time)) {
        log_message(m, fmi2Error, LOG_STATUS_ERROR,
                    "fmi2DoStep: the step from t = %.17g to %.17g goes past stopTime = %.17g, "
                    "the end of the experiment", currentCommunicationPoint, t_end, m->stop_time);
        return fmi2Error;
    }
    if (update(m, "fmi2DoStep") != fmi2OK) {
        log_message(m, fmi2Error, LOG_STATUS_ERROR,
                    "fmi2DoStep: the model cannot be evaluated at t = %.17g with the inputs and "
                    "parameters set at this communication point", m->time);
        return fmi2Error;
    }
    fmi2Status status = RUNTIME(m)->terminate_requested ? terminated_step(m)
                                                        : do_step(m, m->time, t_end);
    if (status == fmi2OK) return fmi2OK;
    if (status == fmi2Discard) {
        m->fmi_state = STATE_STEP_FAILED;
        return fmi2Discard;
    }
    return model_failed(m);
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    CHECK("fmi2CancelStep", STATE_STEP_COMPLETE | STATE_STEP_FAILED, fmi2CoSimulation);
    log_message(m, fmi2Error, LOG_STATUS_ERROR,
                "fmi2CancelStep: not allowed, fmi2DoStep never returns fmi2Pending");
    return fmi2Error;
}

#define STATUS_STATES (STATE_STEP_COMPLETE | STATE_STEP_FAILED | STATE_TERMINATED)

static fmi2Status status_not_available(ModelInstance *m, const char *function, fmi2StatusKind s) {
    log_message(m, fmi2Discard, LOG_STATUS_ERROR,
                "%s: status kind %d is not available (fmi2DoStep never returns fmi2Pending)",
                function, (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    UNUSED(value);
    CHECK("fmi2GetStatus", STATUS_STATES, fmi2CoSimulation);
    return status_not_available(m, "fmi2GetStatus", s);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    CHECK("fmi2GetRealStatus", STATUS_STATES, fmi2CoSimulation);
    if (s != fmi2LastSuccessfulTime) return status_not_available(m, "fmi2GetRealStatus", s);
    if (null_argument(m, "fmi2GetRealStatus", "value", value)) return fmi2Error;
    *value = m->time; /* a discarded step leaves the instance at the last accepted point */
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    UNUSED(value);
    CHECK("fmi2GetIntegerStatus", STATUS_STATES, fmi2CoSimulation);
    return status_not_available(m, "fmi2GetIntegerStatus", s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    CHECK("fmi2GetBooleanStatus", STATUS_STATES, fmi2CoSimulation);
    if (s != fmi2Terminated) return status_not_available(m, "fmi2GetBooleanStatus", s);
    if (null_argument(m, "fmi2GetBooleanStatus", "value", value)) return fmi2Error;
    /* terminate() ended the step; any other discarded step may succeed with a smaller
     * communication step */
    *value = RUNTIME(m)->terminate_requested ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    UNUSED(value);
    CHECK("fmi2GetStringStatus", STATUS_STATES, fmi2CoSimulation);
    return status_not_available(m, "fmi2GetStringStatus", s);
}
