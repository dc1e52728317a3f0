/* fmi2_api.c - the FMI 2.0 API for Model Exchange and Co-Simulation, and its state machine.
 *
 * Every function first checks that it may be called in the instance's state (the tables of the
 * FMI 2.0.x standard, sections 3.2.3 and 4.2.4, as in the Reference FMUs).  A call in the wrong
 * state, with an invalid value reference or a NULL argument returns fmi2Error and leaves the
 * instance as it was; a failure of the model itself (a Newton block, a NaN, an event iteration)
 * puts the instance into the error state, from which only the getters, fmi2Reset,
 * fmi2SetFMUstate and fmi2FreeInstance lead on.
 *
 * Evaluation is lazy: the setters only mark the instance, the getters evaluate when needed. */
#include <math.h>
#include <stdio.h>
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
        log_message(m, fmi2Error, "logStatusError", "%s: not allowed in %s", function,
                    m->type == fmi2ModelExchange ? "Model Exchange" : "Co-Simulation");
        return 0;
    }
    if (!(m->fmi_state & states)) {
        log_message(m, fmi2Error, "logStatusError", "%s: not allowed in state %s", function,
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
    log_message(m, fmi2Error, "logStatusError", "%s: %s is NULL", function, name);
    return 1;
}

static fmi2Status wrong_size(ModelInstance *m, const char *function, const char *name,
                             size_t given, size_t expected) {
    log_message(m, fmi2Error, "logStatusError", "%s: %s = %zu, but the model has %zu", function,
                name, given, expected);
    return fmi2Error;
}

static fmi2Status model_failed(ModelInstance *m) {
    m->fmi_state = STATE_ERROR;
    return fmi2Error;
}

/* Brings the variables up to date after fmi2Set*, fmi2SetTime, fmi2SetContinuousStates. */
static fmi2Status update(ModelInstance *m) {
    if (!m->needs_evaluation) return fmi2OK;
    int status;
    switch (m->fmi_state) {
    case STATE_INITIALIZATION_MODE: status = initialize_model(m); break;
    case STATE_STEP_COMPLETE: { /* new inputs or parameters at a communication point: an event */
        /* Rosenbrock23 keeps its Jacobian across a change of continuous inputs (it is a
         * W-method, and renews a Jacobian that has become inaccurate), not across a change of
         * the dynamics */
        int changed = 1;
        status = event_iteration(m, &changed);
        if (changed) RUNTIME(m)->jacobian_valid = 0;
        break;
    }
    case STATE_EVENT_MODE:
        m->mode = MODE_EVENT;
        status = evaluate_model(m);
        break;
    default:
        m->mode = MODE_CONTINUOUS;
        status = evaluate_model(m);
        break;
    }
    if (status == MODEL_OK) return fmi2OK;
    /* between events the importer can retry with a smaller step (FMI 2.0, 2.1.3 fmi2Discard) */
    if (m->fmi_state == STATE_CONTINUOUS_TIME_MODE) return fmi2Discard;
    return model_failed(m);
}

/* ---- instances ---- */

/* The next count elements of size bytes in a block; blocks hold doubles first, then ints. */
static void *carve(char **cursor, size_t count, size_t size) {
    void *p = *cursor;
    *cursor += count * size;
    return p;
}

static void reset_instance(ModelInstance *m) {
    RuntimeData *rt = RUNTIME(m);
    memset(rt->persistent, 0, rt->persistent_size);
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
    rt->w_h = 0;
    rt->w_factored = 0;
    rt->parameters_changed = 1;
    rt->states_changed = 0;
    rt->quiet = 0;
    rt->message[0] = '\0';
    memset(&rt->count, 0, sizeof(rt->count));
    MODEL.set_start_values(m);
}

static void free_instance(ModelInstance *m) {
    const fmi2CallbackFunctions *cb = m->callbacks;
    RuntimeData *rt = RUNTIME(m);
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
    for (size_t k = 0; k < MODEL.n_states; k++)
        if (MODEL.state_vrs[k] >= MODEL.n_reals || MODEL.derivative_vrs[k] >= MODEL.n_reals)
            return "a state or derivative value reference >= n_reals";
    return NULL;
}

static void allocate_blocks(ModelInstance *m) {
    const fmi2CallbackFunctions *cb = m->callbacks;
    RuntimeData *rt = RUNTIME(m);
    const size_t nr = MODEL.n_reals, ni = MODEL.n_integers, nb = MODEL.n_booleans;
    const size_t nx = MODEL.n_states, nz = MODEL.n_event_indicators;
    const size_t nc = MODEL.n_when_conditions, nn = MODEL.max_block_size;

    rt->n_checked = 0;
    for (size_t vr = 0; vr < nr; vr++)
        if (strchr("sdo", MODEL.real_kinds[vr])) rt->n_checked++;

    rt->persistent_size = (2 * nr + nz + nx * nx + nx) * sizeof(double) +
                          (2 * ni + 2 * nb + nz + 2 * nc) * sizeof(int);
    size_t scratch_size = (nn * (nn + 6) + 11 * nx + nx * nx + 2 * nz + nr) * sizeof(double) +
                          (nx + nn + nz) * sizeof(int) + rt->n_checked * sizeof(fmi2ValueReference) +
                          nx * sizeof(size_t);
    rt->persistent = cb->allocateMemory(1, rt->persistent_size);
    rt->scratch = cb->allocateMemory(1, scratch_size + 1);
    if (!rt->persistent || !rt->scratch) return;

    char *p = rt->persistent;
    m->r = carve(&p, nr, sizeof(double));
    m->pre_r = carve(&p, nr, sizeof(double));
    m->z = carve(&p, nz, sizeof(double));
    rt->jacobian = carve(&p, nx * nx, sizeof(double));
    rt->dfdt = carve(&p, nx, sizeof(double));
    m->i = carve(&p, ni, sizeof(int));
    m->pre_i = carve(&p, ni, sizeof(int));
    m->b = carve(&p, nb, sizeof(int));
    m->pre_b = carve(&p, nb, sizeof(int));
    m->rel = carve(&p, nz, sizeof(int));
    m->cond = carve(&p, nc, sizeof(int));
    m->pre_cond = carve(&p, nc, sizeof(int));

    p = rt->scratch;
    m->newton_work = carve(&p, nn * (nn + 6), sizeof(double));
    double **vectors[] = {&rt->x0, &rt->f0, &rt->x1, &rt->f1, &rt->xt,
                          &rt->ft, &rt->k1, &rt->k2, &rt->k3, &rt->k4};
    for (size_t k = 0; k < sizeof(vectors) / sizeof(vectors[0]); k++)
        *vectors[k] = carve(&p, nx, sizeof(double));
    rt->w = carve(&p, nx * nx, sizeof(double));
    rt->w_rhs = carve(&p, nx, sizeof(double));
    rt->dynamic = carve(&p, nx, sizeof(size_t));
    rt->n_dynamic = 0; /* the dynamic states first, then the quadratures */
    for (size_t j = 0; j < nx; j++)
        if (!MODEL.zero_jacobian_column || !MODEL.zero_jacobian_column[j])
            rt->dynamic[rt->n_dynamic++] = j;
    for (size_t j = 0, q = rt->n_dynamic; j < nx; j++)
        if (MODEL.zero_jacobian_column && MODEL.zero_jacobian_column[j]) rt->dynamic[q++] = j;
    rt->z0 = carve(&p, nz, sizeof(double));
    rt->z1 = carve(&p, nz, sizeof(double));
    rt->r_saved = carve(&p, nr, sizeof(double));
    rt->pivots = carve(&p, nx, sizeof(int));
    rt->rel_saved = carve(&p, nz, sizeof(int));
    rt->newton_pivots = carve(&p, nn, sizeof(int));
    rt->checked = carve(&p, rt->n_checked, sizeof(fmi2ValueReference));
    size_t k = 0;
    for (size_t vr = 0; vr < nr; vr++)
        if (strchr("sdo", MODEL.real_kinds[vr])) rt->checked[k++] = (fmi2ValueReference)vr;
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
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logError", "%s",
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
    if (!name_copy || !m->solver || !RUNTIME(m)->persistent || !RUNTIME(m)->scratch) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logError", "%s",
                          "fmi2Instantiate: out of memory");
        free_instance(m);
        return NULL;
    }
    reset_instance(m);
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
    /* errors are always logged; the categories only decide about logInfo */
    int info = nCategories == 0;
    for (size_t k = 0; k < nCategories; k++) {
        const char *category = categories[k] ? categories[k] : "NULL";
        if (strcmp(category, "logInfo") == 0) {
            info = 1;
        } else if (strcmp(category, "logError") != 0 && strcmp(category, "logStatusError") != 0) {
            log_message(m, fmi2Error, "logStatusError", "fmi2SetDebugLogging: unknown category %s",
                        category);
            return fmi2Error;
        }
    }
    m->logging_on = loggingOn && info;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined,
                               fmi2Real stopTime) {
    CHECK("fmi2SetupExperiment", STATE_INSTANTIATED, ANY_TYPE);
    m->tolerance = (toleranceDefined && tolerance > 0) ? tolerance : DEFAULT_TOLERANCE;
    m->time = startTime;
    m->stop_time_defined = stopTimeDefined;
    m->stop_time = stopTime;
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
    /* consistent discrete variables; the first iteration sets pre_cond = cond, so a
     * when-clause fires at the start only if its condition changes during the iteration */
    if (event_iteration(m, NULL) != MODEL_OK) return model_failed(m);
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

/* Checks the arguments of fmi2Get*: pointers and value references. */
static fmi2Status check_get(ModelInstance *m, const char *function, const fmi2ValueReference vr[],
                            size_t nvr, const void *value, size_t n, const char *type) {
    if (nvr == 0) return fmi2OK;
    if (null_argument(m, function, "vr[]", vr) || null_argument(m, function, "value[]", value))
        return fmi2Error;
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] >= n) {
            log_message(m, fmi2Error, "logStatusError",
                        "%s: invalid value reference %u (the model has %zu %s variables)",
                        function, vr[k], n, type);
            return fmi2Error;
        }
    }
    return update(m);
}

/* FMI 2.0 tables: who may be set when.  Inputs always (the masks restrict them further);
 * tunable parameters except in continuous-time mode.  Before the end of the initialisation also
 * the variables that may have initial = "exact" or "approx" (their start values): states,
 * locals (guesses of iteration variables) and discrete locals (pre() at the start); model.h does
 * not say which of them are "calculated", so those are accepted too and overwritten by the
 * initialisation.  States change afterwards only through fmi2SetContinuousStates.  Outputs,
 * derivatives, calculated parameters and constants can never be set. */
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
                            const char *kinds, const char *const *names) {
    if (nvr == 0) return fmi2OK;
    if (null_argument(m, function, "vr[]", vr) || null_argument(m, function, "value[]", value))
        return fmi2Error;
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] >= n) {
            log_message(m, fmi2Error, "logStatusError",
                        "%s: invalid value reference %u (the model has %zu %s variables)",
                        function, vr[k], n, type);
            return fmi2Error;
        }
        if (!settable(m, kinds[vr[k]])) {
            log_message(m, fmi2Error, "logStatusError",
                        "%s: cannot set %s (value reference %u, %s) in state %s", function,
                        names[vr[k]], vr[k], kind_name(kinds[vr[k]]), state_name(m->fmi_state));
            return fmi2Error;
        }
    }
    return fmi2OK;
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

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    CHECK("fmi2SetReal",
          STATE_INSTANTIATED | STATE_INITIALIZATION_MODE | STATE_EVENT_MODE |
              STATE_CONTINUOUS_TIME_MODE | STATE_STEP_COMPLETE,
          ANY_TYPE);
    if (check_set(m, "fmi2SetReal", vr, nvr, value, MODEL.n_reals, "Real", MODEL.real_kinds,
                  MODEL.real_names) != fmi2OK)
        return fmi2Error;
    for (size_t k = 0; k < nvr; k++) {
        if (m->r[vr[k]] == value[k]) continue;
        m->r[vr[k]] = value[k];
        mark_changed(m, MODEL.real_kinds[vr[k]]);
    }
    return fmi2OK;
}

#define SETTER_STATES \
    (STATE_INSTANTIATED | STATE_INITIALIZATION_MODE | STATE_EVENT_MODE | STATE_STEP_COMPLETE)

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    CHECK("fmi2SetInteger", SETTER_STATES, ANY_TYPE);
    if (check_set(m, "fmi2SetInteger", vr, nvr, value, MODEL.n_integers, "Integer",
                  MODEL.integer_kinds, MODEL.integer_names) != fmi2OK)
        return fmi2Error;
    for (size_t k = 0; k < nvr; k++) {
        if (m->i[vr[k]] == value[k]) continue;
        m->i[vr[k]] = value[k];
        mark_changed(m, MODEL.integer_kinds[vr[k]]);
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    CHECK("fmi2SetBoolean", SETTER_STATES, ANY_TYPE);
    if (check_set(m, "fmi2SetBoolean", vr, nvr, value, MODEL.n_booleans, "Boolean",
                  MODEL.boolean_kinds, MODEL.boolean_names) != fmi2OK)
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
    return check_set(m, "fmi2SetString", vr, nvr, value, 0, "String", "", NULL);
}

/* ---- FMU states: a header with the scalars, then a copy of the persistent block ---- */

#define STATE_MAGIC 0x464d5553u /* "FMUS" */

typedef struct {
    unsigned int magic, guid_hash;
    size_t size; /* of header and data */
    double time, tolerance, stop_time, h, w_h;
    int type, fmi_state, mode, needs_evaluation, stop_time_defined, jacobian_valid, jacobian_age,
        slow_steps, parameters_changed, states_changed;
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
        log_message(m, fmi2Error, "logStatusError",
                    "%s: the FMU state does not belong to this model and instance type",
                    function);
        return 0;
    }
    return 1;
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
    s->parameters_changed = rt->parameters_changed;
    s->states_changed = rt->states_changed;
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
    rt->parameters_changed = s->parameters_changed;
    rt->states_changed = s->states_changed;
    memcpy(rt->persistent, s + 1, rt->persistent_size);
}

/* A state to write into: the importer's earlier one (which it may hand back for reuse), or a new
 * allocation. */
static FmuState *state_buffer(ModelInstance *m, const char *function, fmi2FMUstate *FMUstate) {
    if (*FMUstate) return valid_state(m, function, *FMUstate) ? *FMUstate : NULL;
    FmuState *s = m->callbacks->allocateMemory(1, state_size(m));
    if (!s) log_message(m, fmi2Error, "logError", "%s: out of memory", function);
    return s;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK("fmi2GetFMUstate", ALL_STATES, ANY_TYPE);
    if (null_argument(m, "fmi2GetFMUstate", "FMUstate", FMUstate)) return fmi2Error;
    FmuState *s = state_buffer(m, "fmi2GetFMUstate", FMUstate);
    if (!s) return fmi2Error;
    save_state(m, s);
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    CHECK("fmi2SetFMUstate", ALL_STATES, ANY_TYPE);
    if (null_argument(m, "fmi2SetFMUstate", "FMUstate", FMUstate) ||
        !valid_state(m, "fmi2SetFMUstate", FMUstate))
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
    FmuState header; /* the bytes need not be aligned: check a copy of the header */
    memcpy(&header, serializedState, sizeof(header));
    if (!valid_state(m, "fmi2DeSerializeFMUstate", &header)) return fmi2Error;
    FmuState *s = state_buffer(m, "fmi2DeSerializeFMUstate", FMUstate);
    if (!s) return fmi2Error;
    memcpy(s, serializedState, size);
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    UNUSED(vUnknown_ref);
    UNUSED(nUnknown);
    UNUSED(vKnown_ref);
    UNUSED(nKnown);
    UNUSED(dvKnown);
    UNUSED(dvUnknown);
    CHECK("fmi2GetDirectionalDerivative", GETTER_STATES, ANY_TYPE);
    log_message(m, fmi2Error, "logStatusError",
                "fmi2GetDirectionalDerivative: not supported (providesDirectionalDerivative = "
                "false)");
    return fmi2Error;
}

/* ---- Model Exchange ---- */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    CHECK("fmi2EnterEventMode", STATE_EVENT_MODE | STATE_CONTINUOUS_TIME_MODE, fmi2ModelExchange);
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
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = RUNTIME(m)->states_changed;
    eventInfo->nextEventTimeDefined = fmi2False; /* time events are relations on time */
    eventInfo->nextEventTime = 0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    CHECK("fmi2EnterContinuousTimeMode", STATE_EVENT_MODE, fmi2ModelExchange);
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
    *enterEventMode = fmi2False; /* no step events: all events are state events */
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    CHECK("fmi2SetTime", STATE_EVENT_MODE | STATE_CONTINUOUS_TIME_MODE, fmi2ModelExchange);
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
    fmi2Status status = update(m);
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
    fmi2Status status = update(m);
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
        fmi2Status status = update(m);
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
    for (size_t k = 0; k < nx; k++) x_nominal[k] = 1.0;
    return fmi2OK;
}

/* ---- Co-Simulation ---- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    UNUSED(vr);
    UNUSED(nvr);
    UNUSED(order);
    UNUSED(value);
    CHECK("fmi2SetRealInputDerivatives",
          STATE_INSTANTIATED | STATE_INITIALIZATION_MODE | STATE_STEP_COMPLETE, fmi2CoSimulation);
    log_message(m, fmi2Error, "logStatusError",
                "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs = false)");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    UNUSED(vr);
    UNUSED(nvr);
    UNUSED(order);
    UNUSED(value);
    CHECK("fmi2GetRealOutputDerivatives",
          STATE_STEP_COMPLETE | STATE_STEP_FAILED | STATE_TERMINATED | STATE_ERROR,
          fmi2CoSimulation);
    log_message(m, fmi2Error, "logStatusError",
                "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder = 0)");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    UNUSED(noSetFMUStatePriorToCurrentPoint);
    CHECK("fmi2DoStep", STATE_STEP_COMPLETE, fmi2CoSimulation);
    if (!(communicationStepSize > 0) || !isfinite(communicationStepSize)) {
        log_message(m, fmi2Error, "logStatusError",
                    "fmi2DoStep: communicationStepSize = %g must be positive",
                    communicationStepSize);
        return fmi2Error;
    }
    if (fabs(currentCommunicationPoint - m->time) > 1e-9 * fmax(1.0, fabs(m->time))) {
        log_message(m, fmi2Error, "logStatusError",
                    "fmi2DoStep: currentCommunicationPoint = %.17g, but the FMU is at t = %.17g",
                    currentCommunicationPoint, m->time);
        return fmi2Error;
    }
    if (update(m) != fmi2OK) {
        log_message(m, fmi2Error, "logStatusError",
                    "fmi2DoStep: the model cannot be evaluated at t = %.17g with the inputs and "
                    "parameters set at this communication point", m->time);
        return fmi2Error;
    }
    fmi2Status status = do_step(m, m->time, currentCommunicationPoint + communicationStepSize);
    if (status == fmi2OK) return fmi2OK;
    if (status == fmi2Discard) {
        m->fmi_state = STATE_STEP_FAILED;
        return fmi2Discard;
    }
    return model_failed(m);
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    CHECK("fmi2CancelStep", STATE_STEP_COMPLETE | STATE_STEP_FAILED, fmi2CoSimulation);
    log_message(m, fmi2Error, "logStatusError",
                "fmi2CancelStep: not allowed, fmi2DoStep never returns fmi2Pending");
    return fmi2Error;
}

#define STATUS_STATES (STATE_STEP_COMPLETE | STATE_STEP_FAILED | STATE_TERMINATED)

static fmi2Status status_not_available(ModelInstance *m, const char *function, fmi2StatusKind s) {
    log_message(m, fmi2Discard, "logStatusError",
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
    *value = fmi2False; /* a discarded step may succeed with a smaller communication step */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    UNUSED(value);
    CHECK("fmi2GetStringStatus", STATUS_STATES, fmi2CoSimulation);
    return status_not_available(m, "fmi2GetStringStatus", s);
}
