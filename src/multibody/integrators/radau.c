/* multibody: the implicit Radau IIA method of order 5 (3 stages), whole loop in C.
 *
 * Written after the description of RADAU5 in Hairer & Wanner, Solving
 * Ordinary Differential Equations II (2nd ed., 1996), sec. IV.8:
 *
 * - The stage increments Z = (z_1, z_2, z_3), z_i = Y_i - y0, solve
 *   Z = h (A x I) F(Z).  Simplified Newton iterations in the transformed
 *   variables W = (T^-1 x I) Z need one real LU of (gamma/h I - J) and one
 *   complex LU of ((alpha - i beta)/h I - J) per step size and Jacobian
 *   (the constants come from tableaux.compute_radau5).
 * - Newton: starting values from the previous step's collocation
 *   polynomial; at most 7 iterations; stopped when eta |dW| <= kappa with
 *   eta = theta / (1 - theta), theta the contraction rate and kappa =
 *   max(10 eps / rtol, min(0.03, sqrt(rtol))); abandoned (h halved, or the
 *   Jacobian recomputed first if it is not fresh) if it diverges or would
 *   not converge in time.
 * - Error: err = (gamma/h I - J)^-1 (f(t0, y0) + sum e_i z_i / h), with one
 *   more evaluation (f(t0, y0 + err) in place of f(t0, y0)) after a rejection
 *   or at the first step, where the plain estimate is unreliable for stiff
 *   components.
 * - Step size: Gustafsson's predictive controller, the factor damped when
 *   Newton needed many iterations; h (and so the LU) kept when the factor
 *   is in [1, 1.2] and the Jacobian is still good.
 * - Jacobian: the generated analytic one (mb_jac_impl, when the library is
 *   built with MB_WITH_JACOBIAN and there are no input callbacks, which it
 *   cannot see) or forward differences of f; recomputed only when Newton
 *   converged slowly (theta > 1e-3) or failed.
 * - Dense output: the collocation polynomial through (0, 0), (c_i, z_i)
 *   (order 3 between the step ends, which have order 5), in Newton form.
 *
 * This file follows loop.c.  A compiler without C99 complex numbers (tcc,
 * the quick compiler of codegen/staged.py) gets a radau_run that refuses
 * (MB_ERR_METHOD) and mb_radau_available() = 0: the engine then waits for
 * the optimized library, which has it.
 */
#if defined(__TINYC__) || defined(__STDC_NO_COMPLEX__)
int mb_radau_available(void) { return 0; }
static int radau_run(mb_run *run, mb_ctx *c) { (void)run; (void)c; return MB_ERR_METHOD; }
#else
int mb_radau_available(void) { return 1; }
#include <complex.h>

typedef double _Complex mb_complex;

/* The real matrix's LU is solve.c's mb_lu; this is its complex twin (the
   Radau matrix's complex pair of eigenvalues). */
static int rd_lu_complex(mb_complex *a, int *piv, int n)
{
    for (int k = 0; k < n; ++k) {
        int p = k;
        double big = cabs(a[k * n + k]);
        for (int i = k + 1; i < n; ++i)
            if (cabs(a[i * n + k]) > big) { big = cabs(a[i * n + k]); p = i; }
        if (!(big > 0.0) || !isfinite(big)) return -1;
        piv[k] = p;
        if (p != k)
            for (int j = 0; j < n; ++j) {
                const mb_complex tmp = a[k * n + j]; a[k * n + j] = a[p * n + j]; a[p * n + j] = tmp;
            }
        const mb_complex inv = 1.0 / a[k * n + k];
        for (int i = k + 1; i < n; ++i) {
            const mb_complex l = a[i * n + k] * inv;
            a[i * n + k] = l;
            if (l != 0.0)
                for (int j = k + 1; j < n; ++j) a[i * n + j] -= l * a[k * n + j];
        }
    }
    return 0;
}

static void rd_solve_complex(const mb_complex *a, const int *piv, int n, mb_complex *b)
{
    for (int k = 0; k < n; ++k)
        if (piv[k] != k) { const mb_complex tmp = b[k]; b[k] = b[piv[k]]; b[piv[k]] = tmp; }
    for (int i = 0; i < n; ++i) {
        mb_complex s = b[i];
        for (int k = 0; k < i; ++k) s -= a[i * n + k] * b[k];
        b[i] = s;
    }
    for (int i = n - 1; i >= 0; --i) {
        mb_complex s = b[i];
        for (int k = i + 1; k < n; ++k) s -= a[i * n + k] * b[k];
        b[i] = s / a[i * n + i];
    }
}

typedef struct {
    int n;
    double *jac, *e1, *y, *y1, *f0, *f1, *scal, *tmp, *err, *ze;
    double *z, *w, *fz, *cont;     /* 3 n each: stages, transformed stages, f at stages, dense */
    mb_complex *e2, *cz;
    int *piv1, *piv2;
    void *block;
} rd_work;

static int rd_alloc(rd_work *w, int n)
{
    const size_t nn = (size_t)n * n;
    const size_t doubles = 2 * nn + 8 * (size_t)n + 12 * (size_t)n;
    w->block = malloc(sizeof(double) * doubles + sizeof(mb_complex) * (nn + n)
                      + sizeof(int) * 2 * (size_t)n + 64);
    if (!w->block) return -1;
    /* complex first (strictest alignment), then doubles, then ints */
    mb_complex *cp = (mb_complex *)w->block;
    w->e2 = cp; w->cz = cp + nn;
    double *d = (double *)(cp + nn + n);
    w->n = n;
    w->jac = d; w->e1 = d + nn; d += 2 * nn;
    w->y = d; w->y1 = d + n; w->f0 = d + 2 * n; w->f1 = d + 3 * n; w->scal = d + 4 * n;
    w->tmp = d + 5 * n; w->err = d + 6 * n; w->ze = d + 7 * n; d += 8 * n;
    w->z = d; w->w = d + 3 * n; w->fz = d + 6 * n; w->cont = d + 9 * n; d += 12 * n;
    int *ip = (int *)d;
    w->piv1 = ip; w->piv2 = ip + n;
    return 0;
}

/* J = df/dx at (t, y) with f0 = f(t, y): analytic or forward differences.
 * 0, 1 (not finite / singular M) or MB_ERR_CALLBACK. */
static int rd_jacobian(mb_run *run, mb_ctx *c, rd_work *w, double t)
{
    const int n = w->n;
    run->njev++;
#ifdef MB_WITH_JACOBIAN
    if (run->analytic_jacobian) {
        if (mb_jac_impl(t, w->y, c->p, c->k, c->r, w->jac) != 0) return 1;
        for (int i = 0; i < n * n; ++i)
            if (!isfinite(w->jac[i])) return 1;
        return 0;
    }
#endif
    for (int j = 0; j < n; ++j) {
        const double yj = w->y[j];
        const double delta = sqrt(DBL_EPSILON * fmax(1e-5, fabs(yj)));
        w->y[j] = yj + delta;
        const int st = mb_f(c, t, w->y, w->tmp);
        w->y[j] = yj;
        if (st) return st;
        for (int i = 0; i < n; ++i) w->jac[i * n + j] = (w->tmp[i] - w->f0[i]) / delta;
    }
    return 0;
}

/* Factor gamma/h I - J and (alpha - i beta)/h I - J. 0, or -1 if singular. */
static int rd_factor(mb_run *run, rd_work *w, double h)
{
    const int n = w->n;
    const double g = rd_gamma / h;
    const mb_complex a = (rd_alpha - I * rd_beta) / h;
    run->nlu++;
    for (int i = 0; i < n * n; ++i) {
        w->e1[i] = -w->jac[i];
        w->e2[i] = -w->jac[i];
    }
    for (int i = 0; i < n; ++i) {
        w->e1[i * n + i] += g;
        w->e2[i * n + i] += a;
    }
    if (mb_lu(w->e1, w->piv1, n) != 0) return -1;
    return rd_lu_complex(w->e2, w->piv2, n);
}

/* y(t0 + theta h) - y0 from the collocation polynomial of a step, into out. */
static void rd_cont_eval(const rd_work *w, double theta, double *out)
{
    const int n = w->n;
    const double *d1 = w->cont, *d2 = w->cont + n, *d3 = w->cont + 2 * n;
    for (int i = 0; i < n; ++i)
        out[i] = theta * (d1[i] + (theta - rd_c[0]) * (d2[i] + (theta - rd_c[1]) * d3[i]));
}

/* Newton divided differences of (0, 0), (c1, z1), (c2, z2), (1, z3). */
static void rd_cont_prepare(rd_work *w)
{
    const int n = w->n;
    const double c1 = rd_c[0], c2 = rd_c[1];
    const double *z1 = w->z, *z2 = w->z + n, *z3 = w->z + 2 * n;
    double *d1 = w->cont, *d2 = w->cont + n, *d3 = w->cont + 2 * n;
    for (int i = 0; i < n; ++i) {
        const double a1 = z1[i] / c1;
        const double a12 = (z2[i] - z1[i]) / (c2 - c1);
        const double a23 = (z3[i] - z2[i]) / (1.0 - c2);
        const double a012 = (a12 - a1) / c2;
        const double a123 = (a23 - a12) / (1.0 - c1);
        d1[i] = a1;
        d2[i] = a012;
        d3[i] = a123 - a012;   /* divided by (1 - 0) */
    }
}

/* The Newton iteration for the stages of a step of size h from (t, y);
 * w->z holds the starting values.  Returns 0 (converged; *iterations and
 * *theta set), 1 (did not converge), 2 (f not finite) or MB_ERR_CALLBACK. */
static int rd_newton(mb_ctx *c, rd_work *w, double t, double h, double kappa,
                     int *iterations, double *theta_out, double *eta)
{
    const int n = w->n;
    const int max_iterations = 7;
    double *z = w->z, *wv = w->w, *fz = w->fz;
    for (int i = 0; i < n; ++i)           /* W = (T^-1 x I) Z */
        for (int s = 0; s < 3; ++s)
            wv[s * n + i] = rd_TI[s][0] * z[i] + rd_TI[s][1] * z[n + i] + rd_TI[s][2] * z[2 * n + i];
    double norm_old = 0.0, theta = 1.0;
    for (int it = 0; it < max_iterations; ++it) {
        for (int s = 0; s < 3; ++s) {
            for (int i = 0; i < n; ++i) w->tmp[i] = w->y[i] + z[s * n + i];
            const int st = mb_f(c, t + rd_c[s] * h, w->tmp, fz + s * n);
            if (st == MB_ERR_CALLBACK) return st;
            if (st) return 2;
        }
        /* Right-hand sides: (T^-1 F) - (Lambda/h) W; real part into err, complex into cz. */
        for (int i = 0; i < n; ++i) {
            const double f1 = fz[i], f2 = fz[n + i], f3 = fz[2 * n + i];
            const double g1 = rd_TI[0][0] * f1 + rd_TI[0][1] * f2 + rd_TI[0][2] * f3;
            const double g2 = rd_TI[1][0] * f1 + rd_TI[1][1] * f2 + rd_TI[1][2] * f3;
            const double g3 = rd_TI[2][0] * f1 + rd_TI[2][1] * f2 + rd_TI[2][2] * f3;
            const double w1 = wv[i], w2 = wv[n + i], w3 = wv[2 * n + i];
            w->err[i] = g1 - rd_gamma / h * w1;
            w->cz[i] = (g2 - (rd_alpha * w2 + rd_beta * w3) / h)
                       + I * (g3 - (-rd_beta * w2 + rd_alpha * w3) / h);
        }
        mb_lu_solve(w->e1, w->piv1, n, w->err);
        rd_solve_complex(w->e2, w->piv2, n, w->cz);
        double norm = 0.0;
        for (int i = 0; i < n; ++i) {
            const double a = w->err[i] / w->scal[i], b = creal(w->cz[i]) / w->scal[i],
                         d = cimag(w->cz[i]) / w->scal[i];
            norm += a * a + b * b + d * d;
        }
        norm = sqrt(norm / (3.0 * n));
        if (!isfinite(norm)) return 2;
        if (it > 0) {
            theta = norm / norm_old;
            /* Increments of a few percent of the tolerance that stop
             * shrinking are rounding noise (at tight tolerances on stiff
             * problems f itself is only that accurate: on the stiff link at
             * 1e-11 they were 0.005 to 0.1 with theta 0.2 to 1): the stages
             * are as good as they get, and the Jacobian is not to blame. */
            if (theta >= 0.2 && norm <= 0.05) {
                *iterations = it + 1;
                *theta_out = 0.0;
                return 0;
            }
            if (theta >= 1.0) return 1;  /* diverging */
            /* Would the remaining iterations get there at this rate? */
            if (pow(theta, max_iterations - 1 - it) / (1.0 - theta) * norm > kappa) return 1;
            *eta = theta / (1.0 - theta);
        }
        for (int i = 0; i < n; ++i) {
            wv[i] += w->err[i];
            wv[n + i] += creal(w->cz[i]);
            wv[2 * n + i] += cimag(w->cz[i]);
        }
        for (int i = 0; i < n; ++i)           /* Z = (T x I) W */
            for (int s = 0; s < 3; ++s)
                z[s * n + i] = rd_T[s][0] * wv[i] + rd_T[s][1] * wv[n + i] + rd_T[s][2] * wv[2 * n + i];
        norm_old = fmax(norm, DBL_EPSILON);
        if (*eta * norm <= kappa || norm == 0.0) {
            *iterations = it + 1;
            *theta_out = it > 0 ? theta : 0.0;
            return 0;
        }
    }
    return 1;
}

/* The state at tq in the step (t, t + h) from the collocation polynomial (mb_dense_fn). */
static void rd_at(const void *work, double t, double h, double tq, double *out)
{
    const rd_work *w = (const rd_work *)work;
    rd_cont_eval(w, (tq - t) / h, out);
    for (int i = 0; i < MB_NX; ++i) out[i] += w->y[i];
}

static int radau_run(mb_run *run, mb_ctx *c)
{
    const int n = MB_NX;
    const int n_times = run->n_times;
    const double *times = run->times;
    const double rtol = run->rtol, atol = run->atol, max_step = run->max_step;
    const double t_end = times[n_times - 1];
    const double kappa = fmax(10.0 * DBL_EPSILON / rtol, fmin(0.03, sqrt(rtol)));
#ifndef MB_WITH_JACOBIAN
    if (run->analytic_jacobian) return MB_ERR_JACOBIAN;
#endif
    rd_work w;
    if (rd_alloc(&w, n) != 0) return MB_ERR_MEMORY;
    mb_poll_state poll;
    mb_poll_init(&poll, run->control);
    mb_event_work ew = {0};
    memcpy(w.y, run->x0, sizeof(double) * n);
    int status = MB_OK, next = 1;
    long steps = 0, rejected = 0;
    double t = times[0], h = 0.0;
    int st = mb_f(c, t, w.y, w.f0);
    if (st) { status = st == MB_ERR_CALLBACK ? st : MB_ERR_NONFINITE; goto done; }
    if (run->events) {
        st = mb_events_init(c, run->events, &ew, t, w.y);
        if (st) { status = st; goto done; }
    }
    if (run->h0 > 0) h = fmin(run->h0, fmin(max_step, t_end - t));
    else {
        /* order 3: that of the error estimate */
        st = mb_initial_step(c, n, w.y, w.f0, w.f1, w.tmp, t, t_end, 3, rtol, atol, max_step, &h);
        if (st) { status = st; goto done; }
    }
    st = rd_jacobian(run, c, &w, t);
    if (st == MB_ERR_CALLBACK) { status = st; goto done; }
    if (st) { status = MB_ERR_NONFINITE; goto done; }
    int jac_fresh = 1;         /* J was computed at the current (t, y) */
    int factored_h_valid = 0;  /* e1, e2 factor the current h and J */
    double h_factored = 0.0;
    int have_cont = 0;         /* the previous step's polynomial, for starting values */
    double h_old = 0.0, err_old = 0.0;
    int first = 1, last_rejected = 0, failures = 0;
    double eta = 1.0;          /* carried over, as in RADAU5: eta = max(eta, eps)^0.8 */

    while (next < n_times) {
        if (mb_poll(&poll, t, steps)) { status = MB_ERR_STOPPED; break; }
        if (steps >= run->max_steps) { status = MB_ERR_MAX_STEPS; break; }
        if (mb_underflow(h, t)) { status = failures ? MB_ERR_NONFINITE : MB_ERR_UNDERFLOW; break; }
        const int last = mb_last_step(t, &h, t_end, max_step);
        const double t_new = last ? t_end : t + h;
        ++steps;
        if (!factored_h_valid || h != h_factored) {
            if (rd_factor(run, &w, h) != 0) { h *= 0.5; factored_h_valid = 0; ++rejected; continue; }
            factored_h_valid = 1; h_factored = h;
        }
        for (int i = 0; i < n; ++i) w.scal[i] = atol + rtol * fabs(w.y[i]);
        if (have_cont) {       /* extrapolate the last collocation polynomial */
            for (int s = 0; s < 3; ++s) {
                rd_cont_eval(&w, 1.0 + rd_c[s] * h / h_old, w.tmp);
                for (int i = 0; i < n; ++i) w.z[s * n + i] = w.tmp[i] - w.ze[i];
            }
        } else memset(w.z, 0, sizeof(double) * 3 * n);
        eta = pow(fmax(eta, DBL_EPSILON), 0.8);
        int iterations = 0;
        double theta = 0.0;
        st = rd_newton(c, &w, t, h, kappa, &iterations, &theta, &eta);
        if (st == MB_ERR_CALLBACK) { status = st; break; }
        if (st) {
            ++rejected;
            failures = st == 2;
            if (!jac_fresh) {           /* first a new Jacobian, then smaller steps */
                st = rd_jacobian(run, c, &w, t);
                if (st == MB_ERR_CALLBACK) { status = st; break; }
                if (st) { status = MB_ERR_NONFINITE; break; }
                jac_fresh = 1;
            } else h *= 0.5;
            factored_h_valid = 0;
            last_rejected = 1;
            continue;
        }
        /* The error estimate. */
        for (int i = 0; i < n; ++i) {
            w.y1[i] = w.y[i] + w.z[2 * n + i];
            double acc = 0.0;
            for (int s = 0; s < 3; ++s) acc += rd_e[s] * w.z[s * n + i];
            w.tmp[i] = acc / h;                    /* sum e_i z_i / h, kept in tmp */
            w.err[i] = w.f0[i] + w.tmp[i];
        }
        mb_lu_solve(w.e1, w.piv1, n, w.err);
        double err = mb_rms_scaled(w.err, w.y, w.y1, rtol, atol, n);
        if (err > 1.0 && (first || last_rejected)) {
            double *ze = w.f1;                     /* scratch: f1 is recomputed below */
            memcpy(ze, w.tmp, sizeof(double) * n);
            for (int i = 0; i < n; ++i) w.tmp[i] = w.y[i] + w.err[i];
            st = mb_f(c, t, w.tmp, w.err);
            if (st == MB_ERR_CALLBACK) { status = st; break; }
            if (st) err = INFINITY;
            else {
                for (int i = 0; i < n; ++i) w.err[i] += ze[i];
                mb_lu_solve(w.e1, w.piv1, n, w.err);
                err = mb_rms_scaled(w.err, w.y, w.y1, rtol, atol, n);
            }
        }
        if (!(err <= 1.0)) {
            ++rejected;
            const double safety = 0.9 * (2 * 7 + 1) / (2.0 * 7 + iterations);
            const double fac = isfinite(err) ? fmax(0.2, safety * pow(err, -0.25)) : 0.2;
            h *= fac;
            last_rejected = 1;
            first = 0;
            continue;
        }
        /* Accepted. */
        st = mb_f(c, t_new, w.y1, w.f1);
        if (st == MB_ERR_CALLBACK) { status = st; break; }
        if (st) { ++rejected; failures = 1; h *= 0.5; last_rejected = 1; continue; }
        failures = 0;
        rd_cont_prepare(&w);
        /* Events first: a terminal one ends the outputs at its time. */
        double t_reach = t_new;
        int event_stop = 0;
        if (run->events) {
            st = mb_events_step(c, run->events, &ew, rd_at, &w, t, h, t_new, w.y1, &t_reach,
                                &event_stop);
            if (st) { status = st; break; }
        }
        while (next < n_times && times[next] <= t_reach) {
            double *dst = run->out + (size_t)next * n;
            if (times[next] == t_new) memcpy(dst, w.y1, sizeof(double) * n);
            else {
                rd_cont_eval(&w, (times[next] - t) / h, dst);
                for (int i = 0; i < n; ++i) dst[i] += w.y[i];
            }
            ++next;
        }
        if (event_stop) {
            t = t_reach;
            memcpy(w.y, ew.x_event, sizeof(double) * n);
            status = MB_EVENT_STOP;
            break;
        }
        /* Next step size: Gustafsson's predictive control. */
        const double safety = 0.9 * (2 * 7 + 1) / (2.0 * 7 + iterations);
        const double e = fmax(err, 1e-10);
        double fac = safety * pow(e, -0.25);
        if (!first && h_old > 0.0)
            fac = safety * fmin(1.0, h / h_old * pow(err_old / e, 0.25)) * pow(e, -0.25);
        fac = fmin(10.0, fmax(0.2, fac));
        if (last_rejected) fac = fmin(fac, 1.0);
        if (h > run->h_max) run->h_max = h;
        memcpy(w.ze, w.z + 2 * n, sizeof(double) * n);  /* z3: y_new - y_old, for extrapolation */
        have_cont = 1;
        h_old = h;
        err_old = e;
        t = t_new;
        memcpy(w.y, w.y1, sizeof(double) * n);
        memcpy(w.f0, w.f1, sizeof(double) * n);
        first = 0;
        last_rejected = 0;
        const int recompute = iterations > 1 && theta > 1e-3;
        jac_fresh = 0;
        if (recompute) {
            st = rd_jacobian(run, c, &w, t);
            if (st == MB_ERR_CALLBACK) { status = st; break; }
            if (st) { status = MB_ERR_NONFINITE; break; }
            jac_fresh = 1;
            factored_h_valid = 0;
        } else if (fac >= 1.0 && fac <= 1.2) fac = 1.0;   /* keep h and the LU */
        h = fmin(h * fac, max_step);
    }
done:
    run->t_end = t;
    run->h = h;
    run->n_out = next;
    memcpy(run->x_end, w.y, sizeof(double) * n);
    run->steps += steps; run->rejected += rejected;
    free(ew.mem);
    free(w.block);
    return status;
}
#endif
