/* runtime.h - declarations shared by the files of the FMI 2.0 runtime (not seen by model.c).
 *
 * The runtime keeps its private data in the struct RuntimeData that ModelInstance.solver points
 * to: the integrator workspace and the little bookkeeping model.h need not expose.
 *
 * Memory of an instance (all from the importer's allocateMemory, sizes fixed at instantiation):
 *   persistent block - everything an FMU state must capture: r, pre_r, z, the Rosenbrock
 *                      Jacobian, the time events' thresholds, the samples' starts, intervals
 *                      and next instants, the delays' histories, before_r (doubles), then i,
 *                      pre_i, b, pre_b, rel, cond, pre_cond, the time events' values and
 *                      whether they are pending, the delays' history positions, before_i,
 *                      before_b (ints);
 *   scratch block    - recomputed before use: Newton workspace, integrator stages, df/dt,
 *                      W = I - h*d*J;
 *                      and which variables fmi2SetReal has warned about.
 * An FMU state is a header with the scalars of the instance followed by a copy of the persistent
 * block, so fmi2Get/SetFMUstate and (de)serialisation are plain copies. */
#ifndef FMU_RUNTIME_H
#define FMU_RUNTIME_H

#include <float.h>
#include <setjmp.h> /* before the pragma below: longjmp is the C library's */
#include <stdarg.h>
#include "fmi2Functions.h" /* first, so the fmi2 functions keep their default visibility */

/* Everything else is internal to the shared object: several FMUs built from this runtime can be
 * loaded into one process without their MODEL, rel_gt, ... binding to each other.  The linker
 * keeps the most restrictive visibility, so this also hides the definitions in model.c. */
#if defined(__GNUC__) && !defined(_WIN32)
#pragma GCC visibility push(hidden)
#endif

#include "model.h"

/* FMI 2.0 states (bit masks, so the allowed states of a function are one int). */
enum {
    STATE_INSTANTIATED = 1 << 0,
    STATE_INITIALIZATION_MODE = 1 << 1,
    STATE_EVENT_MODE = 1 << 2,
    STATE_CONTINUOUS_TIME_MODE = 1 << 3,
    STATE_STEP_COMPLETE = 1 << 4,
    STATE_STEP_FAILED = 1 << 5,
    STATE_TERMINATED = 1 << 6,
    STATE_ERROR = 1 << 7
};

/* Rosenbrock23 renews a Jacobian after SLOW_STEPS steps that could not grow (cosimulation.c:
 * jacobian_policy), that number doubled for each renewal in a row that found the Jacobian
 * unchanged, at most SLOW_BACKOFF_MAX times. */
#define SLOW_STEPS 3
#define SLOW_BACKOFF_MAX 5

/* A time event at T has come at t >= T - TIME_EVENT_TOLERANCE * max(1, |T|): an importer's
 * time arithmetic (start + n * step) and the runtime's (one rounding) may differ by an ulp or
 * two, and an event must not be missed, or met again in a step too short to take, for that. */
#define TIME_EVENT_TOLERANCE (16 * DBL_EPSILON)

/* The history of a delay: points at least delay_max / DELAY_RESOLUTION apart (closer ones at
 * events: both limits of a jump), DELAY_CAPACITY of them (the window of delay_max and room for
 * the points of events in it). */
#define DELAY_RESOLUTION 1000
#define DELAY_CAPACITY 1280

typedef struct {
    /* --- saved in FMU states (see fmi2_api.c) --- */
    double h;                    /* next step size of the adaptive integrators; 0: estimate one */
    int jacobian_valid;          /* jacobian may be reused by Rosenbrock23 */
    int jacobian_age;            /* steps accepted with the current Jacobian */
    int slow_steps;              /* steps with an old Jacobian that could not grow */
    int slow_backoff;            /* renewals in a row that found the Jacobian unchanged (up to
                                  * SLOW_BACKOFF_MAX): the slow steps that renew it double */
    double h_restart;            /* the step size the first step of the last communication step
                                  * allowed: where the next one starts at most; 0: none */
    double w_h;                  /* the step w was (or is to be) factored for; 0: none */
    int parameters_changed;      /* a tunable parameter was set: calculate_parameters first */
    int initial_event;           /* in the event iteration that ends the initialisation, where
                                  * the when-statements whose condition reads initial() fire */
    int states_changed;          /* a when-clause reinitialised a state in this event (ME) */
    int terminate_requested;     /* terminate() was executed: 1 + its message number; 0: not */

    /* --- persistent block --- */
    void *persistent;
    size_t persistent_size;
    double *jacobian;            /* n_states x n_states, row major, df/dx at the step start */
    double *threshold;           /* n_time_events: the thresholds at the last event (NaN: none) */
    int *time_value;             /* n_time_events: the relations' values since the last event */
    int *time_pending;           /* n_time_events: the relation changes at its threshold next */
    double *sample_start, *sample_interval; /* n_samples, at the last event (interval 0: none) */
    double *sample_next;         /* n_samples: j of the next instant start + j*interval */
    /* delays: the last value evaluated and delay_max; the history of each, a ring of
     * DELAY_CAPACITY times and values from delay_first (oldest) on, delay_count points;
     * delay_dropped: points were dropped from it (it no longer starts at the start time) */
    double *delay_value, *delay_max, *delay_times, *delay_values;
    int *delay_first, *delay_count, *delay_dropped;
    /* inputs interpolated over a communication step (fmi2SetRealInputDerivatives, first
     * order): while input_slope[k] is not 0, input input_vrs[k] is input_base[k] +
     * input_slope[k] * (time - input_time[k]) at every evaluation (n_inputs each) */
    double *input_base, *input_slope, *input_time;

    /* --- scratch block --- */
    void *scratch;
    double *x0, *f0, *x1, *f1;   /* states and derivatives at the step start and end */
    double *dfdt;                /* n_states, df/dt at the step start (renewed every step) */
    double *xt, *ft;             /* a trial point and its derivatives */
    double *k1, *k2, *k3, *k4, *k5, *k6; /* Runge-Kutta / Rosenbrock stages */
    double *w;                   /* LU factors of W = I - w_h*d*J restricted to the dynamic
                                  * states (n_dynamic x n_dynamic, see solve_w in
                                  * cosimulation.c) */
    int w_factored;              /* w holds the factors for jacobian and w_h */
    size_t n_dynamic;            /* states with a nonzero column of df/dx */
    size_t *dynamic;             /* n_states indices: those n_dynamic first, then the
                                  * quadratures (states no derivative depends on) */
    double *w_rhs;               /* n_dynamic: right-hand side and solution of a solve with w */
    double *z0, *z1;             /* event indicators at the step start and end */
    double *r_saved;             /* all Reals at the step start, restored after a failed try */
    double *seeds;               /* n_reals + 1: directional()'s seeds and results (df/dt,
                                  * fmi2GetDirectionalDerivative, the output derivatives) */
    int *pivots;                 /* row permutation of w */
    int *rel_saved;              /* the relations before an event iteration */
    int *time_value_saved;       /* the time relations before an event iteration */
    int *newton_pivots;          /* row permutation of the Newton Jacobian (in newton_work) */
    /* per loop relation (events.c: loop_gt ...): its difference at the last evaluation, and
     * |lhs| + |rhs|, by which newton.c tells a solution on the relation's boundary */
    double *relation_difference, *relation_scale;
    /* solve_linear's blocks, by slot: the last matrix A and its LU factors (2 n^2 doubles from
     * linear_offsets[slot]), their pivots (n ints from linear_pivot_offsets[slot]), and
     * whether they are there (linear_factored).  Derived data, not part of FMU states. */
    double *linear_cache;
    int *linear_pivots;
    size_t *linear_offsets, *linear_pivot_offsets;
    unsigned char *linear_factored;
    fmi2ValueReference *checked; /* Reals that must stay finite: states, derivatives, outputs */
    size_t n_checked;
    fmi2ValueReference *discrete_reals; /* the discrete Reals (kind 'x'), in ascending order:
                                         * what an event iteration step compares and keeps */
    size_t n_discrete_reals;
    fmi2ValueReference *input_vrs; /* the Real inputs (kind 'i'), in ascending order */
    size_t n_inputs;
    unsigned char *range_warned; /* n_reals: fmi2SetReal has warned about a value out of range */
    unsigned char *assertion_warned; /* n_assertions: a warning-level assert() has been logged */

    /* Work counters since instantiation (not part of FMU states), logged under logInfo at the
     * end of every fmi2DoStep: what the integrators cost. */
    struct {
        unsigned long evaluations;    /* evaluate_model calls (integrator, events, getters) */
        unsigned long jacobians;      /* finite-difference Jacobians (Rosenbrock23, Rodas4) */
        unsigned long factorizations; /* LU factorisations of W = I - w_h*d*J */
        unsigned long steps;          /* accepted integration steps */
        unsigned long rejected;       /* steps rejected by the error test or a model failure */
        unsigned long events;         /* state events located inside fmi2DoStep */
        unsigned long linear_solves;  /* solve_linear calls, and how many of them factored */
        unsigned long linear_factorizations; /* A, which an unchanged A does not */
        unsigned long piece_solves;   /* nonlinear blocks solved on a piece of their relations
                                       * (newton.c: where Newton failed from the guess) */
    } count;

    /* While the integrator tries a step, model errors are expected (it retries with a smaller
     * step): the first of a try is kept here instead of being logged (logInfo only), and
     * becomes part of the message that reports a discarded step (cosimulation.c). */
    int quiet;
    char message[1024];
    /* Inside a mixed block's trials (mixed_trials_begin, newton.c), how deep: a model error is
     * kept in trial_message, the first one, and not logged. */
    int trying;
    char trial_message[1024];
    /* a runtime service called by the model (sample_tick, delayed) found a value it cannot take,
     * and logged it: the evaluation fails */
    int service_failed;
} RuntimeData;

#define RUNTIME(m) ((RuntimeData *)(m)->solver)

/* logging.c */
void log_message(ModelInstance *m, fmi2Status status, const char *category, const char *format,
                 ...);
#define log_info(m, ...) \
    do { if ((m)->logging_on) log_message((m), fmi2OK, LOG_INFO, __VA_ARGS__); } while (0)

/* lu.c: dense LU factorisation with partial pivoting, in place, row major.  lu_factor returns
 * MODEL_ERROR if a pivot is zero or not finite. */
int lu_factor(double *a, size_t n, int *pivots);
void lu_solve(const double *lu, size_t n, const int *pivots, double *b);

/* events.c */
/* evaluate() at the current time, states and mode (calculate_parameters first if a tunable
 * parameter changed); then checks that states, derivatives and outputs are finite. */
int evaluate_model(ModelInstance *m);
/* The initialisation problem at m->time: calculate_parameters and initialize() in MODE_EVENT. */
int initialize_model(ModelInstance *m);
/* One event iteration (evaluate in MODE_EVENT, fire the when-clauses, then pre := current for
 * the discrete variables and conditions); *changed is set if a discrete variable or a state
 * (reinit) changed, *states_changed if a state did. */
int event_iteration_step(ModelInstance *m, int *changed, int *states_changed);
/* Event iterations until no discrete variable changes (at most MAX_EVENT_ITERATIONS).  If
 * changed is not NULL, it tells whether the event changed the dynamics: a tunable parameter (set
 * before), a relation, a discrete variable or a state (reinit). */
int event_iteration(ModelInstance *m, int *changed);

/* Whether an input ramps over the step (fmi2SetRealInputDerivatives): the model then depends
 * on the time through it, whatever MODEL.autonomous says. */
int inputs_ramp(const ModelInstance *m);

/* The instance's seeds of directional() (rt->seeds, n_reals + 1) for the derivative in time:
 * all zero but the time's 1 and the inputs' slopes, and with along_states each state's its
 * derivative (the total derivative, fmi2GetRealOutputDerivatives) or not (the partial one,
 * Rosenbrock23's df/dt). */
double *time_seeds(ModelInstance *m, int along_states);

/* The earliest time event after m->time (a time event's threshold, a sample's next instant);
 * INFINITY if there is none. */
double next_time_event(ModelInstance *m);
/* Whether an event at T has come at time t (TIME_EVENT_TOLERANCE). */
int time_reached(double t, double T);

/* delays.c */
/* Records the delays' values of the last evaluation at m->time in their histories; at an event
 * (`event` set) also a point closer than the resolution to the last one (the limits of a jump).
 * Returns MODEL_ERROR (logged) if a history is full. */
int record_delays(ModelInstance *m, int event);
/* Why the delay histories of a state cannot have been saved (NULL: they can), at time t. */
const char *delay_history_problem(const double *times, const double *values, const int *first,
                                  const int *count, const int *dropped, double t);

/* cosimulation.c */
fmi2Status do_step(ModelInstance *m, double t_start, double t_end);
/* The end of fmi2DoStep after terminate(): logs its message, returns fmi2Discard. */
fmi2Status terminated_step(ModelInstance *m);

#if defined(__GNUC__) && !defined(_WIN32)
#pragma GCC visibility pop
#endif

#endif /* FMU_RUNTIME_H */
