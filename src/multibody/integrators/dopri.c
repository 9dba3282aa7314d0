/* multibody: adaptive explicit Runge-Kutta integrators whose whole loop runs in C.
 *
 *   method 0: Dormand-Prince 5(4) ("RK45"), 7 stages, first-same-as-last,
 *             with its order-4 continuous extension (Dormand & Prince 1980;
 *             Hairer, Norsett & Wanner, Solving ODEs I, sec. II.5-II.6).
 *   method 1: Dormand-Prince 8(5,3) ("DOP853"), 12 stages, the 5th- and
 *             3rd-order error estimates combined, and the order-7 dense
 *             output from 3 extra stages (same references).
 *
 * Step-size control is the standard one of that book: the error is the RMS
 * over components of err_i / (atol + rtol max(|y_i|, |y_new_i|)), a step is
 * accepted if it is <= 1, and the next step is h * safe * err^-alpha
 * (times errold^beta for the PI control of DOPRI5), clamped, and not
 * allowed to grow right after a rejection.  The coefficient tables for
 * method 1 are emitted by Python (multibody.integrators.tableaux) in front
 * of this file; method 0's are written out below.
 *
 * This file is compiled in one translation unit after solve.c, which
 * provides mb_rhs_impl() and the MB_N* sizes, after the generated mb_constants().
 *
 * Events (mb_integrate_events): after each accepted step the event functions
 * g(t, x) are evaluated at its end; where one changed sign (in the direction
 * asked for) its zero is located on the step's dense output by Brent's
 * method, to a few ulps of t, so the event time is as accurate as the
 * integration itself.  A terminal event ends the run there.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <float.h>

/* Fills the input slots given by Python callbacks: r is updated in place.
 * Returns 0, or non-zero to stop (the Python exception is kept by Python). */
typedef int (*mb_input_fn)(double t, const double *x, double *r);

enum {
    MB_OK = 0,
    MB_ERR_UNDERFLOW = 1,    /* step size became too small */
    MB_ERR_MAX_STEPS = 2,    /* more than max_steps steps */
    MB_ERR_NONFINITE = 3,    /* derivative not finite (or M singular) at an accepted state */
    MB_ERR_CALLBACK = 4,     /* an input callback failed */
    MB_ERR_MEMORY = 5,
    MB_ERR_METHOD = 6,
    MB_EVENT_STOP = 7        /* not an error: a terminal event ended the run */
};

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

/* ---- Dormand-Prince 5(4) coefficients ---------------------------------- */
static const double dp5_c[7] = {0.0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1.0, 1.0};
static const double dp5_a[7][6] = {
    {0},
    {1.0 / 5},
    {3.0 / 40, 9.0 / 40},
    {44.0 / 45, -56.0 / 15, 32.0 / 9},
    {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
    {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
    {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84},
};
/* b - bhat: the 5th-order weights minus the embedded 4th-order ones. */
static const double dp5_e[7] = {
    35.0 / 384 - 5179.0 / 57600, 0.0, 500.0 / 1113 - 7571.0 / 16695,
    125.0 / 192 - 393.0 / 640, -2187.0 / 6784 + 92097.0 / 339200,
    11.0 / 84 - 187.0 / 2100, -1.0 / 40};
/* Continuous extension: y(t + th h) = y + th (dy + (1-th) (bs + th (r4 + (1-th) r5)))
 * with dy = y1 - y, bs = h k1 - dy, r4 = dy - h k7 - bs, r5 = h sum d_i k_i. */
static const double dp5_d[7] = {
    -12715105075.0 / 11282082432.0, 0.0, 87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0, 701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0, 69997945.0 / 29380423.0};

typedef struct {
    int n;            /* states */
    double *y, *y1, *ytmp, *err_scale;
    double *k;        /* stages, row s = k + s * n; up to 16 rows */
    double *dense;    /* dense-output coefficient vectors, up to 7 rows */
} mb_work;

static double rms_scaled(const double *v, const double *y0, const double *y1,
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

/* The first step (Hairer, Norsett & Wanner II.4): from the sizes of y, f
 * and an estimate of the second derivative by one explicit Euler step. */
static int initial_step(mb_ctx *c, mb_work *w, double t0, double t_end, int order,
                        double rtol, double atol, double max_step, double *h_out)
{
    const int n = w->n;
    const double *y = w->y, *f0 = w->k;
    double d0 = 0.0, d1 = 0.0;
    for (int i = 0; i < n; ++i) {
        const double sc = atol + rtol * fabs(y[i]);
        d0 += (y[i] / sc) * (y[i] / sc);
        d1 += (f0[i] / sc) * (f0[i] / sc);
    }
    d0 = sqrt(d0 / n); d1 = sqrt(d1 / n);
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    h0 = fmin(h0, fmin(max_step, t_end - t0));
    double *f1 = w->k + n;  /* scratch: a stage row that is recomputed later */
    for (int i = 0; i < n; ++i) w->ytmp[i] = y[i] + h0 * f0[i];
    const int s = mb_f(c, t0 + h0, w->ytmp, f1);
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

/* One attempted step of size h from (t, y) with k row 0 = f(t, y).  Fills
 * y1 and returns the error norm (inf if a stage was not finite), or -1 with
 * *cb set if a callback stopped the run. */
static double dp5_step(mb_ctx *c, mb_work *w, double t, double h, double rtol, double atol,
                       int *stop)
{
    const int n = w->n;
    double *k = w->k;
    for (int s = 1; s < 7; ++s) {
        for (int i = 0; i < n; ++i) {
            double acc = 0.0;
            for (int j = 0; j < s; ++j) acc += dp5_a[s][j] * k[j * n + i];
            w->ytmp[i] = w->y[i] + h * acc;
        }
        double *dst = k + s * n;
        const int st = mb_f(c, t + dp5_c[s] * h, w->ytmp, dst);
        if (st == MB_ERR_CALLBACK) { *stop = st; return -1.0; }
        if (st) return INFINITY;
        if (s == 6) memcpy(w->y1, w->ytmp, sizeof(double) * n);  /* row 6 of a is b */
    }
    /* An overflowing y1 can give a finite (even zero) error estimate. */
    for (int i = 0; i < n; ++i)
        if (!isfinite(w->y1[i])) return INFINITY;
    for (int i = 0; i < n; ++i) {
        double acc = 0.0;
        for (int j = 0; j < 7; ++j) acc += dp5_e[j] * k[j * n + i];
        w->err_scale[i] = h * acc;
    }
    return rms_scaled(w->err_scale, w->y, w->y1, rtol, atol, n);
}

static void dp5_dense_prepare(mb_work *w, double h)
{
    const int n = w->n;
    const double *k = w->k;
    double *dy = w->dense, *bs = w->dense + n, *r4 = w->dense + 2 * n, *r5 = w->dense + 3 * n;
    for (int i = 0; i < n; ++i) {
        dy[i] = w->y1[i] - w->y[i];
        bs[i] = h * k[i] - dy[i];
        r4[i] = dy[i] - h * k[6 * n + i] - bs[i];
        double acc = 0.0;
        for (int j = 0; j < 7; ++j) acc += dp5_d[j] * k[j * n + i];
        r5[i] = h * acc;
    }
}

static void dp5_dense_eval(const mb_work *w, double th, double *out)
{
    const int n = w->n;
    const double *dy = w->dense, *bs = w->dense + n, *r4 = w->dense + 2 * n, *r5 = w->dense + 3 * n;
    const double th1 = 1.0 - th;
    for (int i = 0; i < n; ++i)
        out[i] = w->y[i] + th * (dy[i] + th1 * (bs[i] + th * (r4[i] + th1 * r5[i])));
}

/* ---- Dormand-Prince 8(5,3) --------------------------------------------- */
/* dp8_c[16], dp8_a[16][16], dp8_b[12], dp8_e3[12], dp8_e5[12], dp8_d[4][16]
 * are defined by the generated prelude (see tableaux.py). */

static double dp8_step(mb_ctx *c, mb_work *w, double t, double h, double rtol, double atol,
                       int *stop)
{
    const int n = w->n;
    double *k = w->k;
    for (int s = 1; s < 12; ++s) {
        for (int i = 0; i < n; ++i) {
            double acc = 0.0;
            for (int j = 0; j < s; ++j) acc += dp8_a[s][j] * k[j * n + i];
            w->ytmp[i] = w->y[i] + h * acc;
        }
        const int st = mb_f(c, t + dp8_c[s] * h, w->ytmp, k + s * n);
        if (st == MB_ERR_CALLBACK) { *stop = st; return -1.0; }
        if (st) return INFINITY;
    }
    double e5 = 0.0, e3 = 0.0;
    for (int i = 0; i < n; ++i) {
        double acc = 0.0, a3 = 0.0, a5 = 0.0;
        for (int j = 0; j < 12; ++j) {
            const double kj = k[j * n + i];
            acc += dp8_b[j] * kj;
            a3 += dp8_e3[j] * kj;
            a5 += dp8_e5[j] * kj;
        }
        w->y1[i] = w->y[i] + h * acc;
        const double sc = atol + rtol * fmax(fabs(w->y[i]), fabs(w->y1[i]));
        e3 += (a3 / sc) * (a3 / sc);
        e5 += (a5 / sc) * (a5 / sc);
    }
    if (!isfinite(e3) || !isfinite(e5)) return INFINITY;
    for (int i = 0; i < n; ++i)   /* an infinite y1 can give e5 = 0: not accepted */
        if (!isfinite(w->y1[i])) return INFINITY;
    double den = e5 + 0.01 * e3;
    if (den <= 0.0) den = 1.0;
    return fabs(h) * e5 / sqrt(den * n);
}

/* Needs k rows 0..11 of the step and row 12 = f(t + h, y1); computes the
 * three extra stages (rows 13..15) and the 7 coefficient vectors. */
static int dp8_dense_prepare(mb_ctx *c, mb_work *w, double t, double h)
{
    const int n = w->n;
    double *k = w->k;
    for (int s = 13; s < 16; ++s) {
        for (int i = 0; i < n; ++i) {
            double acc = 0.0;
            for (int j = 0; j < s; ++j) acc += dp8_a[s][j] * k[j * n + i];
            w->ytmp[i] = w->y[i] + h * acc;
        }
        const int st = mb_f(c, t + dp8_c[s] * h, w->ytmp, k + s * n);
        if (st) return st;
    }
    double *F = w->dense;
    for (int i = 0; i < n; ++i) {
        const double dy = w->y1[i] - w->y[i];
        F[i] = dy;
        F[n + i] = h * k[i] - dy;
        F[2 * n + i] = 2.0 * dy - h * (k[12 * n + i] + k[i]);
        for (int r = 0; r < 4; ++r) {
            double acc = 0.0;
            for (int j = 0; j < 16; ++j) acc += dp8_d[r][j] * k[j * n + i];
            F[(3 + r) * n + i] = h * acc;
        }
    }
    return 0;
}

/* y + th (F0 + (1-th) (F1 + th (F2 + (1-th) (F3 + th (F4 + (1-th) (F5 + th F6)))))) */
static void dp8_dense_eval(const mb_work *w, double th, double *out)
{
    const int n = w->n;
    const double *F = w->dense;
    const double th1 = 1.0 - th;
    for (int i = 0; i < n; ++i) {
        double v = F[6 * n + i];
        v = F[5 * n + i] + th * v;
        v = F[4 * n + i] + th1 * v;
        v = F[3 * n + i] + th * v;
        v = F[2 * n + i] + th1 * v;
        v = F[1 * n + i] + th * v;
        v = F[0 * n + i] + th1 * v;
        out[i] = w->y[i] + th * v;
    }
}


/* ---- Events --------------------------------------------------------------- */
/* g(data, t, x, out) writes the n event values; 0, or non-zero to stop (a
 * Python callback failed).  record(which, t, x) is told each event found. */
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

/* The values at the start of the current step, and the sign each function
 * last had where it was not zero (0: not yet known, e.g. g(t0) = 0, which is
 * never reported, as in CVODE). */
typedef struct {
    double *g_old, *g_new, *g_tmp, *t_root, *x_tmp;
    signed char *sign;
} mb_event_work;

static int mb_event_eval(mb_ctx *c, const mb_events *ev, double t, const double *x, double *g)
{
    /* Inputs given by callbacks may depend on the state: refresh them here. */
    if (c->inputs && c->inputs(t, x, c->r) != 0) return MB_ERR_CALLBACK;
    if (ev->g(ev->data, t, x, g) != 0) return MB_ERR_CALLBACK;
    return 0;
}

static void mb_dense_at(const mb_work *w, int method, double t, double h, double tq,
                        double *out)
{
    if (method == 0) dp5_dense_eval(w, (tq - t) / h, out);
    else dp8_dense_eval(w, (tq - t) / h, out);
}

/* The zero of event i in [a, b], fa and fb of opposite signs: Brent's method
 * (zeroin, Brent 1973) on g_i(s, dense(s)), to tol in s. */
static int mb_event_root(mb_ctx *c, const mb_events *ev, mb_event_work *e, const mb_work *w,
                         int method, double t, double h, int i, double a, double fa, double b,
                         double fb, double tol, double *root)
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
        mb_dense_at(w, method, t, h, b, e->x_tmp);
        const int st = mb_event_eval(c, ev, b, e->x_tmp, e->g_tmp);
        if (st) return st;
        fb = e->g_tmp[i];
        if ((fb > 0.0) == (fc > 0.0)) { cc = a; fc = fa; d = b - a; ee = d; }
    }
    *root = b;
    return 0;
}

/* After an accepted step t -> t_new (w->y1, dense output not yet prepared
 * unless *dense_ready): find the events in (t, t_new], report them in time
 * order, and if a terminal one is among them set *stop and *t_reach to its
 * time.  Returns 0, MB_ERR_CALLBACK, or 1 if a dense-output stage was not
 * finite (the step is then retried smaller, nothing reported). */
static int mb_events_step(mb_ctx *c, const mb_events *ev, mb_event_work *e, mb_work *w,
                          int method, double t, double h, double t_new, int *dense_ready,
                          double *t_reach, int *stop)
{
    const int n = ev->n;
    int st = mb_event_eval(c, ev, t_new, w->y1, e->g_new);
    if (st) return st;
    int any = 0;
    for (int i = 0; i < n; ++i) {
        e->t_root[i] = INFINITY;
        const double gn = e->g_new[i];
        const int s = e->sign[i];
        if (s == 0 || isnan(gn) || gn * s > 0.0) continue;
        const int crossing = s < 0 ? 1 : -1;
        if (ev->direction[i] == 0 || ev->direction[i] == crossing) { e->t_root[i] = -1.0; any = 1; }
    }
    if (any) {
        if (!*dense_ready) {
            if (method == 0) dp5_dense_prepare(w, h);
            else {
                st = dp8_dense_prepare(c, w, t, h);
                if (st == MB_ERR_CALLBACK) return st;
                if (st) return 1;
            }
            *dense_ready = 1;
        }
        const double tol = 4.0 * DBL_EPSILON * (fabs(t) + fabs(h));
        for (int i = 0; i < n; ++i) {
            if (e->t_root[i] == INFINITY) continue;
            double root;
            st = mb_event_root(c, ev, e, w, method, t, h, i, t, e->g_old[i], t_new,
                               e->g_new[i], tol, &root);
            if (st) return st;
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
            if (tr == t_new) memcpy(e->x_tmp, w->y1, sizeof(double) * w->n);
            else mb_dense_at(w, method, t, h, tr, e->x_tmp);
            if (ev->record(first, tr, e->x_tmp) != 0) return MB_ERR_CALLBACK;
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

/* Integrate from times[0] and write the states at every time into out
 * (n_times x MB_NX, row-major).  r holds the input values; a callback, if
 * given, updates its slots before each evaluation.  Returns an MB_* code;
 * t_stop[0] is the last time reached, t_stop[1] the largest accepted step;
 * stats = {steps, rejected, evaluations}. */
static int mb_integrate_impl(int method, int n_times, const double *times, const double *x0,
                             const double *p, double *r, mb_input_fn inputs, double rtol,
                             double atol, double max_step, long max_steps, double *out,
                             double *t_stop, long *stats, const mb_events *ev)
{
    const int n = MB_NX;
    if (method != 0 && method != 1) return MB_ERR_METHOD;  /* even for a trivial run */
    /* One allocation per run for the work vectors and the MB_NK constants
     * (on the heap: tens of thousands of them for big models). */
    double *mem = malloc(sizeof(double) * ((size_t)n * (4 + 16 + 7) + MB_NKA));
    if (!mem) return MB_ERR_MEMORY;
    double *k = mem + (size_t)n * (4 + 16 + 7);
    mb_constants(p, k);
    mb_ctx c = {p, k, r, inputs, 0};
    mb_work w;
    mb_event_work ew = {0};
    void *event_mem = NULL;  /* the events' work vectors, when there are events */
    int status = MB_OK;
    long steps = 0, rejected = 0;
    double t = times[0];
    t_stop[0] = t;
    t_stop[1] = 0.0;
    memcpy(out, x0, sizeof(double) * n);
    if (n_times <= 1 || n == 0) {
        for (int j = 1; j < n_times; ++j) memcpy(out + (size_t)j * n, x0, sizeof(double) * n);
        stats[0] = stats[1] = stats[2] = 0;
        free(mem);
        return MB_OK;
    }
    const int order = method == 0 ? 5 : 8;          /* of the propagated solution */
    const double alpha = method == 0 ? 0.2 - 0.04 * 0.75 : 1.0 / 8.0;
    const double beta = method == 0 ? 0.04 : 0.0;   /* PI control for DOPRI5 only */
    const double fac_min = method == 0 ? 0.2 : 0.333, fac_max = method == 0 ? 10.0 : 6.0;
    const double safe = 0.9;
    w.n = n; w.y = mem; w.y1 = mem + n; w.ytmp = mem + 2 * n; w.err_scale = mem + 3 * n;
    w.k = mem + 4 * n; w.dense = mem + 20 * n;
    memcpy(w.y, x0, sizeof(double) * n);

    const double t_end = times[n_times - 1];
    int next = 1;                                    /* next output index */
    int st = mb_f(&c, t, w.y, w.k);
    if (st) { status = st == MB_ERR_CALLBACK ? st : MB_ERR_NONFINITE; goto done; }
    if (ev && ev->n > 0) {
        event_mem = malloc(sizeof(double) * ((size_t)4 * ev->n + n) + (size_t)ev->n);
        if (!event_mem) { status = MB_ERR_MEMORY; goto done; }
        ew.g_old = event_mem; ew.g_new = ew.g_old + ev->n; ew.g_tmp = ew.g_new + ev->n;
        ew.t_root = ew.g_tmp + ev->n; ew.x_tmp = ew.t_root + ev->n;
        ew.sign = (signed char *)(ew.x_tmp + n);
        st = mb_event_eval(&c, ev, t, w.y, ew.g_old);
        if (st) { status = st; goto done; }
        for (int i = 0; i < ev->n; ++i)
            ew.sign[i] = ew.g_old[i] > 0.0 ? 1 : (ew.g_old[i] < 0.0 ? -1 : 0);
    } else ev = NULL;
    double h;
    st = initial_step(&c, &w, t, t_end, order, rtol, atol, max_step, &h);
    if (st) { status = st; goto done; }
    double err_old = 1e-4;
    int last_rejected = 0, last_nonfinite = 0;

    while (next < n_times) {
        if (steps >= max_steps) { status = MB_ERR_MAX_STEPS; break; }
        if (h < 16.0 * DBL_EPSILON * fabs(t) || h < DBL_MIN) {
            status = last_nonfinite ? MB_ERR_NONFINITE : MB_ERR_UNDERFLOW; break;
        }
        /* Land exactly on the end; avoid a sliver of a last step by stretching
         * this one by up to 1%, but never beyond max_step.  t + (t_end - t)
         * need not round to t_end, so the last step's end is set, not summed. */
        const int last = t + 1.01 * h >= t_end && t_end - t <= max_step;
        if (last) h = t_end - t;
        int stop = 0;
        const double err = method == 0 ? dp5_step(&c, &w, t, h, rtol, atol, &stop)
                                       : dp8_step(&c, &w, t, h, rtol, atol, &stop);
        if (stop) { status = stop; break; }
        ++steps;
        if (!(err <= 1.0)) {                          /* rejected (or nan) */
            ++rejected;
            last_nonfinite = !isfinite(err);
            const double fac = isfinite(err) ? fmax(fac_min, safe * pow(err, -alpha)) : fac_min;
            h *= fmin(fac, 1.0);
            last_rejected = 1;
            continue;
        }
        /* Accepted: f at the new point is the next step's first stage. */
        const double t_new = last ? t_end : t + h;
        double *f_new = method == 0 ? w.k + 6 * n : w.k + 12 * n;
        if (method == 1) {
            st = mb_f(&c, t_new, w.y1, f_new);
            if (st == MB_ERR_CALLBACK) { status = st; break; }
            /* Not finite at the end (or in a dense-output stage below): as for
             * a stage of the step, reject it and try a smaller one; if that
             * never helps, h underflows and MB_ERR_NONFINITE is reported. */
            if (st) goto reject_nonfinite;
        }
        int dense_ready = 0, stopped = 0;
        double t_reach = t_new;                      /* outputs are written up to here */
        if (ev) {
            st = mb_events_step(&c, ev, &ew, &w, method, t, h, t_new, &dense_ready, &t_reach,
                                &stopped);
            if (st == MB_ERR_CALLBACK) { status = st; break; }
            if (st) goto reject_nonfinite;
        }
        if (next < n_times && times[next] <= t_reach) {
            if (!dense_ready) {
                if (method == 0) dp5_dense_prepare(&w, h);
                else {
                    st = dp8_dense_prepare(&c, &w, t, h);
                    if (st == MB_ERR_CALLBACK) { status = st; break; }
                    if (st) goto reject_nonfinite;
                }
            }
            while (next < n_times && times[next] <= t_reach) {
                double *dst = out + (size_t)next * n;
                if (times[next] == t_new) memcpy(dst, w.y1, sizeof(double) * n);
                else if (method == 0) dp5_dense_eval(&w, (times[next] - t) / h, dst);
                else dp8_dense_eval(&w, (times[next] - t) / h, dst);
                ++next;
            }
        }
        if (stopped) { t = t_reach; status = MB_EVENT_STOP; break; }
        memcpy(w.y, w.y1, sizeof(double) * n);
        memcpy(w.k, f_new, sizeof(double) * n);
        t = t_new;
        double fac = safe * pow(err, -alpha) * pow(err_old, beta);
        if (!(err > 0.0)) fac = fac_max;
        fac = fmin(fac_max, fmax(fac_min, fac));
        if (last_rejected) fac = fmin(fac, 1.0);
        if (h > t_stop[1]) t_stop[1] = h;
        h = fmin(h * fac, max_step);
        err_old = fmax(err, 1e-4);
        last_rejected = 0;
        last_nonfinite = 0;
        continue;
reject_nonfinite:
        ++rejected;
        last_nonfinite = 1;
        last_rejected = 1;
        h *= fac_min;
    }
done:
    t_stop[0] = t;
    stats[0] = steps; stats[1] = rejected; stats[2] = c.nfev;
    free(event_mem);
    free(mem);
    return status;
}

/* Integrate from times[0] and write the states at every time into out
 * (n_times x MB_NX, row-major).  r holds the input values; a callback, if
 * given, updates its slots before each evaluation.  Returns an MB_* code;
 * t_stop[0] is the last time reached, t_stop[1] the largest accepted step;
 * stats = {steps, rejected, evaluations}. */
int mb_integrate(int method, int n_times, const double *times, const double *x0,
                 const double *p, double *r, mb_input_fn inputs, double rtol, double atol,
                 double max_step, long max_steps, double *out, double *t_stop, long *stats)
{
    return mb_integrate_impl(method, n_times, times, x0, p, r, inputs, rtol, atol, max_step,
                             max_steps, out, t_stop, stats, NULL);
}

/* mb_integrate with events ev (see mb_events): MB_EVENT_STOP when a terminal
 * one ended the run at t_stop[0] (the outputs up to it are written). */
int mb_integrate_events(int method, int n_times, const double *times, const double *x0,
                        const double *p, double *r, mb_input_fn inputs, double rtol,
                        double atol, double max_step, long max_steps, double *out,
                        double *t_stop, long *stats, const mb_events *ev)
{
    return mb_integrate_impl(method, n_times, times, x0, p, r, inputs, rtol, atol, max_step,
                             max_steps, out, t_stop, stats, ev);
}
