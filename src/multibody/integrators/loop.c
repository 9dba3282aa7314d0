/* multibody: what every compiled integration loop shares.
 *
 * The integrators (dopri.c: explicit Dormand-Prince; radau.c: implicit Radau
 * IIA) and the entry point mb_integrate (driver.c) are compiled in one
 * translation unit after solve.c, which provides mb_rhs_impl() (and with
 * MB_WITH_JACOBIAN mb_jac_impl()) and the MB_N* sizes, and after the
 * generated coefficient tables.  Files, in order: loop.c, dopri.c, radau.c,
 * driver.c.
 *
 * A run is described by one mb_run (what to integrate, the settings, where
 * the results go); Python fills it through ctypes (c_engine.py mirrors the
 * struct: keep them in step).  Everything a loop needs lives in the mb_run
 * and in memory it allocates itself, so runs in different threads never
 * share anything but what the caller shares on purpose (the mb_control).
 *
 * Stopping and progress: run->control, if not NULL, is polled at every step.
 * Setting control->stop (from any thread, or a signal handler) ends the run
 * within a step with MB_ERR_STOPPED; the loop also publishes control->t and
 * control->steps, and calls control->progress (if set) from its own thread
 * every control->interval seconds of wall time; a non-zero return stops the
 * run.  On Python's main thread that callback is where a pending Ctrl-C
 * surfaces as KeyboardInterrupt.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <float.h>
#include <time.h>

/* Fills the input slots given by Python callbacks: r is updated in place.
 * Returns 0, or non-zero to stop (the Python exception is kept by Python). */
typedef int (*mb_input_fn)(double t, const double *x, double *r);
/* Progress: the time reached and the steps taken; non-zero stops the run. */
typedef int (*mb_progress_fn)(double t, long steps);

enum {
    MB_OK = 0,
    MB_ERR_UNDERFLOW = 1,    /* step size became too small */
    MB_ERR_MAX_STEPS = 2,    /* more than max_steps steps */
    MB_ERR_NONFINITE = 3,    /* derivative not finite (or M singular) at an accepted state */
    MB_ERR_CALLBACK = 4,     /* an input callback failed */
    MB_ERR_MEMORY = 5,
    MB_ERR_METHOD = 6,
    MB_ERR_STOPPED = 7,      /* control->stop was set, or the progress callback said stop */
    MB_STIFF = 8,            /* the stiffness test fired (run->stiffness == 1): x_end, t_end hold the state */
    MB_ERR_JACOBIAN = 9,     /* the analytic Jacobian was asked for but is not in this library */
    MB_EVENT_STOP = 10,      /* not an error: a terminal event ended the run at t_end */
    MB_ERR_EVENT = 11,       /* an event function (a Python callback) failed */
    MB_ERR_EVENT_NAN = 12    /* an event function's value was NaN: no crossing can be placed */
};

enum { MB_RK45 = 0, MB_DOP853 = 1, MB_RADAU = 2 };

typedef struct {
    volatile int stop;          /* set non-zero, from anywhere: the run stops within a step */
    int reserved;
    double interval;            /* wall seconds between progress calls; <= 0: none */
    mb_progress_fn progress;    /* NULL: none */
    volatile double t;          /* published by the loop: the time reached */
    volatile long steps;        /*   and the steps taken */
} mb_control;

/* Event functions g(t, x): after each accepted step their values at its end
 * are compared with those at its start; where one changed sign (in the
 * direction asked for) its zero is located on the step's dense output by
 * Brent's method, to a few ulps of t, so an event's time is as accurate as
 * the integration itself.  g(data, t, x, out) writes the n values (0, or
 * non-zero to stop: a Python callback failed); record(which, t, x) is told
 * each event found, in time order.  A terminal event ends the run there. */
typedef int (*mb_event_fn)(void *data, double t, const double *x, double *g);
typedef int (*mb_event_record_fn)(int which, double t, const double *x);
typedef struct {
    int n;
    mb_event_fn g;
    void *data;
    const int *direction;   /* +1: g increasing only, -1: decreasing only, 0: both */
    const int *terminal;    /* non-zero: the first such crossing ends the run */
    mb_event_record_fn record;
} mb_events;

typedef struct {
    /* -- what to do (set by the caller) -- */
    int method;                 /* MB_RK45, MB_DOP853 or MB_RADAU */
    int n_times;
    const double *times;        /* strictly increasing; times[0] is the start */
    const double *x0;           /* MB_NX */
    const double *p;            /* MB_NP constants */
    double *r;                  /* MB_NR input values; callbacks update their slots */
    mb_input_fn inputs;         /* NULL: no callbacks */
    double rtol, atol, max_step;
    double h0;                  /* first step; <= 0: chosen by the loop */
    long max_steps;             /* attempted steps allowed */
    int stiffness;              /* explicit methods: 0 no test, 1 stop with MB_STIFF, 2 note and go on */
    int analytic_jacobian;      /* Radau: 1 mb_jac_impl (needs MB_WITH_JACOBIAN), 0 differences */
    mb_control *control;        /* NULL: no stop flag, no progress */
    /* -- results (set by the loop) -- */
    double *out;                /* n_times x MB_NX, row-major: the states at times */
    double *x_end;              /* MB_NX: the state at t_end */
    double t_end;               /* the time reached */
    double h;                   /* the step size at the end (the last one tried) */
    double h_max;               /* the largest accepted step */
    double stiff_t;             /* where the stiffness test fired (if stiff) */
    double stiff_hrho;          /*   h times the estimated spectral radius there */
    long steps, rejected, nfev, njev, nlu;
    int stiff;                  /* 1 if the stiffness test fired */
    int n_out;                  /* outputs written: out[0 .. n_out-1] */
    /* -- events (set by the caller; after the results, so older callers keep the layout) -- */
    const mb_events *events;    /* NULL: none */
} mb_run;

typedef struct {
    const double *p;
    const double *k;   /* constant subexpressions, computed once per run */
    double *r;
    mb_input_fn inputs;
    long nfev;
} mb_ctx;

/* 0: fine; 1: not finite or M singular (the step is retried smaller);
 * MB_ERR_CALLBACK: stop now. */
static int mb_f(mb_ctx *c, double t, const double *x, double *xdot)
{
    c->nfev++;
    if (c->inputs && c->inputs(t, x, c->r) != 0) return MB_ERR_CALLBACK;
    if (mb_rhs_impl(t, x, c->p, c->k, c->r, xdot) != 0) return 1;
    for (int i = 0; i < MB_NX; ++i)
        if (!isfinite(xdot[i])) return 1;
    return 0;
}

static double mb_rms_scaled(const double *v, const double *y0, const double *y1,
                            double rtol, double atol, int n)
{
    double s = 0.0;
    for (int i = 0; i < n; ++i) {
        const double sc = atol + rtol * fmax(fabs(y0[i]), fabs(y1[i]));
        const double e = v[i] / sc;
        s += e * e;
    }
    return sqrt(s / (n > 0 ? n : 1));
}

static double mb_wall(void)
{
#if defined(TIME_UTC) && defined(__STDC_VERSION__) && __STDC_VERSION__ >= 201112L
    struct timespec ts;
    if (timespec_get(&ts, TIME_UTC) == TIME_UTC) return (double)ts.tv_sec + 1e-9 * ts.tv_nsec;
#endif
    return (double)clock() / CLOCKS_PER_SEC;
}

/* Polling state of one run. */
typedef struct {
    mb_control *control;
    double next_call;   /* wall time of the next progress call */
    unsigned count;
} mb_poll_state;

static void mb_poll_init(mb_poll_state *s, mb_control *control)
{
    s->control = control;
    s->count = 0;
    s->next_call = (control && control->progress && control->interval > 0)
                   ? mb_wall() + control->interval : INFINITY;
}

/* Called once per attempted step: non-zero means stop now. The clock is read
 * every 32 steps only (a step of a small model takes well under a
 * microsecond). */
static int mb_poll(mb_poll_state *s, double t, long steps)
{
    mb_control *control = s->control;
    if (!control) return 0;
    if (control->stop) return 1;
    if ((++s->count & 31u) != 0) return 0;
    control->t = t;
    control->steps = steps;
    if (s->next_call < INFINITY) {
        const double now = mb_wall();
        if (now >= s->next_call) {
            if (control->progress(t, steps) != 0) return 1;
            s->next_call = mb_wall() + control->interval;
        }
    }
    return control->stop != 0;
}

/* The first step (Hairer, Norsett & Wanner I, sec. II.4): from the sizes of
 * y, f0 and an estimate of the second derivative by one explicit Euler step.
 * f1 and ytmp are scratch vectors of n. */
static int mb_initial_step(mb_ctx *c, int n, const double *y, const double *f0, double *f1,
                           double *ytmp, double t0, double t_end, int order, double rtol,
                           double atol, double max_step, double *h_out)
{
    double d0 = 0.0, d1 = 0.0;
    for (int i = 0; i < n; ++i) {
        const double sc = atol + rtol * fabs(y[i]);
        d0 += (y[i] / sc) * (y[i] / sc);
        d1 += (f0[i] / sc) * (f0[i] / sc);
    }
    d0 = sqrt(d0 / n); d1 = sqrt(d1 / n);
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    h0 = fmin(h0, fmin(max_step, t_end - t0));
    for (int i = 0; i < n; ++i) ytmp[i] = y[i] + h0 * f0[i];
    const int s = mb_f(c, t0 + h0, ytmp, f1);
    if (s == MB_ERR_CALLBACK) return s;
    double d2 = 0.0;
    if (s == 0) {
        for (int i = 0; i < n; ++i) {
            const double sc = atol + rtol * fabs(y[i]);
            const double e = (f1[i] - f0[i]) / sc;
            d2 += e * e;
        }
        d2 = sqrt(d2 / n) / h0;
    } else {
        d2 = 1e300;
    }
    const double dmax = fmax(d1, d2);
    const double h1 = dmax <= 1e-15 ? fmax(1e-6, h0 * 1e-3) : pow(0.01 / dmax, 1.0 / (order + 1));
    double h = fmin(100.0 * h0, h1);
    h = fmin(h, fmin(max_step, t_end - t0));
    *h_out = h;
    return 0;
}

/* The step size is too small to make progress from t. */
static int mb_underflow(double h, double t)
{
    return h < 16.0 * DBL_EPSILON * fabs(t) || h < DBL_MIN;
}

/* Whether this step of size h from t is the last one (then h becomes t_end - t):
 * a sliver of a last step is avoided by stretching this one by up to 1%, but
 * never beyond max_step. */
static int mb_last_step(double t, double *h, double t_end, double max_step)
{
    if (t + 1.01 * *h >= t_end && t_end - t <= max_step) { *h = t_end - t; return 1; }
    return 0;
}


/* ---- Events ------------------------------------------------------------- */
/* The state at time tq inside the accepted step (t, t + h) from its dense output. */
typedef void (*mb_dense_fn)(const void *work, double t, double h, double tq, double *out);

/* Each event's value at the start of the current step, and its sign there
 * (0: exactly zero, e.g. g(t0) = 0, which is never reported, as in CVODE, and
 * a zero reached is reported once: the sign is known again once g leaves 0). */
typedef struct {
    double *g_old, *g_new, *g_tmp, *t_root, *x_tmp, *x_event;
    signed char *sign;
    void *mem;
    /* Crossings inside a step: the values at MB_EVENT_SAMPLES interior points
     * of it, and each event's bracket (t_lo, g_lo; t_hi, g_hi). */
    double *g_samp, *t_lo, *g_lo, *t_hi, *g_hi;
} mb_event_work;

/* Interior points of each step where the events are sampled (on the dense
 * output), so that a function that crosses zero and comes back within one
 * step (a contact's gap, a quick bounce) is not missed. */
#define MB_EVENT_SAMPLES 3

static int mb_event_eval(mb_ctx *c, const mb_events *ev, double t, const double *x, double *g)
{
    /* Inputs given by callbacks may depend on the state: refresh them here. */
    if (c->inputs && c->inputs(t, x, c->r) != 0) return MB_ERR_CALLBACK;
    if (ev->g(ev->data, t, x, g) != 0) return MB_ERR_EVENT;
    for (int i = 0; i < ev->n; ++i)
        if (isnan(g[i])) return MB_ERR_EVENT_NAN;
    return 0;
}

/* The work vectors, and the values and signs at the start (t0, x0). */
static int mb_events_init(mb_ctx *c, const mb_events *ev, mb_event_work *e, double t0,
                          const double *x0)
{
    const int n = ev->n, nx = MB_NX > 0 ? MB_NX : 1;
    e->mem = malloc(sizeof(double) * ((size_t)(8 + MB_EVENT_SAMPLES) * n + 2 * nx)
                    + (size_t)n);
    if (!e->mem) return MB_ERR_MEMORY;
    e->g_old = e->mem; e->g_new = e->g_old + n; e->g_tmp = e->g_new + n;
    e->t_root = e->g_tmp + n; e->x_tmp = e->t_root + n; e->x_event = e->x_tmp + nx;
    e->g_samp = e->x_event + nx; e->t_lo = e->g_samp + (size_t)MB_EVENT_SAMPLES * n;
    e->g_lo = e->t_lo + n; e->t_hi = e->g_lo + n; e->g_hi = e->t_hi + n;
    e->sign = (signed char *)(e->g_hi + n);
    const int st = mb_event_eval(c, ev, t0, x0, e->g_old);
    if (st) return st;
    for (int i = 0; i < n; ++i)
        e->sign[i] = e->g_old[i] > 0.0 ? 1 : (e->g_old[i] < 0.0 ? -1 : 0);
    return 0;
}

/* The zero of event i in [a, b], fa and fb of opposite signs: Brent's method
 * (zeroin, Brent 1973) on g_i(s, dense(s)), to tol in s. */
static int mb_event_root(mb_ctx *c, const mb_events *ev, mb_event_work *e, mb_dense_fn dense,
                         const void *work, double t, double h, int i, double a, double fa,
                         double b, double fb, double tol, double *root)
{
    double cc = a, fc = fa, d = b - a, ee = d;
    for (int iter = 0; iter < 400; ++iter) {
        if (fabs(fc) < fabs(fb)) { a = b; b = cc; cc = a; fa = fb; fb = fc; fc = fa; }
        const double tol1 = 2.0 * DBL_EPSILON * fabs(b) + 0.5 * tol;
        const double xm = 0.5 * (cc - b);
        if (fabs(xm) <= tol1 || fb == 0.0) break;
        if (fabs(ee) >= tol1 && fabs(fa) > fabs(fb)) {
            double pp, q, s = fb / fa;
            if (a == cc) { pp = 2.0 * xm * s; q = 1.0 - s; }
            else {
                const double qa = fa / fc, r = fb / fc;
                pp = s * (2.0 * xm * qa * (qa - r) - (b - a) * (r - 1.0));
                q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if (pp > 0.0) q = -q; else pp = -pp;
            if (2.0 * pp < 3.0 * xm * q - fabs(tol1 * q) && pp < fabs(0.5 * ee * q)) {
                ee = d; d = pp / q;
            } else { d = xm; ee = d; }
        } else { d = xm; ee = d; }
        a = b; fa = fb;
        b += fabs(d) > tol1 ? d : (xm > 0.0 ? tol1 : -tol1);
        dense(work, t, h, b, e->x_tmp);
        const int st = mb_event_eval(c, ev, b, e->x_tmp, e->g_tmp);
        if (st) return st;
        fb = e->g_tmp[i];
        if ((fb > 0.0) == (fc > 0.0)) { cc = a; fc = fa; d = b - a; ee = d; }
    }
    *root = b;
    return 0;
}

/* After an accepted step t -> t_new (y_new at its end; dense output ready):
 * find the events in (t, t_new], report them in time order, and if a
 * terminal one is among them set *stop, *t_reach to its time and
 * e->x_event to the state there.  Returns 0, MB_ERR_CALLBACK or MB_ERR_EVENT. */
static int mb_events_step(mb_ctx *c, const mb_events *ev, mb_event_work *e, mb_dense_fn dense,
                          const void *work, double t, double h, double t_new,
                          const double *y_new, double *t_reach, int *stop)
{
    const int n = ev->n, nx = MB_NX;
    int st = mb_event_eval(c, ev, t_new, y_new, e->g_new);
    if (st) return st;
    /* Sampled inside the step: the first sign change in the direction asked
     * for, between samples (a change the other way on the way is followed). */
    for (int k = 0; k < MB_EVENT_SAMPLES; ++k) {
        const double tk = t + h * (k + 1) / (MB_EVENT_SAMPLES + 1.0);
        dense(work, t, h, tk, e->x_tmp);
        st = mb_event_eval(c, ev, tk, e->x_tmp, e->g_samp + (size_t)k * n);
        if (st) return st;
    }
    int any = 0;
    for (int i = 0; i < n; ++i) {
        e->t_root[i] = INFINITY;
        int s = e->sign[i];
        double t_prev = t, g_prev = e->g_old[i];
        for (int k = 0; k <= MB_EVENT_SAMPLES && s != 0; ++k) {
            const double tk = k < MB_EVENT_SAMPLES ?
                t + h * (k + 1) / (MB_EVENT_SAMPLES + 1.0) : t_new;
            const double gk = k < MB_EVENT_SAMPLES ? e->g_samp[(size_t)k * n + i] : e->g_new[i];
            if (!(gk * s > 0.0)) {
                const int crossing = s < 0 ? 1 : -1;
                if (ev->direction[i] == 0 || ev->direction[i] == crossing) {
                    e->t_root[i] = -1.0; any = 1;
                    e->t_lo[i] = t_prev; e->g_lo[i] = g_prev;
                    e->t_hi[i] = tk; e->g_hi[i] = gk;
                    break;
                }
                s = gk > 0.0 ? 1 : (gk < 0.0 ? -1 : 0);
            }
            t_prev = tk; g_prev = gk;
        }
    }
    if (any) {
        const double tol = 4.0 * DBL_EPSILON * (fabs(t) + fabs(h));
        for (int i = 0; i < n; ++i) {
            if (e->t_root[i] == INFINITY) continue;
            double root = e->t_hi[i];
            if (e->g_hi[i] != 0.0) {
                st = mb_event_root(c, ev, e, dense, work, t, h, i, e->t_lo[i], e->g_lo[i],
                                   e->t_hi[i], e->g_hi[i], tol, &root);
                if (st) return st;
            }
            e->t_root[i] = fmin(fmax(root, t), t_new);
        }
        /* The first terminal one bounds what is reported. */
        double t_end = INFINITY;
        for (int i = 0; i < n; ++i)
            if (ev->terminal[i] && e->t_root[i] < t_end) t_end = e->t_root[i];
        for (;;) {                       /* report in time order (ties: by index) */
            int first = -1;
            for (int i = 0; i < n; ++i)
                if (e->t_root[i] < INFINITY && e->t_root[i] <= t_end
                    && (first < 0 || e->t_root[i] < e->t_root[first]))
                    first = i;
            if (first < 0) break;
            const double tr = e->t_root[first];
            if (tr == t_new) memcpy(e->x_tmp, y_new, sizeof(double) * nx);
            else dense(work, t, h, tr, e->x_tmp);
            if (ev->record(first, tr, e->x_tmp) != 0) return MB_ERR_EVENT;
            if (tr == t_end) memcpy(e->x_event, e->x_tmp, sizeof(double) * nx);
            e->t_root[first] = INFINITY;
        }
        if (t_end < INFINITY) { *stop = 1; *t_reach = t_end; return 0; }
    }
    for (int i = 0; i < n; ++i) {
        const double gn = e->g_new[i];
        e->g_old[i] = gn;
        if (gn > 0.0) e->sign[i] = 1;
        else if (gn < 0.0) e->sign[i] = -1;
        else if (gn == 0.0) e->sign[i] = 0;
    }
    return 0;
}
