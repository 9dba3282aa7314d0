/* multibody: a sweep's runs MB_L at a time (SIMD across runs), for mb_integrate_batch.
 *
 *   static int MB_LANE(mb_lanes_batch)(...);   the arguments of mb_integrate_batch
 *
 * With MB_EVAL_V (the model's mb_eval rewritten over vectors of MB_L
 * doubles by codegen/lanes.py) and DOP853, mb_integrate_batch steps its
 * runs MB_L at a time: every vector holds one number of each of MB_L runs
 * (lane l: the run lane l holds), each run with its own step size, its own
 * accepted and rejected steps and its own outputs.  The right-hand sides of
 * the lanes are evaluated together (the model, the factorization of M and
 * the solve in vector arithmetic; the C library's functions lane by lane),
 * and so are the stage sums (tableaux.py's expressions over vectors,
 * MB_LANE(dp8_row_v) etc., put in front of this text by c_runtime.py); the
 * decisions (accept, reject, the next step, outputs, the stiffness test,
 * failures) are made lane by lane by the very code of dopri_run.  The
 * operations of a lane are those of the scalar loop, in the same order (no
 * reassociation, no contraction: the vectors are the same IEEE operations),
 * so every run is, bit for bit, the run mb_integrate makes; a lane whose M
 * is not positive definite has its derivative made by the scalar
 * mb_rhs_impl (LU), as that run would.
 *
 * A lane whose run ends takes the next run of the block (its first
 * evaluations made while the other lanes wait), so runs of unequal lengths
 * keep every lane busy until the block's last runs.  Work arrays are
 * allocated once per call, for all its runs.
 *
 * This text is compiled after driver.c and batch.c's scalar loop
 * (c_runtime.py), on x86-64 GCC with MB_LANE(name) = name_avx2 under
 * target("avx2") (AVX2 without FMA: the same operations, four lanes per
 * instruction; mb_integrate_batch calls it where the CPU has AVX2, and runs
 * one run at a time elsewhere), else as name_generic (the compiler's own
 * vectors).  Needs MB_EVAL_V: codegen/lanes.py's MB_LANE(mb_eval_v).
 */


typedef struct {
    mb_vd p[MB_NP > 0 ? MB_NP : 1], k[MB_NKA];
    double ps[MB_L][MB_NP > 0 ? MB_NP : 1], ks[MB_L][MB_NKA];
    const double *r;
} MB_LANE(mb_lanes_model);

static inline mb_vd MB_LANE(mb_dot_v)(const mb_vd *a, const mb_vd *b, int n)
{
    mb_vd s0 = {0}, s1 = {0}, s2 = {0}, s3 = {0};
    int k = 0;
    for (; k + 4 <= n; k += 4) {
        s0 += a[k] * b[k]; s1 += a[k + 1] * b[k + 1];
        s2 += a[k + 2] * b[k + 2]; s3 += a[k + 3] * b[k + 3];
    }
    for (; k < n; ++k) s0 += a[k] * b[k];
    return (s0 + s1) + (s2 + s3);
}

/* dx/dt of every lane (mb_rhs_w's arithmetic, lane by lane).  Returns the
 * lanes among `want` whose derivative is not finite (or M singular). */
static unsigned MB_LANE(mb_rhs_v)(const MB_LANE(mb_lanes_model) *g, mb_vd t, const mb_vd *x,
                                  mb_vd *xdot, unsigned want)
{
    mb_vd w[MB_NMA];
    unsigned redo = 0, bad = 0;
#if MB_IDENTITY
    MB_LANE(mb_eval_v)(t, x, g->p, g->k, g->r, xdot, NULL, w);
#else
    mb_vd m[MB_NMA * MB_NMA], a[MB_NMA * MB_NMA], inv_d[MB_NMA];
    MB_LANE(mb_eval_v)(t, x, g->p, g->k, g->r, xdot, m, w);
    const int nm = MB_NM;
    mb_vd row[MB_NMA];
    for (int i = 0; i < nm; ++i) {          /* mb_ldlt */
        mb_vd *li = a + i * nm;
        for (int j = 0; j < i; ++j) {
            row[j] = m[i * nm + j] - MB_LANE(mb_dot_v)(row, a + j * nm, j);
            li[j] = row[j] * inv_d[j];
        }
        const mb_vd d = m[i * nm + i] - MB_LANE(mb_dot_v)(row, li, i);
        for (int l = 0; l < MB_L; ++l)
            if (!(d[l] > 0.0) || !isfinite(d[l])) redo |= 1u << l;
        inv_d[i] = 1.0 / d;
    }
    for (int i = 0; i < nm; ++i) w[i] -= MB_LANE(mb_dot_v)(a + i * nm, w, i);   /* mb_solve */
    for (int i = 0; i < nm; ++i) w[i] *= inv_d[i];
    for (int i = nm - 1; i >= 0; --i) {
        mb_vd s = w[i];
        for (int k = i + 1; k < nm; ++k) s -= a[k * nm + i] * w[k];
        w[i] = s;
    }
#endif
    for (int i = 0; i < MB_NU; ++i) xdot[MB_NQ + i] = w[i];
    for (int l = 0; l < MB_L; ++l) {
        if (!(want >> l & 1u)) continue;
        if (redo >> l & 1u) {               /* not positive definite: the scalar path */
            double xs[MB_NXA], xd[MB_NXA];
            for (int i = 0; i < MB_NX; ++i) xs[i] = x[i][l];
            if (mb_rhs_impl(t[l], xs, g->ps[l], g->ks[l], g->r, xd) != 0) {
                bad |= 1u << l;
                continue;
            }
            for (int i = 0; i < MB_NX; ++i) xdot[i][l] = xd[i];
        }
        for (int i = 0; i < MB_NX; ++i)
            if (!isfinite(xdot[i][l])) { bad |= 1u << l; break; }
    }
    return bad;
}

static inline double MB_LANE(mb_lane_rms)(const mb_vd *v, const mb_vd *y0, const mb_vd *y1, int l,
                                 double rtol, double atol)
{
    const int n = MB_NX;
    double s = 0.0;
    for (int i = 0; i < n; ++i) {
        const double sc = atol + rtol * fmax(fabs(y0[i][l]), fabs(y1[i][l]));
        const double e = v[i][l] / sc;
        s += e * e;
    }
    return sqrt(s / (n > 0 ? n : 1));
}

/* dp8_dense_eval of lane l. */
static inline void MB_LANE(mb_lane_dense)(const mb_vd *F, const mb_vd *y, int l, double th,
                                          double *out)
{
    const int n = MB_NX;
    const double th1 = 1.0 - th;
    for (int i = 0; i < n; ++i) {
        double v = F[6 * n + i][l];
        v = F[5 * n + i][l] + th * v;
        v = F[4 * n + i][l] + th1 * v;
        v = F[3 * n + i][l] + th * v;
        v = F[2 * n + i][l] + th1 * v;
        v = F[1 * n + i][l] + th * v;
        v = F[0 * n + i][l] + th1 * v;
        out[i] = y[i][l] + th * v;
    }
}

typedef struct {
    mb_vd *y, *y1, *ytmp, *ysti, *err, *k, *F;   /* k: 17 rows of MB_NX, F: 7 */
} MB_LANE(mb_lanes_work);

/* One lane's run: its constants (and their subexpressions) and initial state. */
static void MB_LANE(mb_lane_load)(MB_LANE(mb_lanes_model) *g, mb_vd *y, int l, const double *x0,
                                  const double *p)
{
    memcpy(g->ps[l], p, sizeof(double) * MB_NP);
    mb_constants(g->ps[l], g->ks[l]);
    for (int j = 0; j < MB_NP; ++j) g->p[j][l] = g->ps[l][j];
    for (int j = 0; j < MB_NKA; ++j) g->k[j][l] = g->ks[l][j];
    for (int i = 0; i < MB_NX; ++i) y[i][l] = x0[i];
}

/* The runs 0 .. n_runs - 1 (n_runs >= 1), MB_L at a time: a lane whose run
 * ends takes the next one.  The arguments are mb_integrate_batch's.
 * dopri_run's loop, lane by lane. */
static void MB_LANE(mb_lanes_runs)(const mb_run *settings, MB_LANE(mb_lanes_model) *g,
                                   MB_LANE(mb_lanes_work) *w, int n_runs, const double *x0s,
                                   const double *ps, int final_only, double *out,
                                   double *scratch, int *status, double *t_end_out,
                                   double *h_out, long *counts, int *n_out, double *x_ends)
{
    const int n = MB_NX, np = MB_NP > 0 ? MB_NP : 1;
    const int all_times = settings->n_times;
    const double ends[2] = {settings->times[0], settings->times[all_times - 1]};
    const double *times = final_only ? ends : settings->times;
    const int n_times = final_only ? 2 : all_times;
    const double rtol = settings->rtol, atol = settings->atol, max_step = settings->max_step;
    const double alpha = 1.0 / 8.0, fac_min = 0.333, fac_max = 6.0, safe = 0.9;
    const double t_end = times[n_times - 1];
    mb_vd *y = w->y, *y1 = w->y1, *ytmp = w->ytmp, *ysti = w->ysti, *k = w->k, *F = w->F;
    double *lane_out[MB_L];
    double t[MB_L], h[MB_L], err[MB_L], t_new[MB_L];
    long steps[MB_L], rejected[MB_L], nfev[MB_L];
    int next[MB_L], last[MB_L], n_stiff[MB_L], n_nonstiff[MB_L], stiff[MB_L];
    int last_rejected[MB_L], last_nonfinite[MB_L], run_of[MB_L];
    unsigned active = 0;
    int next_run = 0;
    g->r = settings->r;
    for (int i = 0; i < n_runs; ++i) status[i] = -1;
    /* A lane without a run holds run 0 (finite numbers for its idle evaluations). */
    for (int l = 0; l < MB_L; ++l) {
        MB_LANE(mb_lane_load)(g, y, l, x0s, ps);
        for (int i = 0; i < n; ++i) k[i][l] = 0.0;
        t[l] = times[0]; h[l] = 0.0; err[l] = 0.0; steps[l] = rejected[l] = nfev[l] = 0;
        next[l] = 1; run_of[l] = -1;
    }
    mb_vd tv;
#define MB_FINISH(l, code) do { \
        const int lane_ = (l), i_ = run_of[lane_]; \
        active &= ~(1u << lane_); \
        run_of[lane_] = -1; \
        status[i_] = (code); t_end_out[i_] = t[lane_]; h_out[i_] = h[lane_]; \
        counts[4 * i_] = steps[lane_]; counts[4 * i_ + 1] = rejected[lane_]; \
        counts[4 * i_ + 2] = nfev[lane_]; counts[4 * i_ + 3] = stiff[lane_]; \
        for (int c_ = 0; c_ < n; ++c_) x_ends[(size_t)i_ * n + c_] = y[c_][lane_]; \
        if (final_only) { \
            memcpy(out + (size_t)i_ * n, lane_out[lane_] + (size_t)(next[lane_] - 1) * n, \
                   sizeof(double) * n); \
            n_out[i_] = next[lane_] == n_times ? 1 : 0; \
        } else n_out[i_] = next[lane_]; \
    } while (0)
    mb_poll_state poll;
    mb_poll_init(&poll, settings->control);
    mb_vd hv, tnv, u[MB_NXA], du[MB_NXA];
    for (;;) {
        for (int l = 0; l < MB_L; ++l)
            if ((active >> l & 1u) && !(next[l] < n_times)) MB_FINISH(l, MB_OK);
        /* Free lanes take the next runs: f at the start and the first step (mb_initial_step). */
        unsigned fresh = 0;
        const int stopping = settings->control && settings->control->stop;
        for (int l = 0; l < MB_L && next_run < n_runs && !stopping; ++l) {
            if (active >> l & 1u) continue;
            const int run = next_run++;
            MB_LANE(mb_lane_load)(g, y, l, x0s + (size_t)run * n, ps + (size_t)run * np);
            lane_out[l] = final_only ? scratch + (size_t)l * n_times * n
                                     : out + (size_t)run * all_times * n;
            memcpy(lane_out[l], x0s + (size_t)run * n, sizeof(double) * n);
            t[l] = times[0]; h[l] = 0.0; err[l] = 0.0;
            steps[l] = rejected[l] = 0; nfev[l] = 1;
            next[l] = 1; n_stiff[l] = n_nonstiff[l] = stiff[l] = 0;
            last_rejected[l] = last_nonfinite[l] = 0;
            run_of[l] = run;
            fresh |= 1u << l;
            active |= 1u << l;
        }
        if (fresh) {
            mb_vd *f0 = k + 16 * n;             /* the other lanes keep their k row 0 */
            for (int l = 0; l < MB_L; ++l) tv[l] = t[l];
            unsigned bad = MB_LANE(mb_rhs_v)(g, tv, y, f0, fresh);
            for (int l = 0; l < MB_L; ++l)
                if (fresh >> l & 1u)
                    for (int i = 0; i < n; ++i) k[i][l] = f0[i][l];
            for (int l = 0; l < MB_L; ++l)
                if (bad >> l & 1u) MB_FINISH(l, MB_ERR_NONFINITE);
            fresh &= ~bad;
            if (settings->h0 > 0) {
                for (int l = 0; l < MB_L; ++l)
                    if (fresh >> l & 1u) h[l] = fmin(settings->h0, fmin(max_step, t_end - t[l]));
            } else if (fresh) {
                double d1[MB_L], h0[MB_L];
                mb_vd h0v = {0};
                for (int l = 0; l < MB_L; ++l) {
                    if (!(fresh >> l & 1u)) continue;
                    double d0 = 0.0, d1l = 0.0;
                    for (int i = 0; i < n; ++i) {
                        const double sc = atol + rtol * fabs(y[i][l]);
                        d0 += (y[i][l] / sc) * (y[i][l] / sc);
                        d1l += (k[i][l] / sc) * (k[i][l] / sc);
                    }
                    d0 = sqrt(d0 / n); d1l = sqrt(d1l / n);
                    double h0l = (d0 < 1e-5 || d1l < 1e-5) ? 1e-6 : 0.01 * d0 / d1l;
                    h0[l] = h0v[l] = fmin(h0l, fmin(max_step, t_end - t[l]));
                    d1[l] = d1l;
                }
                for (int i = 0; i < n; ++i) ytmp[i] = y[i] + h0v * k[i];
                bad = MB_LANE(mb_rhs_v)(g, tv + h0v, ytmp, k + n, fresh);
                for (int l = 0; l < MB_L; ++l) {
                    if (!(fresh >> l & 1u)) continue;
                    ++nfev[l];
                    double d2;
                    if (!(bad >> l & 1u)) {
                        d2 = 0.0;
                        for (int i = 0; i < n; ++i) {
                            const double sc = atol + rtol * fabs(y[i][l]);
                            const double e = (k[n + i][l] - k[i][l]) / sc;
                            d2 += e * e;
                        }
                        d2 = sqrt(d2 / n) / h0[l];
                    } else d2 = 1e300;
                    const double dmax = fmax(d1[l], d2);
                    const double h1 = dmax <= 1e-15 ? fmax(1e-6, h0[l] * 1e-3)
                                                    : pow(0.01 / dmax, 1.0 / (8 + 1));
                    double hl = fmin(100.0 * h0[l], h1);
                    h[l] = fmin(hl, fmin(max_step, t_end - t[l]));
                }
            }
            continue;                           /* a fresh run may end at once (one output) */
        }
        if (!active) break;
        {
            int l0 = 0;
            while (!(active >> l0 & 1u)) ++l0;
            if (mb_poll(&poll, t[l0], steps[l0])) {
                for (int l = 0; l < MB_L; ++l)
                    if (active >> l & 1u) MB_FINISH(l, MB_ERR_STOPPED);
                break;
            }
        }
        for (int l = 0; l < MB_L; ++l) {
            if (!(active >> l & 1u)) continue;
            if (steps[l] >= settings->max_steps) { MB_FINISH(l, MB_ERR_MAX_STEPS); continue; }
            if (mb_underflow(h[l], t[l])) {
                MB_FINISH(l, last_nonfinite[l] ? MB_ERR_NONFINITE : MB_ERR_UNDERFLOW);
                continue;
            }
            last[l] = mb_last_step(t[l], &h[l], t_end, max_step);
        }
        if (!active) break;
        for (int l = 0; l < MB_L; ++l) { tv[l] = t[l]; hv[l] = h[l]; }
        unsigned failed = 0;                    /* a stage not finite: err = inf */
        for (int s = 1; s < 12; ++s) {
            MB_LANE(dp8_row_v)(s, k, ytmp);
            for (int i = 0; i < n; ++i) ytmp[i] = y[i] + hv * ytmp[i];
            const unsigned live = active & ~failed;
            if (!live) break;
            failed |= MB_LANE(mb_rhs_v)(g, tv + dp8_c[s] * hv, ytmp, k + s * n, live);
            for (int l = 0; l < MB_L; ++l) nfev[l] += live >> l & 1u;
        }
        for (int i = 0; i < n; ++i) ysti[i] = ytmp[i];
        mb_vd *a3 = w->err, *a5 = k + 16 * n;
        MB_LANE(dp8_sum_b_v)(k, y1);
        MB_LANE(dp8_sum_e3_v)(k, a3);
        MB_LANE(dp8_sum_e5_v)(k, a5);
        for (int i = 0; i < n; ++i) y1[i] = y[i] + hv * y1[i];
        unsigned accept = 0;
        for (int l = 0; l < MB_L; ++l) {
            if (!(active >> l & 1u)) continue;
            ++steps[l];
            t_new[l] = last[l] ? t_end : t[l] + h[l];
            if (failed >> l & 1u) { err[l] = INFINITY; continue; }
            double e5 = 0.0, e3 = 0.0;
            for (int i = 0; i < n; ++i) {
                const double sc = atol + rtol * fmax(fabs(y[i][l]), fabs(y1[i][l]));
                e3 += (a3[i][l] / sc) * (a3[i][l] / sc);
                e5 += (a5[i][l] / sc) * (a5[i][l] / sc);
            }
            double e = INFINITY;
            if (isfinite(e3) && isfinite(e5)) {
                int finite = 1;
                for (int i = 0; i < n; ++i)
                    if (!isfinite(y1[i][l])) { finite = 0; break; }
                if (finite) {
                    double den = e5 + 0.01 * e3;
                    if (den <= 0.0) den = 1.0;
                    e = fabs(h[l]) * e5 / sqrt(den * n);
                }
            }
            err[l] = e;
            if (e <= 1.0) accept |= 1u << l;
        }
        unsigned nonfinite = 0;                 /* dopri_run's reject_nonfinite */
        if (accept) {
            for (int l = 0; l < MB_L; ++l) tnv[l] = t_new[l];
            unsigned got = MB_LANE(mb_rhs_v)(g, tnv, y1, k + 12 * n, accept);
            for (int l = 0; l < MB_L; ++l) nfev[l] += accept >> l & 1u;
            nonfinite |= got; accept &= ~got;
            for (int s = 13; s < 16 && accept; ++s) {   /* dp8_dense_prepare */
                MB_LANE(dp8_row_v)(s, k, ytmp);
                for (int i = 0; i < n; ++i) ytmp[i] = y[i] + hv * ytmp[i];
                got = MB_LANE(mb_rhs_v)(g, tv + dp8_c[s] * hv, ytmp, k + s * n, accept);
                for (int l = 0; l < MB_L; ++l) nfev[l] += accept >> l & 1u;
                nonfinite |= got; accept &= ~got;
            }
        }
        if (accept) {
            for (int r = 0; r < 4; ++r) MB_LANE(dp8_sum_d_v)(r, k, F + (3 + r) * n);
            for (int i = 0; i < n; ++i) {
                const mb_vd dy = y1[i] - y[i];
                F[i] = dy;
                F[n + i] = hv * k[i] - dy;
                F[2 * n + i] = 2.0 * dy - hv * (k[12 * n + i] + k[i]);
                for (int r = 3; r < 7; ++r) F[r * n + i] *= hv;
            }
            const double th = 0.8, th1 = 1.0 - 0.8;     /* dp8_dense_defect */
            for (int i = 0; i < n; ++i) {
                mb_vd v = F[6 * n + i], dv = {0};
                dv = v + th * dv;   v = F[5 * n + i] + th * v;
                dv = -v + th1 * dv; v = F[4 * n + i] + th1 * v;
                dv = v + th * dv;   v = F[3 * n + i] + th * v;
                dv = -v + th1 * dv; v = F[2 * n + i] + th1 * v;
                dv = v + th * dv;   v = F[1 * n + i] + th * v;
                dv = -v + th1 * dv; v = F[0 * n + i] + th1 * v;
                u[i] = y[i] + th * v;
                du[i] = (v + th * dv) / hv;
            }
            mb_vd *fu = k + 16 * n;
            const unsigned got = MB_LANE(mb_rhs_v)(g, tv + th * hv, u, fu, accept);
            for (int l = 0; l < MB_L; ++l) nfev[l] += accept >> l & 1u;
            nonfinite |= got; accept &= ~got;
            for (int i = 0; i < n; ++i) du[i] = (hv / 3.0) * (du[i] - fu[i]);
            for (int l = 0; l < MB_L; ++l) {
                if (!(accept >> l & 1u)) continue;
                const double defect = MB_LANE(mb_lane_rms)(du, y, y1, l, rtol, atol);
                if (!isfinite(defect)) { nonfinite |= 1u << l; accept &= ~(1u << l); continue; }
                err[l] = fmax(err[l], defect);
            }
        }
        for (int l = 0; l < MB_L; ++l) {
            if (!(active >> l & 1u)) continue;
            if (nonfinite >> l & 1u) {
                ++rejected[l];
                last_nonfinite[l] = 1;
                last_rejected[l] = 1;
                h[l] *= fac_min;
                continue;
            }
            if (!(err[l] <= 1.0)) {
                ++rejected[l];
                last_nonfinite[l] = !isfinite(err[l]);
                const double fac = isfinite(err[l]) ? fmax(fac_min, safe * pow(err[l], -alpha))
                                                    : fac_min;
                h[l] *= fmin(fac, 1.0);
                last_rejected[l] = 1;
                continue;
            }
            /* accepted (and so its dense output is ready) */
            while (next[l] < n_times && times[next[l]] <= t_new[l]) {
                double *dst = lane_out[l] + (size_t)next[l] * n;
                if (times[next[l]] == t_new[l])
                    for (int i = 0; i < n; ++i) dst[i] = y1[i][l];
                else MB_LANE(mb_lane_dense)(F, y, l, (times[next[l]] - t[l]) / h[l], dst);
                ++next[l];
            }
            if (settings->stiffness) {
                double num = 0.0, den = 0.0;
                for (int i = 0; i < n; ++i) {
                    const double df = k[12 * n + i][l] - k[11 * n + i][l];
                    const double dy = y1[i][l] - ysti[i][l];
                    num += df * df;
                    den += dy * dy;
                }
                if (den > 0.0) {
                    const double hrho = h[l] * sqrt(num / den);
                    if (hrho > MB_STIFF_EDGE_DOP853) {
                        n_nonstiff[l] = 0;
                        if (++n_stiff[l] == 15 && !stiff[l]) stiff[l] = 1;
                    } else if (++n_nonstiff[l] == 6) n_stiff[l] = 0;
                }
            }
            for (int i = 0; i < n; ++i) { y[i][l] = y1[i][l]; k[i][l] = k[12 * n + i][l]; }
            t[l] = t_new[l];
            /* DOP853 has no PI term: dopri_run's pow(err_old, 0) is 1 */
            double fac = safe * pow(err[l], -alpha);
            if (!(err[l] > 0.0)) fac = fac_max;
            fac = fmin(fac_max, fmax(fac_min, fac));
            if (last_rejected[l]) fac = fmin(fac, 1.0);
            h[l] = fmin(h[l] * fac, max_step);
            last_rejected[l] = 0;
            last_nonfinite[l] = 0;
            if (stiff[l] && settings->stiffness == 1 && next[l] < n_times)
                MB_FINISH(l, MB_STIFF);
        }
    }
#undef MB_FINISH
}

/* mb_integrate_batch's runs, MB_L at a time; 0, or MB_ERR_MEMORY. */
static int MB_LANE(mb_lanes_batch)(const mb_run *settings, int n_runs, const double *x0s,
                          const double *ps, int final_only, double *out, int *status,
                          double *t_end, double *h, long *counts, int *n_out, double *x_ends)
{
    const int n = MB_NX;
    const int n_times = final_only ? 2 : settings->n_times;
    const size_t vectors = (size_t)n * (5 + 17 + 7);
    const size_t scratch_doubles = (size_t)MB_L * n_times * n;   /* final_only's outputs */
    char *mem = malloc(sizeof(MB_LANE(mb_lanes_model)) + sizeof(mb_vd) * vectors
                       + sizeof(double) * scratch_doubles + 128);
    if (!mem) return MB_ERR_MEMORY;
    /* Aligned for the vectors (malloc promises 16 bytes only). */
    char *base = (char *)(((size_t)mem + 63) & ~(size_t)63);
    MB_LANE(mb_lanes_model) *g = (MB_LANE(mb_lanes_model) *)base;
    mb_vd *v = (mb_vd *)(base + ((sizeof(MB_LANE(mb_lanes_model)) + 63) & ~(size_t)63));
    double *scratch = (double *)(v + vectors);
    MB_LANE(mb_lanes_work) w = {v, v + n, v + 2 * n, v + 3 * n, v + 4 * n, v + 5 * n, v + 22 * n};
    for (size_t i = 0; i < vectors; ++i) v[i] = (mb_vd){0};
    MB_LANE(mb_lanes_runs)(settings, g, &w, n_runs, x0s, ps, final_only, out, scratch, status,
                           t_end, h, counts, n_out, x_ends);
    free(mem);
    return 0;
}
