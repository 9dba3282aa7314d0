/* multibody: mb_integrate, the one entry point of the compiled integrators.
 *
 *   int mb_integrate(mb_run *run);
 *
 * Integrates from run->times[0] with run->method (see loop.c for the
 * fields) and writes the states at every time into run->out.  Returns an
 * MB_* code; whatever happens, run->t_end, run->x_end, run->n_out and the
 * counters say how far it got, so a caller can report the failure or go on
 * from there (method 'auto' goes on with Radau from where the stiffness
 * test stopped DOP853).  Follows loop.c, dopri.c and radau.c.
 */

int mb_integrate(mb_run *run)
{
    const int n = MB_NX;
    const int method = run->method;
    run->steps = run->rejected = run->nfev = run->njev = run->nlu = 0;
    run->h = run->h_max = 0.0;
    run->stiff = 0;
    run->stiff_t = run->stiff_hrho = 0.0;
    run->n_out = 0;
    run->t_end = run->n_times > 0 ? run->times[0] : 0.0;
    if (method != MB_RK45 && method != MB_DOP853 && method != MB_RADAU)
        return MB_ERR_METHOD;  /* even for a trivial run */
    if (run->n_times <= 0) return MB_OK;
    memcpy(run->x_end, run->x0, sizeof(double) * n);
    memcpy(run->out, run->x0, sizeof(double) * n);
    run->n_out = 1;
    if (run->n_times == 1 || n == 0) {
        for (int j = 1; j < run->n_times; ++j)
            memcpy(run->out + (size_t)j * n, run->x0, sizeof(double) * n);
        run->n_out = run->n_times;
        run->t_end = run->times[run->n_times - 1];
        return MB_OK;
    }
    /* The MB_NK constant subexpressions, once per run (on the heap: tens of
     * thousands of them for big models). */
    double *k = malloc(sizeof(double) * MB_NKA);
    if (!k) return MB_ERR_MEMORY;
    mb_constants(run->p, k);
    mb_ctx c = {run->p, k, run->r, run->inputs, 0};
    const int status = method == MB_RADAU ? radau_run(run, &c) : dopri_run(run, &c);
    run->nfev = c.nfev;
    free(k);
    return status;
}
