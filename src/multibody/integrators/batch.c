/* multibody: a block of runs of one model, each with its own initial state and constants.
 *
 *   int mb_integrate_batch(const mb_run *settings, int n_runs, const double *x0s,
 *                          const double *ps, int final_only, double *out, int *status,
 *                          double *t_end, double *h, long *counts, int *n_out,
 *                          double *x_ends);
 *   int mb_batch_lanes(void);
 *
 * Compiled after driver.c.  Every run is the mb_integrate() call with a copy
 * of *settings (method, tolerances, step limit, stiffness test, control:
 * what integrate() sets for a run), its own row of x0s (MB_NX) and ps
 * (MB_NP), and the inputs settings->r (the same for every run; a batch has
 * no Python callbacks).  With DOP853 and a model whose mb_eval has a vector
 * form (codegen/lanes.py: compiled in the sweeps' batch library only,
 * CEngine.batch_library; the model's own library runs one at a time), the runs are stepped MB_L at a time by lanes.c,
 * which makes, lane by lane, the very operations of mb_integrate (work
 * arrays allocated once per call); otherwise one mb_integrate() call per run.
 * Either way a run of a sweep is, bit for bit, the run integrate() makes with
 * the same numbers.  mb_batch_lanes() says which (MB_L, or 1).  Nothing is
 * shared between calls but settings->control, so several threads may run
 * blocks at once (ctypes releases the GIL for the call).
 *
 * Per run: status[i] (an MB_* code, or -1 if the run was not started because
 * control->stop was set), t_end[i], h[i] (the last step size), counts[4*i..]
 * = steps, rejected, evaluations, stiff, n_out[i] (outputs written), x_ends[i*MB_NX..]
 * (the state at t_end[i]: where a failed run stopped).  out is
 * n_runs x n_times x MB_NX, or with final_only n_runs x MB_NX (the state at
 * the last time: the run is made with the first and last times only, which
 * gives the same steps, since the outputs never steer the step size).
 */

/* The runs first .. first + count - 1, one at a time. */
static int mb_batch_scalar(const mb_run *settings, int first, int count, const double *x0s,
                           const double *ps, int final_only, double *out, int *status,
                           double *t_end, double *h, long *counts, int *n_out,
                           double *x_ends)
{
    const int n = MB_NX;
    const int n_times = settings->n_times;
    double r_run[MB_NR > 0 ? MB_NR : 1];
    double ends[2];
    double *x_end = malloc(sizeof(double) * (size_t)(n > 0 ? n : 1));
    double *last = final_only ? malloc(sizeof(double) * (size_t)(n > 0 ? n : 1) * 2) : NULL;
    if (!x_end || (final_only && !last)) { free(x_end); free(last); return MB_ERR_MEMORY; }
    if (final_only && n_times > 0) {
        ends[0] = settings->times[0];
        ends[1] = settings->times[n_times - 1];
    }
    for (int i = first; i < first + count; ++i) {
        status[i] = -1;
        if (settings->control && settings->control->stop) continue;
        mb_run run = *settings;
        for (int j = 0; j < MB_NR; ++j) r_run[j] = settings->r[j];
        run.r = r_run;
        run.inputs = 0;
        run.x0 = x0s + (size_t)i * n;
        run.p = ps + (size_t)i * (MB_NP > 0 ? MB_NP : 1);
        run.x_end = x_end;
        if (final_only) {
            run.n_times = n_times > 1 ? 2 : n_times;
            run.times = ends;
            run.out = last;
        } else {
            run.out = out + (size_t)i * n_times * n;
        }
        status[i] = mb_integrate(&run);
        if (final_only && run.n_out > 0)
            memcpy(out + (size_t)i * n, last + (size_t)(run.n_out - 1) * n, sizeof(double) * n);
        t_end[i] = run.t_end;
        memcpy(x_ends + (size_t)i * n, x_end, sizeof(double) * n);
        h[i] = run.h;
        counts[4 * i] = run.steps;
        counts[4 * i + 1] = run.rejected;
        counts[4 * i + 2] = run.nfev;
        counts[4 * i + 3] = run.stiff;
        n_out[i] = final_only ? (run.n_out == run.n_times ? 1 : 0) : run.n_out;
    }
    free(x_end);
    free(last);
    return 0;
}

/* lanes.c, put here by c_runtime.py where the model has its vector form:
 * MB_LANES, and mb_lanes_batch_avx2 (x86-64) or mb_lanes_batch_generic. */
/* @lanes.c@ */

/* Runs a DOP853 batch steps together here: MB_L, or 1 (no vector form, or no AVX2). */
int mb_batch_lanes(void)
{
#if defined(MB_LANES) && defined(MB_LANES_AVX2)
    return __builtin_cpu_supports("avx2") ? MB_L : 1;
#elif defined(MB_LANES)
    return MB_L;
#else
    return 1;
#endif
}

int mb_integrate_batch(const mb_run *settings, int n_runs, const double *x0s,
                       const double *ps, int final_only, double *out, int *status,
                       double *t_end, double *h, long *counts, int *n_out,
                       double *x_ends)
{
#ifdef MB_LANES
    /* DOP853 (the default method) MB_L runs at a time: see lanes.c. */
    if (settings->method == MB_DOP853 && !settings->events && !settings->inputs
            && settings->n_times >= 2 && MB_NX > 0 && n_runs > 1) {
#ifdef MB_LANES_AVX2
        if (__builtin_cpu_supports("avx2"))
            return mb_lanes_batch_avx2(settings, n_runs, x0s, ps, final_only, out, status,
                                       t_end, h, counts, n_out, x_ends);
#else
        return mb_lanes_batch_generic(settings, n_runs, x0s, ps, final_only, out, status,
                                      t_end, h, counts, n_out, x_ends);
#endif
    }
#endif
    return mb_batch_scalar(settings, 0, n_runs, x0s, ps, final_only, out, status, t_end, h,
                           counts, n_out, x_ends);
}
