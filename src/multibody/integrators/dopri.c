/* multibody: adaptive explicit Runge-Kutta integrators whose whole loop runs in C.
 *
 *   MB_RK45:  Dormand-Prince 5(4), 7 stages, first-same-as-last, with its
 *             order-4 continuous extension (Dormand & Prince 1980; Hairer,
 *             Norsett & Wanner, Solving ODEs I, sec. II.5-II.6).
 *   MB_DOP853: Dormand-Prince 8(5,3), 12 stages, the 5th- and 3rd-order
 *             error estimates combined, and the order-7 dense output from 3
 *             extra stages (same references), with a check of that dense
 *             output (below).
 *
 * Step-size control is the standard one of that book: the error is the RMS
 * over components of err_i / (atol + rtol max(|y_i|, |y_new_i|)), a step is
 * accepted if it is <= 1, and the next step is h * safe * err^-alpha
 * (times errold^beta for the PI control of DOPRI5), clamped, and not
 * allowed to grow right after a rejection.  The coefficient tables for
 * DOP853 are emitted by Python (multibody.integrators.tableaux) in front
 * of this file; DOPRI5's are written out below.
 *
 * Dense-output check (DOP853).  The step's error estimate says nothing about
 * the interpolant between its ends, and on some problems DOP853's estimate
 * also cancels by chance (issue 12: a driven oscillator at rtol = atol =
 * 1e-9 had steps of 0.5 s whose order-7 interpolant was 230 tolerances off,
 * 1e-6 in the velocity, while the step ends were right).  So every step that
 * passes its own test also builds the interpolant u and measures its defect
 * d = u' - f(t, u) at theta = 0.8 (one more evaluation); (h/3)|d| estimates
 * the interpolant's error (for an error shaped like theta^2 (1-theta)^2, as
 * an interpolant matching both ends and their slopes has, h |d(0.8)| is
 * about 3 times its largest value), and the step is accepted only if that
 * is within the tolerance too.  Cost: 4 more evaluations per step (the 3
 * dense stages were needed anyway wherever an output falls in the step).
 *
 * Stiffness test (Hairer's, in both loops).  After an accepted step, h rho
 * with rho = |f(y1) - f(Y)| / |y1 - Y| (Y the last stage's argument, at
 * the same time as y1) estimates h times the dominant eigenvalue; when it
 * exceeds the edge of the method's stability region (3.25 for DOPRI5, 6.1
 * for DOP853) in 15 accepted steps with no run of 6 below, the step size is
 * limited by stability, not accuracy: the problem is stiff here.
 *
 * This file follows loop.c (mb_run, mb_ctx, mb_f, polling).
 */

#ifndef MB_STIFF_EDGE_RK45
#define MB_STIFF_EDGE_RK45 3.25
#endif
#ifndef MB_STIFF_EDGE_DOP853
#define MB_STIFF_EDGE_DOP853 6.1
#endif

typedef struct {
    int n;            /* states */
    double *y, *y1, *ytmp, *err_scale, *ysti;
    double *k;        /* stages, row s = k + s * n; 16 rows and a scratch row */
    double *dense;    /* dense-output coefficient vectors, up to 7 rows */
} mb_work;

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
        if (s == 5) memcpy(w->ysti, w->ytmp, sizeof(double) * n);  /* c = 1: for the stiffness test */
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
    return mb_rms_scaled(w->err_scale, w->y, w->y1, rtol, atol, n);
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
        dp8_row(s, k, w->ytmp);   /* the stage sums are generated (tableaux.py) */
        for (int i = 0; i < n; ++i) w->ytmp[i] = w->y[i] + h * w->ytmp[i];
        const int st = mb_f(c, t + dp8_c[s] * h, w->ytmp, k + s * n);
        if (st == MB_ERR_CALLBACK) { *stop = st; return -1.0; }
        if (st) return INFINITY;
    }
    memcpy(w->ysti, w->ytmp, sizeof(double) * n);  /* stage 11, c = 1: for the stiffness test */
    double e5 = 0.0, e3 = 0.0;
    double *a3 = w->err_scale, *a5 = k + 16 * n;   /* scratch: err_scale, k row 16 */
    dp8_sum_b(k, w->y1);
    dp8_sum_e3(k, a3);
    dp8_sum_e5(k, a5);
    for (int i = 0; i < n; ++i) {
        w->y1[i] = w->y[i] + h * w->y1[i];
        const double sc = atol + rtol * fmax(fabs(w->y[i]), fabs(w->y1[i]));
        e3 += (a3[i] / sc) * (a3[i] / sc);
        e5 += (a5[i] / sc) * (a5[i] / sc);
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
        dp8_row(s, k, w->ytmp);
        for (int i = 0; i < n; ++i) w->ytmp[i] = w->y[i] + h * w->ytmp[i];
        const int st = mb_f(c, t + dp8_c[s] * h, w->ytmp, k + s * n);
        if (st) return st;
    }
    double *F = w->dense;
    for (int r = 0; r < 4; ++r) dp8_sum_d(r, k, F + (3 + r) * n);
    for (int i = 0; i < n; ++i) {
        const double dy = w->y1[i] - w->y[i];
        F[i] = dy;
        F[n + i] = h * k[i] - dy;
        F[2 * n + i] = 2.0 * dy - h * (k[12 * n + i] + k[i]);
        for (int r = 3; r < 7; ++r) F[r * n + i] *= h;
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

/* The defect of the interpolant at theta (see the top): d = u'(theta) - f(t + theta h, u),
 * returned as (h/3) times its scaled RMS norm (ytmp, err_scale and k row 16 are scratch).
 * Negative with *stop set if a callback stopped the run; inf if f is not finite. */
static double dp8_dense_defect(mb_ctx *c, mb_work *w, double t, double h, double theta,
                               double rtol, double atol, int *stop)
{
    const int n = w->n;
    const double *F = w->dense;
    const double th = theta, th1 = 1.0 - theta;
    double *du = w->err_scale, *u = w->ytmp;
    for (int i = 0; i < n; ++i) {
        /* The nested form of dp8_dense_eval, differentiated along (value, d/dtheta). */
        double v = F[6 * n + i], dv = 0.0;
        dv = v + th * dv;   v = F[5 * n + i] + th * v;
        dv = -v + th1 * dv; v = F[4 * n + i] + th1 * v;
        dv = v + th * dv;   v = F[3 * n + i] + th * v;
        dv = -v + th1 * dv; v = F[2 * n + i] + th1 * v;
        dv = v + th * dv;   v = F[1 * n + i] + th * v;
        dv = -v + th1 * dv; v = F[0 * n + i] + th1 * v;
        u[i] = w->y[i] + th * v;
        du[i] = (v + th * dv) / h;    /* du/dt */
    }
    double *fu_row = w->k + 16 * n;   /* the scratch row after the 16 stages */
    const int st = mb_f(c, t + th * h, u, fu_row);
    if (st == MB_ERR_CALLBACK) { *stop = st; return -1.0; }
    if (st) return INFINITY;
    for (int i = 0; i < n; ++i) du[i] = (h / 3.0) * (du[i] - fu_row[i]);
    return mb_rms_scaled(du, w->y, w->y1, rtol, atol, n);
}

/* The state at tq in the step (t, t + h), for the events (mb_dense_fn). */
static void dp5_at(const void *work, double t, double h, double tq, double *out)
{
    dp5_dense_eval((const mb_work *)work, (tq - t) / h, out);
}

static void dp8_at(const void *work, double t, double h, double tq, double *out)
{
    dp8_dense_eval((const mb_work *)work, (tq - t) / h, out);
}

/* The explicit loop: from run->times[0], every output from the dense output.
 * Stops with MB_STIFF (state in run->x_end) if run->stiffness == 1 and the
 * stiffness test fires. */
static int dopri_run(mb_run *run, mb_ctx *c)
{
    const int n = MB_NX, method = run->method;
    const int n_times = run->n_times;
    const double *times = run->times;
    const double rtol = run->rtol, atol = run->atol, max_step = run->max_step;
    double *out = run->out;
    double *mem = malloc(sizeof(double) * (size_t)n * (5 + 17 + 7));
    if (!mem) return MB_ERR_MEMORY;
    mb_work w;
    w.n = n; w.y = mem; w.y1 = mem + n; w.ytmp = mem + 2 * n; w.err_scale = mem + 3 * n;
    w.ysti = mem + 4 * n; w.k = mem + 5 * n; w.dense = mem + 22 * n;
    memcpy(w.y, run->x0, sizeof(double) * n);
    mb_poll_state poll;
    mb_poll_init(&poll, run->control);
    mb_event_work ew = {0};

    const int order = method == MB_RK45 ? 5 : 8;          /* of the propagated solution */
    const double alpha = method == MB_RK45 ? 0.2 - 0.04 * 0.75 : 1.0 / 8.0;
    const double beta = method == MB_RK45 ? 0.04 : 0.0;   /* PI control for DOPRI5 only */
    const double fac_min = method == MB_RK45 ? 0.2 : 0.333;
    const double fac_max = method == MB_RK45 ? 10.0 : 6.0;
    const double safe = 0.9;
    const double stiff_edge = method == MB_RK45 ? MB_STIFF_EDGE_RK45 : MB_STIFF_EDGE_DOP853;
    int status = MB_OK;
    long steps = 0, rejected = 0;
    int n_stiff = 0, n_nonstiff = 0;
    double t = times[0];
    const double t_end = times[n_times - 1];
    int next = 1;                                    /* next output index */
    double h = 0.0;
    int st = mb_f(c, t, w.y, w.k);
    if (st) { status = st == MB_ERR_CALLBACK ? st : MB_ERR_NONFINITE; goto done; }
    if (run->events) {
        st = mb_events_init(c, run->events, &ew, t, w.y);
        if (st) { status = st; goto done; }
    }
    if (run->h0 > 0) h = fmin(run->h0, fmin(max_step, t_end - t));
    else {
        st = mb_initial_step(c, n, w.y, w.k, w.k + n, w.ytmp, t, t_end, order, rtol, atol,
                             max_step, &h);
        if (st) { status = st; goto done; }
    }
    double err_old = 1e-4;
    int last_rejected = 0, last_nonfinite = 0;

    while (next < n_times) {
        if (mb_poll(&poll, t, steps)) { status = MB_ERR_STOPPED; break; }
        if (steps >= run->max_steps) { status = MB_ERR_MAX_STEPS; break; }
        if (mb_underflow(h, t)) {
            status = last_nonfinite ? MB_ERR_NONFINITE : MB_ERR_UNDERFLOW; break;
        }
        /* t + (t_end - t) need not round to t_end, so the last step's end is set, not summed. */
        const int last = mb_last_step(t, &h, t_end, max_step);
        int stop = 0;
        double err = method == MB_RK45 ? dp5_step(c, &w, t, h, rtol, atol, &stop)
                                       : dp8_step(c, &w, t, h, rtol, atol, &stop);
        if (stop) { status = stop; break; }
        ++steps;
        const double t_new = last ? t_end : t + h;
        double *f_new = method == MB_RK45 ? w.k + 6 * n : w.k + 12 * n;
        int dense_ready = 0;
        if (err <= 1.0 && method == MB_DOP853) {
            /* f at the end (the next step's first stage), the dense stages and
             * the defect check. Not finite there: as for a stage of the step,
             * reject it and try a smaller one; if that never helps, h
             * underflows and MB_ERR_NONFINITE is reported. */
            st = mb_f(c, t_new, w.y1, f_new);
            if (st == MB_ERR_CALLBACK) { status = st; break; }
            if (st) goto reject_nonfinite;
            st = dp8_dense_prepare(c, &w, t, h);
            if (st == MB_ERR_CALLBACK) { status = st; break; }
            if (st) goto reject_nonfinite;
            dense_ready = 1;
            const double defect = dp8_dense_defect(c, &w, t, h, 0.8, rtol, atol, &stop);
            if (stop) { status = stop; break; }
            if (!isfinite(defect)) goto reject_nonfinite;
            err = fmax(err, defect);
        }
        if (!(err <= 1.0)) {                          /* rejected (or nan) */
            ++rejected;
            last_nonfinite = !isfinite(err);
            const double fac = isfinite(err) ? fmax(fac_min, safe * pow(err, -alpha)) : fac_min;
            h *= fmin(fac, 1.0);
            last_rejected = 1;
            continue;
        }
        /* Accepted.  Events first: a terminal one ends the outputs at its time. */
        double t_reach = t_new;
        int event_stop = 0;
        if (run->events) {
            if (method == MB_RK45) { dp5_dense_prepare(&w, h); dense_ready = 1; }
            st = mb_events_step(c, run->events, &ew, method == MB_RK45 ? dp5_at : dp8_at, &w,
                                t, h, t_new, w.y1, &t_reach, &event_stop);
            if (st) { status = st; break; }
        }
        if (next < n_times && times[next] <= t_reach) {
            if (method == MB_RK45) { if (!dense_ready) dp5_dense_prepare(&w, h); }
            else if (!dense_ready) {
                st = dp8_dense_prepare(c, &w, t, h);
                if (st == MB_ERR_CALLBACK) { status = st; break; }
                if (st) goto reject_nonfinite;
            }
            while (next < n_times && times[next] <= t_reach) {
                double *dst = out + (size_t)next * n;
                if (times[next] == t_new) memcpy(dst, w.y1, sizeof(double) * n);
                else if (method == MB_RK45) dp5_dense_eval(&w, (times[next] - t) / h, dst);
                else dp8_dense_eval(&w, (times[next] - t) / h, dst);
                ++next;
            }
        }
        if (event_stop) {
            t = t_reach;
            memcpy(w.y, ew.x_event, sizeof(double) * n);
            status = MB_EVENT_STOP;
            break;
        }
        if (run->stiffness) {
            double num = 0.0, den = 0.0;
            const double *f_sti = method == MB_RK45 ? w.k + 5 * n : w.k + 11 * n;
            for (int i = 0; i < n; ++i) {
                const double df = f_new[i] - f_sti[i], dy = w.y1[i] - w.ysti[i];
                num += df * df;
                den += dy * dy;
            }
            if (den > 0.0) {
                const double hrho = h * sqrt(num / den);
                if (hrho > stiff_edge) {
                    n_nonstiff = 0;
                    if (++n_stiff == 15 && !run->stiff) {
                        run->stiff = 1; run->stiff_t = t_new; run->stiff_hrho = hrho;
                    }
                } else if (++n_nonstiff == 6) n_stiff = 0;
            }
        }
        memcpy(w.y, w.y1, sizeof(double) * n);
        memcpy(w.k, f_new, sizeof(double) * n);
        t = t_new;
        double fac = safe * pow(err, -alpha) * pow(err_old, beta);
        if (!(err > 0.0)) fac = fac_max;
        fac = fmin(fac_max, fmax(fac_min, fac));
        if (last_rejected) fac = fmin(fac, 1.0);
        if (h > run->h_max) run->h_max = h;
        h = fmin(h * fac, max_step);
        err_old = fmax(err, 1e-4);
        last_rejected = 0;
        last_nonfinite = 0;
        if (run->stiff && run->stiffness == 1 && next < n_times) { status = MB_STIFF; break; }
        continue;
reject_nonfinite:
        ++rejected;
        last_nonfinite = 1;
        last_rejected = 1;
        h *= fac_min;
    }
done:
    run->t_end = t;
    run->h = h;
    run->n_out = next;
    memcpy(run->x_end, w.y, sizeof(double) * n);
    run->steps += steps; run->rejected += rejected;
    free(ew.mem);
    free(mem);
    return status;
}
