/* multibody: dx/dt with its exact Jacobians d(dx/dt)/dx and d(dx/dt)/dr at one point.
 *
 * Compiled in one translation unit after the generated model code, solve.c
 * (mb_rhs_w, mb_solve) and the generated
 *
 *   static int mb_eval_jac_xr(double t, const double *x, const double *p,
 *                             const double *k, const double *r, const double *w,
 *                             double *dk, double *dg);
 *
 * which writes d kin/d[x, r] (MB_NQ rows) and d(f - M w)/d[x, r] at fixed w
 * (MB_NM rows), MB_NX + MB_NR columns each.  As for the stiff methods'
 * Jacobian (solve.c), M w = f differentiated gives M dw/dz = d(f - M w)/dz,
 * so every column is one solve with the factor of M already made.
 */
#include <stdlib.h>

/* 0, -1 if M is singular at the point, -2 if out of memory.  xdot (MB_NX),
 * jx (MB_NX x MB_NX) and jr (MB_NX x MB_NR) are row-major. */
int mb_linear_k(double t, const double *x, const double *p, const double *k, const double *r,
                double *xdot, double *jx, double *jr)
{
    const int nz = MB_NX + MB_NR;
    double w[MB_NMA], col[MB_NMA];
    mb_factor fac;
    if (mb_rhs_w(t, x, p, k, r, xdot, w, &fac) != 0) return -1;
    double *dk = malloc(sizeof(double) * ((size_t)(MB_NQ + MB_NM) * nz + 1));
    if (!dk) return -2;
    double *dg = dk + (size_t)MB_NQ * nz;
    if (mb_eval_jac_xr(t, x, p, k, r, w, dk, dg) != 0) { free(dk); return -2; }
    for (int i = 0; i < MB_NQ; ++i)
        for (int j = 0; j < nz; ++j) {
            if (j < MB_NX) jx[i * MB_NX + j] = dk[i * nz + j];
            else jr[i * MB_NR + (j - MB_NX)] = dk[i * nz + j];
        }
    for (int j = 0; j < nz; ++j) {
        for (int i = 0; i < MB_NM; ++i) col[i] = dg[i * nz + j];
        if (MB_NM > 0) mb_solve(&fac, col);
        for (int i = 0; i < MB_NU; ++i) {
            if (j < MB_NX) jx[(MB_NQ + i) * MB_NX + j] = col[i];
            else jr[(MB_NQ + i) * MB_NR + (j - MB_NX)] = col[i];
        }
    }
    free(dk);
    return 0;
}
