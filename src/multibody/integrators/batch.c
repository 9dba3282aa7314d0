/* multibody: a block of runs of one model, each with its own initial state and constants.
 *
 * Compiled in the same translation unit after dopri.c: every run is one
 * mb_integrate() call, so a run of a sweep is exactly the run integrate()
 * makes with the same numbers.  Nothing here is shared between calls (the
 * work vectors are allocated per run), so several threads may call
 * mb_integrate_batch at once on different blocks; ctypes releases the GIL
 * for the call.
 *
 * The specified inputs r are the same for every run and are not written
 * (there are no Python callbacks in a batch: those runs go through Python).
 * A non-zero *stop (set by another thread, e.g. on Ctrl-C) makes the
 * remaining runs of the block "not run" (status -1).
 */

int mb_integrate_batch(int method, int n_runs, int n_times, const double *times,
                       const double *x0s, const double *ps, const double *r,
                       double rtol, double atol, double max_step, long max_steps,
                       int final_only, double *out, int *status, double *t_stop,
                       long *stats, volatile const int *stop)
{
    const int n = MB_NX;
    double r_run[MB_NR > 0 ? MB_NR : 1];
    double ends[2];
    double *last = NULL;
    if (final_only) {
        /* Only the end is written: stepping does not depend on the output times,
         * so this is the last row of the full run. */
        ends[0] = times[0];
        ends[1] = times[n_times - 1];
        last = malloc(sizeof(double) * (size_t)(n > 0 ? n : 1) * 2);
        if (!last) return MB_ERR_MEMORY;
    }
    for (int i = 0; i < n_runs; ++i) {
        if (stop && *stop) { status[i] = -1; continue; }
        for (int j = 0; j < MB_NR; ++j) r_run[j] = r[j];
        const double *x0 = x0s + (size_t)i * n;
        const double *p = ps + (size_t)i * (MB_NP > 0 ? MB_NP : 1);
        if (final_only) {
            const int m = n_times > 1 ? 2 : 1;
            status[i] = mb_integrate(method, m, ends, x0, p, r_run, 0, rtol, atol, max_step,
                                     max_steps, last, t_stop + 2 * i, stats + 3 * i);
            memcpy(out + (size_t)i * n, last + (size_t)(m - 1) * n, sizeof(double) * n);
        } else {
            status[i] = mb_integrate(method, n_times, times, x0, p, r_run, 0, rtol, atol,
                                     max_step, max_steps, out + (size_t)i * n_times * n,
                                     t_stop + 2 * i, stats + 3 * i);
        }
    }
    free(last);
    return 0;
}
