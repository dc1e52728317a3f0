/* model.h - the contract between a generated model (model.c) and the shared FMI 2.0 runtime.
 *
 * The exporter prints one small model.c per FMU: the model's variables, its sorted equations
 * and its functions.  Everything else - the FMI 2.0 API and its state machine, the
 * Co-Simulation integrators, event location, the nonlinear solver, logging - is written once in
 * this directory and compiled together with model.c (the layout of the Modelica Association's
 * Reference FMUs).
 *
 * Storage: every Real, Integer and Boolean variable of the model lives in one array per base
 * type (r, i, b) indexed by its FMI value reference.  The generated code reads and writes them
 * through these arrays only; it keeps no static or global state, so instances are independent.
 */
#ifndef FMU_MODEL_H
#define FMU_MODEL_H

#include <setjmp.h>
#include <stddef.h>
#include "fmi2Functions.h"
#include "settings.h" /* generated from fmus/settings.py: solver methods, log categories */

typedef struct ModelInstance ModelInstance;

/* How relations outside noEvent() behave while the generated code evaluates.
 * MODE_CONTINUOUS: a relation returns its value frozen at the last event (rel[k]) and only
 *   updates its event indicator z[k]; the integrator locates sign changes of z.
 * MODE_EVENT: a relation is computed from its operands, stored in rel[k], and its indicator
 *   updated (initialisation and event iteration). */
typedef enum { MODE_CONTINUOUS = 0, MODE_EVENT = 1 } EvaluationMode;

/* Status codes returned by the generated functions and the solver helpers. */
enum { MODEL_OK = 0, MODEL_ERROR = 1 };

/* Passes of a mixed block (Reals, then its discrete variables, again while these change) before
 * model.c gives up: at an event a diode or switch settles in two or three. */
enum { MIXED_ITERATIONS = 20 };

/* An assert() of the model: its message, where it is written, whether its level is warning. */
typedef struct {
    const char *message, *where;
    int warning;
} ModelAssertion;

/* The generated side: one constant ModelDefinition named MODEL, defined in model.c. */
typedef struct {
    const char *guid;                 /* must equal the guid in modelDescription.xml */
    size_t n_reals, n_integers, n_booleans; /* sizes of r, i, b (value references 0..n-1) */
    size_t n_states;                  /* continuous states */
    const fmi2ValueReference *state_vrs;      /* Real value reference of each state */
    const double *state_nominals;             /* each state's nominal value, where one is
                                               * declared (else NULL: all 1) */
    const fmi2ValueReference *derivative_vrs; /* Real value reference of each derivative */
    /* Per state: 1 if no derivative depends on it (a quadrature such as a fuel mass or an
     * energy integral), so its column of df/dx is zero and is not computed; NULL: none is. */
    const unsigned char *zero_jacobian_column;
    /* 1 if no derivative depends on the time other than through the states (df/dt = 0, which
     * Rosenbrock23 then need not evaluate); 0, the default: it is computed. */
    int autonomous;
    size_t n_event_indicators;        /* one per relation outside noEvent (size of z and rel) */
    size_t n_when_conditions;         /* size of cond and pre_cond */
    size_t max_block_size;            /* largest algebraic block: size of the Newton workspace */
    size_t n_linear_blocks;           /* the blocks solve_linear solves, each with a slot */
    const size_t *linear_block_sizes; /* their unknowns, by slot (NULL: none) */
    size_t n_block_relations;         /* relations without an event in nonlinear blocks */
    /* The last n_loop_indicators event indicators are those of the evaluation's loop relations
     * (a nonlinear block's relations without an event): Model Exchange's only, where between
     * events they keep their value (loop_gt ...); Co-Simulation's integrator does not stop at
     * them. */
    size_t n_loop_indicators;
    /* Time events: relations of time with a discrete-time threshold (time_ge ...), samples
     * (sample_tick) and delays (delayed), numbered from 0 in each kind. */
    size_t n_time_events, n_samples, n_delays;
    /* Per when-condition: 1 if it reads initial() (its when-clause fires during the
     * initialisation when it is true there); NULL: none does. */
    const unsigned char *initial_conditions;
    int uses_terminal;                /* terminal() is read: fmi2Terminate runs a last event */
    int initial_equations;            /* the initialisation solves a problem of its own (initial
                                       * equations, fixed start values it solves for); 0: it is
                                       * the evaluation from the start values */
    int uses_homotopy;                /* homotopy() with a simplified expression: the
                                       * initialisation is solved with it first */
    size_t n_terminate_messages;      /* the messages of terminate(), by request_terminate's k */
    const char *const *terminate_messages;
    size_t n_assertions;              /* the assert()s, by assertion_failed's k */
    const ModelAssertion *assertions;

    /* Causality of every variable, so the runtime can check fmi2Set* calls and know when the
     * model must be re-evaluated.  One char per value reference:
     * 'p' parameter (tunable), 'c' calculated parameter, 'i' input, 'o' output,
     * 's' state, 'd' derivative, 'l' local continuous, 'x' discrete local (pre() kept),
     * 'k' constant. */
    const char *real_kinds, *integer_kinds, *boolean_kinds;
    const char *const *real_names, *const *integer_names, *const *boolean_names;
    /* One char per value reference, '1' where the initialisation overwrites a value set
     * before it, so that fmi2Set* refuses it: a state or discrete variable whose start value is
     * computed from parameters (initial = "calculated" in modelDescription.xml), a local the
     * evaluation computes that is no Newton block's iteration variable; NULL: none is. */
    const char *real_calculated, *integer_calculated, *boolean_calculated;

    /* The range of every Real and Integer (min and max in modelDescription.xml; -INFINITY and
     * INFINITY, INT_MIN and INT_MAX where there is none), by value reference; NULL: no variable
     * of the type has one.  fmi2SetReal and fmi2SetInteger refuse a parameter's value outside
     * it (fmi2Discard, as FMI 2.0 recommends) and warn once per variable about another's. */
    const double *real_min, *real_max;
    const int *integer_min, *integer_max;

    /* Value references of the solver parameters appended by the exporter. */
    fmi2ValueReference solver_method_vr;    /* Integer: SolverMethod */
    fmi2ValueReference solver_step_vr;      /* Real [s]: step of the fixed-step methods, and the
                                             * largest step of the adaptive ones; 0: the
                                             * communication step, else >= SOLVER_STEP_MIN */
    fmi2ValueReference solver_max_steps_vr; /* Integer: most integration steps per fmi2DoStep */

    /* All start values and parameter defaults (no dependent parameters yet). */
    void (*set_start_values)(ModelInstance *m);
    /* Dependent (calculated) parameters from the independent ones, in dependency order. */
    int (*calculate_parameters)(ModelInstance *m);
    /* Solves the initialisation problem at m->time: states with fixed=true keep their start
     * values, the initial equations determine the others; all continuous variables, z, rel and
     * cond are consistent on return.  Called with m->mode == MODE_EVENT.  A model with start
     * values computed from parameters calls start_values_set() once they are set. */
    int (*initialize)(ModelInstance *m);
    /* From time, states, inputs, parameters and discrete variables: derivatives, algebraic
     * variables, outputs, event indicators z and when-conditions cond. */
    int (*evaluate)(ModelInstance *m);
    /* Executes the when-clauses whose condition became true (cond && !pre_cond).  The runtime
     * calls it after evaluate() in MODE_EVENT and iterates until no discrete variable changes. */
    int (*fire_when_clauses)(ModelInstance *m);

    /* Directional derivatives (fmi2/fmi3GetDirectionalDerivative), from the exporter's
     * symbolic derivatives of the evaluation: with the variables as the last evaluate() left
     * them and dv (one per Real, by value reference, then one more, dv[n_reals], the time's)
     * holding the knowns' seeds and zeros elsewhere, writes the derivative of every Real the
     * evaluation computes into dv (with the time's seed 1 and the states' their derivatives:
     * the time derivatives, fmi2GetRealOutputDerivatives).  NULL:
     * the model has none, and no_directional says why. */
    int (*directional)(ModelInstance *m, double *dv);
    const char *no_directional;
    /* directional() over the initialisation's steps, where it solves a problem of its own
     * (initial equations): the initial unknowns' derivatives with respect to the inputs and the
     * states whose start is given, and those of the Real parameters it computes.  NULL where
     * there is none (no initial equations: the evaluation's are the initialisation's), or
     * where the exporter cannot form it, and no_directional_initial says why. */
    int (*directional_initial)(ModelInstance *m, double *dv);
    const char *no_directional_initial;
    /* Why directional() has no time derivative (it takes the time as constant), so that there
     * are no output derivatives; NULL: it has, where there is directional(). */
    const char *no_output_derivatives;

    /* External objects (MLS 12.9.7), m->objects[0 .. n_objects-1]: calculate_parameters()
     * makes each with its constructor (replace_object); destroy_object(m, k) frees number k
     * with its destructor.  0 and NULL: the model has none. */
    size_t n_objects;
    void (*destroy_object)(ModelInstance *m, size_t k);
} ModelDefinition;

extern const ModelDefinition MODEL;

/* The runtime side: the instance.  The generated code uses only the fields below the line. */
struct ModelInstance {
    /* --- owned by the runtime (fmi2_api.c, events.c, cosimulation.c) --- */
    fmi2String instance_name;
    fmi2Type type;
    const fmi2CallbackFunctions *callbacks;
    fmi2Boolean logging_on;
    int fmi_state;          /* FMI 2.0 state machine (runtime.h) */
    int needs_evaluation;   /* set by fmi2Set*, cleared by a successful evaluate */
    void *solver;           /* the runtime's private data (runtime.h: RuntimeData) */
    double *newton_work;    /* max_block_size * (max_block_size + 6) doubles */
    double tolerance;       /* relative tolerance from fmi2SetupExperiment (default 1e-6) */
    double stop_time;
    int stop_time_defined;
    /* What the messages add to a Real, Integer and Boolean value reference to name it as the
     * importer does: 0 in FMI 2.0, where the FMI 3.0 API (fmi3_api.c) numbers them after it. */
    unsigned vr_shown_offset[3];

    /* --- read and written by the generated code --- */
    double time;
    EvaluationMode mode;
    double *r, *pre_r;      /* Real variables and their values before the current event */
    int *i, *pre_i;         /* Integer variables */
    int *b, *pre_b;         /* Boolean variables (fmi2Boolean) */
    /* The discrete variables before the when-clauses of the last event iteration fired: what
     * change() and edge() compare a variable that a when-clause assigns with (the clauses fire
     * after the equations are evaluated, so pre() already holds what they assigned). */
    double *before_r;
    int *before_i, *before_b;
    void **objects;         /* external objects (NULL until made), by number */
    double *z;              /* event indicators, one per relation */
    int *rel;               /* frozen relation values, one per relation */
    int *cond, *pre_cond;   /* when-conditions now and at the previous event iteration */
    /* per relation without an event in a nonlinear block's residual: 0 while it is evaluated,
     * 1 + the value solve_nonlinear holds it at while it searches the block's pieces */
    unsigned char *held_relations;
    int is_initial;         /* initial(): during the initialisation */
    int is_homotopy;        /* homotopy(actual, simplified) is simplified: in the first solve
                             * of the initialisation (MLS 3.7.4.4) */
    int is_terminal;        /* terminal(): in the last event iteration, in fmi2Terminate */
};

/* ---- services of the runtime that the generated code calls ---- */

/* In initialize(), after the start values that depend on parameters are set: during
 * initialisation pre() of every variable is its start value. */
void start_values_set(ModelInstance *m);

/* Relations that generate events: k is the relation's index in z and rel. */
int rel_gt(ModelInstance *m, size_t k, double lhs, double rhs);
int rel_ge(ModelInstance *m, size_t k, double lhs, double rhs);
int rel_lt(ModelInstance *m, size_t k, double lhs, double rhs);
int rel_le(ModelInstance *m, size_t k, double lhs, double rhs);

/* Relations of time with a threshold that changes only at events (a discrete-time expression):
 * time events, which the runtime steps to exactly (Co-Simulation) or reports as the next event
 * time (Model Exchange).  Between events they keep their value; at an event after the
 * initialisation they take the value they have just after it (so time > T is true at the event
 * at T, as time >= T is), during the initialisation their plain value.  k: its number; time:
 * m->time (passed on, as read by an algorithm's function). */
int time_gt(ModelInstance *m, size_t k, double time, double threshold); /* time > threshold */
int time_ge(ModelInstance *m, size_t k, double time, double threshold);
int time_lt(ModelInstance *m, size_t k, double time, double threshold);
int time_le(ModelInstance *m, size_t k, double time, double threshold);

/* sample(start, interval), number k: true in the event iterations at the instants
 * start + j*interval (j = 0, 1, ...; each computed from j with one rounding), false otherwise
 * (and during the initialisation).  interval > 0, else the evaluation fails. */
int sample_tick(ModelInstance *m, size_t k, double start, double interval);

/* delay(value, delay_time, delay_max), number k: value at time - delay_time, from the history
 * of value the runtime records at accepted steps and events (value at the start time before
 * that).  0 <= delay_time <= delay_max, else the evaluation fails. */
double delayed(ModelInstance *m, size_t k, double value, double delay_time, double delay_max);
/* Its directional derivative (model.c's directional()) where value, delay_time and the time have
 * the derivatives d_value, d_delay_time and d_time: the history's recorded points are fixed, the
 * current evaluation's point moves. */
double delayed_derivative(ModelInstance *m, size_t k, double value, double delay_time,
                          double delay_max, double d_value, double d_delay_time, double d_time);

/* A when-statement of an algorithm section: stores its condition number k (the when-conditions
 * of the algorithms follow the model's); returns whether it has just become true in an event
 * iteration after the initialisation (its statements run). */
int when_edge(ModelInstance *m, size_t k, int condition);

/* The condition of MODEL.assertions[k] is false: logs it (a warning once per instance) and
 * returns MODEL_ERROR, or MODEL_OK for a warning. */
int assertion_failed(ModelInstance *m, size_t k);

/* terminate(MODEL.terminate_messages[k]) in a when-clause: the simulation is to end here. */
void request_terminate(ModelInstance *m, size_t k);

/* A relation without an event (noEvent, smooth) in the residual of a nonlinear block, number
 * k of MODEL.n_block_relations: its value, or the value solve_nonlinear holds it at (in the
 * initialisation's blocks; the evaluation's are loop_gt's ...). */
static inline int block_relation(const ModelInstance *m, size_t k, int value) {
    return m->held_relations[k] ? m->held_relations[k] - 1 : value;
}

/* A relation of the evaluation's nonlinear block (noEvent, smooth), piece relation `piece`,
 * event indicator k (one of the last MODEL.n_loop_indicators): the value solve_nonlinear holds
 * it at, else in Model Exchange between events the value the last event gave it, else its
 * value (noEvent: the Co-Simulation integrator does not stop at it).  Its indicator is the
 * difference of its sides, as rel_gt's. */
int loop_gt(ModelInstance *m, size_t piece, size_t k, double lhs, double rhs);
int loop_ge(ModelInstance *m, size_t piece, size_t k, double lhs, double rhs);
int loop_lt(ModelInstance *m, size_t piece, size_t k, double lhs, double rhs);
int loop_le(ModelInstance *m, size_t piece, size_t k, double lhs, double rhs);

/* Residual of a nonlinear block: writes the n unknowns x into the model's variables, evaluates
 * whatever the block computes explicitly from them, and writes n residuals. */
typedef int (*ResidualFunction)(ModelInstance *m, const double *x, double *residual);

/* Newton's method with a finite-difference Jacobian, LU with partial pivoting and a damped step.
 * x holds the initial guess on entry and the solution on return; on success the residual
 * function has last been called at the solution, so the model's variables are consistent.
 * nominal: n scaling magnitudes (|x| is compared against them).  The block's relations without
 * an event are numbers first_relation .. first_relation + n_relations - 1: where Newton fails
 * from the guess, it is tried again with each combination of their values held (each a smooth
 * piece of a piecewise residual), and a solution found there counts only where Newton
 * converges to it with the relations free (newton.c).  On failure it logs which
 * block (description) and which unknowns (names) did not converge, at which time, and returns
 * MODEL_ERROR. */
int solve_nonlinear(ModelInstance *m, const char *description, size_t n, double *x,
                    const double *nominal, const char *const *names, ResidualFunction residual,
                    size_t first_relation, size_t n_relations);

/* Jacobian of a linear block: writes the n x n derivatives of its residuals with respect to its
 * unknowns (row major), which do not depend on the unknowns. */
typedef int (*JacobianFunction)(ModelInstance *m, double *jacobian);

/* A block whose residuals the exporter has proven affine in its unknowns, r(x) = A x + b: one
 * residual call at the guess x, A from the jacobian function, one LU solve, and a residual call
 * at the solution (which leaves the model's variables consistent).  No iteration, so no
 * tolerance: the solution is exact to rounding.  The block's slot (0 .. n_linear_blocks - 1)
 * keeps its last A and A's LU factors: an A equal to the last one to the bit (a network whose
 * coefficients change only at events) is not factored again.  On a singular A (a zero pivot)
 * or a residual that is not finite it logs which block (description) and which unknowns
 * (names) failed, at which time, and returns MODEL_ERROR with x and the model's variables at
 * the guess. */
int solve_linear(ModelInstance *m, size_t slot, const char *description, size_t n, double *x,
                 const char *const *names, ResidualFunction residual, JacobianFunction jacobian);

/* A mixed block's trials (newton.c): between mixed_trials_begin and mixed_trials_end (nested
 * blocks count) a model error is kept, the first one, instead of being logged, since the block
 * goes on to its next trial; mixed_search_failed logs that no combination of the Booleans
 * `decided` (the block's search) gave a solvable, consistent state, with the error of the first
 * trial.  mixed_changes: how many of the bits of two combinations differ. */
void mixed_trials_begin(ModelInstance *m);
void mixed_trials_end(ModelInstance *m);
void mixed_search_failed(ModelInstance *m, const char *description, const char *decided);
unsigned mixed_changes(unsigned a, unsigned b);

/* Index reduction (index_reduction.c).  check_state_selection: jacobian is n x (n +
 * n_alternatives), row major, the derivatives of n differentiated equations with respect to
 * the n dummy derivatives chosen (the last n - n_fixed of which are weighed against the
 * alternatives) and then the alternatives; candidates names the variable each
 * column is the derivative of, scales its nominal value; work holds n*n + n doubles, pivots n.
 * MODEL_ERROR, logged, where the choice is singular or another is better conditioned by more
 * than a factor of 10.  check_fixed_start: MODEL_ERROR, logged, unless value (the constraints'
 * value of a variable whose fixed start is redundant: no longer a state, or determined by the
 * other initial conditions) is start to the relative tolerance; why says which. */
int check_state_selection(ModelInstance *m, const char *equations, size_t n, size_t n_fixed,
                          size_t n_alternatives, const double *jacobian, const double *scales,
                          const char *const *candidates, double *work, int *pivots);
int check_fixed_start(ModelInstance *m, const char *name, double value, double start,
                      double nominal, const char *why);

/* In directional(): solves a x = b (n x n, row major, overwritten; x into b) for the
 * derivatives of block `description`'s tearing variables.  MODEL_ERROR, logged, where a is
 * singular there. */
int solve_directional(ModelInstance *m, const char *description, size_t n, double *a,
                      double *b);

/* In calculate_parameters(): external object k is `object` from now on (NULL: its
 * constructor failed); the one it replaces, if any, is destroyed first. */
void replace_object(ModelInstance *m, size_t k, void *object);

/* An external function's call (the generated wrapper of each): external_enter() before the C
 * function is called, external_leave(saved) after it returns or after ModelicaError jumped back
 * to `target` (modelica_utilities.c: the ModelicaUtilities.h interface of the C sources). */
typedef struct {
    ModelInstance *instance;
    jmp_buf *target;
    void **strings; /* what ModelicaAllocateString gave during the call */
} ExternalFrame;
void external_enter(ModelInstance *m, jmp_buf *target, ExternalFrame *saved);
void external_leave(const ExternalFrame *saved);

/* Logs through the importer's logger callback (category LOG_ERROR for MODEL_ERROR paths). */
void model_log_error(ModelInstance *m, const char *format, ...);

#endif /* FMU_MODEL_H */
