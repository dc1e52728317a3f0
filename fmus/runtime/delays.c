/* delays.c - delay(value, delayTime, delayMax): the history of each delayed value.
 *
 * The history of a delay is a ring of points (time, value) recorded at the accepted points of
 * the integration (fmi2DoStep's steps; fmi2CompletedIntegratorStep in Model Exchange), at
 * least delay_max / DELAY_RESOLUTION apart, and at events both limits of a jump (two points at
 * the same time).  A point older than the window of delay_max is dropped to make room; if the
 * ring is full of points still in the window (more than about DELAY_CAPACITY -
 * DELAY_RESOLUTION events within delay_max), recording fails with a message.
 *
 * The delayed value at td = time - delay_time is the cubic through the four points around td
 * (two on each side; at a jump or an end of the history, which is not crossed, the four
 * nearest on td's side of it; fewer only in a stretch shorter than that),
 * with the value of the current evaluation as the newest point, so that a delay shorter than
 * the step needs no extrapolation.  An event's point closer than the resolution to the one
 * before replaces it (nearly coincident points would make the cubic ill-conditioned).  Before the history (td at or before the start time) it is
 * the value at the start time (MLS 3.7.4).  Piecewise cubic (Lagrange) interpolation on points
 * h apart errs by at most 9/16 h^4/24 max|u''''|, 2.3e-10 for sin(t) at h = 0.01 s. */
#include <math.h>
#include "runtime.h"

/* time and value of the point i (0: oldest) of the history of delay k, read as a sequence
 * that ends with the current evaluation (time, current) when that is later than the history */
typedef struct {
    const double *times, *values;
    int first, count;  /* the ring: positions first ... first + count - 1 (mod capacity) */
    double now, current;
    int length;        /* count, or count + 1 with the current evaluation */
} History;

static int position(const History *h, int i) { return (h->first + i) % DELAY_CAPACITY; }

static double time_of(const History *h, int i) {
    return i < h->count ? h->times[position(h, i)] : h->now;
}

static double value_of(const History *h, int i) {
    return i < h->count ? h->values[position(h, i)] : h->current;
}

static History history_of(const ModelInstance *m, size_t k, double current) {
    const RuntimeData *rt = RUNTIME(m);
    History h = {rt->delay_times + k * DELAY_CAPACITY, rt->delay_values + k * DELAY_CAPACITY,
                 rt->delay_first[k], rt->delay_count[k], m->time, current, 0};
    h.length = h.count + (h.count == 0 || m->time > time_of(&h, h.count - 1));
    return h;
}

/* The points of the history the value at td is made of: from ... to, the cubic through the
 * points around the interval [t_i, t_i+1] holding td, within the stretch between jumps; a single
 * point (from == to) before the history's start or at or after its end. */
static void stencil(const History *h, double td, int *from, int *to) {
    int lo = 0, hi = h->length - 1; /* the last point i with t_i <= td */
    if (td <= time_of(h, 0)) { *from = *to = 0; return; }
    if (td >= time_of(h, hi)) { *from = *to = hi; return; }
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (time_of(h, mid) <= td) lo = mid; else hi = mid;
    }
    /* four points where the stretch has them, two on each side of td if it can (one-sided at
     * its ends); the current evaluation only as the end of the interval holding td: it may be
     * as close to the newest point as the integrator's first stage, and a cubic through two
     * points that close is ill-conditioned outside them */
    *from = lo;
    *to = lo + 1;
    for (int side = 0; *to - *from < 3 && side < 4; side++) {
        const int left = side % 2 == 0;
        if (left && *from > 0 && time_of(h, *from - 1) < time_of(h, *from))
            (*from)--;
        else if (!left && *to + 1 < h->count && time_of(h, *to + 1) > time_of(h, *to))
            (*to)++;
    }
}

static double interpolate(const History *h, double td) {
    int from, to;
    stencil(h, td, &from, &to);
    if (from == to) return value_of(h, from);
    double result = 0;
    for (int i = from; i <= to; i++) {
        double weight = 1;
        for (int j = from; j <= to; j++)
            if (j != i)
                weight *= (td - time_of(h, j)) / (time_of(h, i) - time_of(h, j));
        result += weight * value_of(h, i);
    }
    return result;
}

/* Whether delay k can be taken with these arguments (where not, logged, and the model's
 * evaluation fails). */
static int usable(ModelInstance *m, size_t k, double delay_time, double delay_max) {
    RuntimeData *rt = RUNTIME(m);
    if (k >= MODEL.n_delays) {
        model_log_error(m, "delay %zu does not exist (the model has %zu)", k, MODEL.n_delays);
        rt->service_failed = 1;
        return 0;
    }
    if (!(delay_max >= 0) || !isfinite(delay_max) || !(delay_time >= 0) ||
        delay_time > delay_max) {
        model_log_error(m, "delay(..., delayTime = %g, delayMax = %g) at t = %.17g: delayTime "
                        "must be in [0, delayMax]", delay_time, delay_max,
                        m->time);
        rt->service_failed = 1;
        return 0;
    }
    return 1;
}

/* Whether td lies in the history kept (logged where it does not). */
static int kept(ModelInstance *m, size_t k, const History *h, double delay_time, double delay_max) {
    RuntimeData *rt = RUNTIME(m);
    if (rt->delay_dropped[k] && m->time - delay_time < time_of(h, 0)) {
        model_log_error(m, "delay(..., delayTime = %g, delayMax = %g) at t = %.17g: the history "
                        "kept starts at t = %.17g (was delayMax raised during the simulation?)",
                        delay_time, delay_max, m->time, time_of(h, 0));
        rt->service_failed = 1;
        return 0;
    }
    return 1;
}

double delayed(ModelInstance *m, size_t k, double value, double delay_time, double delay_max) {
    RuntimeData *rt = RUNTIME(m);
    if (!usable(m, k, delay_time, delay_max)) return value;
    rt->delay_value[k] = value;
    rt->delay_max[k] = delay_max;
    const History h = history_of(m, k, value);
    if (!kept(m, k, &h, delay_time, delay_max)) return value;
    return interpolate(&h, m->time - delay_time);
}

/* The directional derivative of delayed(m, k, value, delay_time, delay_max) where value, the
 * delay time and the time have the derivatives d_value, d_delay_time and d_time: that of the
 * interpolation, with the recorded points fixed and the current evaluation's point (time,
 * value) moving, d/ds sum_i w_i(td, t) v_i by the product rule over the Lagrange weights'
 * factors (td - t_j) / (t_i - t_j).  At td on a point the derivative is that of the stencil
 * the value was taken from (a one-sided one where the interpolant has a kink there). */
double delayed_derivative(ModelInstance *m, size_t k, double value, double delay_time,
                          double delay_max, double d_value, double d_delay_time, double d_time) {
    if (!usable(m, k, delay_time, delay_max)) return 0;
    const History h = history_of(m, k, value);
    if (!kept(m, k, &h, delay_time, delay_max)) return 0;
    const double td = m->time - delay_time, d_td = d_time - d_delay_time;
    int from, to;
    stencil(&h, td, &from, &to);
    double result = 0;
    for (int i = from; i <= to; i++) {
        const double d_ti = i < h.count ? 0 : d_time;
        double weight = 1, d_weight = 0;
        for (int j = from; j <= to; j++) {
            if (j == i) continue;
            const double d_tj = j < h.count ? 0 : d_time;
            const double span = time_of(&h, i) - time_of(&h, j);
            const double factor = (td - time_of(&h, j)) / span;
            const double d_factor = ((d_td - d_tj) - factor * (d_ti - d_tj)) / span;
            d_weight = d_weight * factor + weight * d_factor;
            weight *= factor;
        }
        result += d_weight * value_of(&h, i) + (i < h.count ? 0 : weight * d_value);
    }
    return result;
}

int record_delays(ModelInstance *m, int event) {
    RuntimeData *rt = RUNTIME(m);
    for (size_t k = 0; k < MODEL.n_delays; k++) {
        double *times = rt->delay_times + k * DELAY_CAPACITY;
        double *values = rt->delay_values + k * DELAY_CAPACITY;
        int *count = &rt->delay_count[k], *first = &rt->delay_first[k];
        const double t = m->time, value = rt->delay_value[k];
        /* a time before the history's end (an importer that went back): forget what follows */
        while (*count > 0 && times[(*first + *count - 1) % DELAY_CAPACITY] > t) (*count)--;
        if (*count > 0) {
            const int last = (*first + *count - 1) % DELAY_CAPACITY;
            const int jump = *count > 1 &&
                             times[(*first + *count - 2) % DELAY_CAPACITY] == times[last];
            if (times[last] == t && values[last] == value) continue;
            if (t - times[last] < rt->delay_max[k] / DELAY_RESOLUTION && times[last] < t) {
                if (!event) continue;
                if (!jump) { /* the event's left limit in place of the point just before */
                    times[last] = t;
                    values[last] = value;
                    continue;
                }
            }
        }
        if (*count == DELAY_CAPACITY) {
            /* the oldest point is needed while the third oldest is inside the window */
            if (times[(*first + 2) % DELAY_CAPACITY] > t - rt->delay_max[k]) {
                model_log_error(m, "delay %zu at t = %.17g: its history of %d points is full "
                                "within delayMax = %g s (too many events in that time)", k, t,
                                DELAY_CAPACITY, rt->delay_max[k]);
                return MODEL_ERROR;
            }
            *first = (*first + 1) % DELAY_CAPACITY;
            (*count)--;
            rt->delay_dropped[k] = 1;
        }
        const int next = (*first + *count) % DELAY_CAPACITY;
        times[next] = t;
        values[next] = value;
        (*count)++;
    }
    return MODEL_OK;
}

const char *delay_history_problem(const double *times, const double *values, const int *first,
                                  const int *count, const int *dropped, double t) {
    for (size_t k = 0; k < MODEL.n_delays; k++) {
        if (first[k] < 0 || first[k] >= DELAY_CAPACITY || count[k] < 0 ||
            count[k] > DELAY_CAPACITY || (dropped[k] != 0 && dropped[k] != 1))
            return "a delay's history is out of its ring";
        const double *tk = times + k * DELAY_CAPACITY, *vk = values + k * DELAY_CAPACITY;
        for (int i = 0; i < count[k]; i++) {
            const int p = (first[k] + i) % DELAY_CAPACITY;
            if (!isfinite(tk[p]) || !isfinite(vk[p]) ||
                (i > 0 && tk[p] < tk[(first[k] + i - 1) % DELAY_CAPACITY]) ||
                tk[p] > t + TIME_EVENT_TOLERANCE * fmax(1.0, fabs(t)))
                return "a delay's history has a time out of order, after the state's time, or a "
                       "value that is not finite";
        }
    }
    return NULL;
}
