/* multibody: the dense linear solve M w = f and the right-hand side around it.
 *
 * Compiled in one translation unit after the generated model code, which
 * defines MB_NX, MB_NQ, MB_NU, MB_NM, MB_NP, MB_NR, MB_NK, MB_SYMMETRIC and
 *
 *   static void mb_constants(const double *p, double *k);
 *   static void mb_eval(double t, const double *x, const double *p,
 *                       const double *k, const double *r,
 *                       double *kin, double *M, double *f);
 *
 * mb_constants computes the MB_NK subexpressions that depend on the
 * constants only (once per integration); mb_eval fills q' (kin), the mass
 * matrix M (row-major; only the lower triangle when MB_SYMMETRIC) and the
 * forcing f.  Kane's mass matrix of a holonomic
 * system is symmetric positive definite, so the square-root-free Cholesky
 * M = L D L^T (n^3/6 multiply-adds, no pivot search) is tried first; if a
 * pivot is not positive (indefinite matrices, e.g. Lagrange multipliers) we
 * fall back to LU with partial pivoting, which also handles non-symmetric M.
 * L D L^T rather than L L^T: no square roots, and the factor keeps 1/d, so
 * a solve has no division at all (for the seed's 3 x 3 M the chain of
 * dependent square roots and divisions of L L^T was half the right-hand side).
 *
 * MB_IDENTITY (M = 1: the articulated-body forming gives f = u' itself):
 * M is neither written nor factored, and solving is a copy.
 *
 * Stack use: each evaluation keeps M and its factor (2 MB_NM^2 doubles) on
 * the stack, the Jacobian also MB_NM x MB_NX derivatives: about 35 kB for a
 * 32-link pendulum, 1.6 MB at MB_NM = 300.  Kept there on purpose (no
 * malloc per evaluation, thread-safe); far larger models would need a
 * bigger thread stack or these moved to a per-run workspace.
 */
#include <math.h>
#include <string.h>

#define MB_NMA (MB_NM > 0 ? MB_NM : 1)
#define MB_NXA (MB_NX > 0 ? MB_NX : 1)
#define MB_NKA (MB_NK > 0 ? MB_NK : 1)

/* A factorization of M: L D L^T (L unit lower, row-major, below the diagonal
 * of a; inv_d = 1/D) or LU with pivots. */
typedef struct {
    double a[MB_IDENTITY ? 1 : MB_NMA * MB_NMA];
    double inv_d[MB_IDENTITY ? 1 : MB_NMA];
    int piv[MB_IDENTITY ? 1 : MB_NMA];
    int cholesky;
} mb_factor;

/* a . b over n entries, with four partial sums: without -ffast-math the
 * compiler keeps one chain of dependent additions, which for the 33 x 33
 * matrix of a 32-link pendulum made the factorization twice as slow. */
static inline double mb_dot(const double *a, const double *b, int n)
{
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    int k = 0;
    for (; k + 4 <= n; k += 4) {
        s0 += a[k] * b[k]; s1 += a[k + 1] * b[k + 1];
        s2 += a[k + 2] * b[k + 2]; s3 += a[k + 3] * b[k + 3];
    }
    for (; k < n; ++k) s0 += a[k] * b[k];
    return (s0 + s1) + (s2 + s3);
}

/* M = L D L^T, row by row: l gets L below its diagonal, inv_d the 1/D.
 * 0 on success, -1 if M is not (numerically) positive definite. */
static int mb_ldlt(const double *m, double *l, double *inv_d)
{
    const int n = MB_NM;
    double w[MB_NMA];   /* row i of L D (L times the pivots), as it is computed */
    for (int i = 0; i < n; ++i) {
        double *li = l + i * n;
        for (int j = 0; j < i; ++j) {
            w[j] = m[i * n + j] - mb_dot(w, l + j * n, j);
            li[j] = w[j] * inv_d[j];
        }
        const double d = m[i * n + i] - mb_dot(w, li, i);
        if (!(d > 0.0) || !isfinite(d)) return -1;
        inv_d[i] = 1.0 / d;
    }
    return 0;
}

/* LU with partial pivoting in place of the n x n a; 0 on success, -1 if singular.
   Also the Radau iteration matrix's (radau.c), of the state's size. */
static int mb_lu(double *a, int *piv, int n)
{
    for (int k = 0; k < n; ++k) {
        int p = k;
        double big = fabs(a[k * n + k]);
        for (int i = k + 1; i < n; ++i) {
            const double v = fabs(a[i * n + k]);
            if (v > big) { big = v; p = i; }
        }
        if (!(big > 0.0) || !isfinite(big)) return -1;
        piv[k] = p;
        if (p != k)
            for (int j = 0; j < n; ++j) {
                const double tmp = a[k * n + j]; a[k * n + j] = a[p * n + j]; a[p * n + j] = tmp;
            }
        const double inv = 1.0 / a[k * n + k];
        for (int i = k + 1; i < n; ++i) {
            const double lik = a[i * n + k] * inv;
            a[i * n + k] = lik;
            if (lik != 0.0)
                for (int j = k + 1; j < n; ++j) a[i * n + j] -= lik * a[k * n + j];
        }
    }
    return 0;
}

/* Solve with an LU factor of mb_lu: b is overwritten with the solution. */
static void mb_lu_solve(const double *a, const int *piv, int n, double *b)
{
    for (int k = 0; k < n; ++k)
        if (piv[k] != k) { const double tmp = b[k]; b[k] = b[piv[k]]; b[piv[k]] = tmp; }
    for (int i = 0; i < n; ++i) {
        double s = b[i];
        for (int k = 0; k < i; ++k) s -= a[i * n + k] * b[k];
        b[i] = s;
    }
    for (int i = n - 1; i >= 0; --i) {
        double s = b[i];
        for (int k = i + 1; k < n; ++k) s -= a[i * n + k] * b[k];
        b[i] = s / a[i * n + i];
    }
}

/* Factor M (which mb_eval filled; only its lower triangle if symmetric). */
static int mb_factorize(double *m, mb_factor *fac)
{
#if MB_SYMMETRIC
    if (mb_ldlt(m, fac->a, fac->inv_d) == 0) { fac->cholesky = 1; return 0; }
    /* Not positive definite: mirror the lower triangle for LU. */
    for (int i = 0; i < MB_NM; ++i)
        for (int j = i + 1; j < MB_NM; ++j) m[i * MB_NM + j] = m[j * MB_NM + i];
#endif
    fac->cholesky = 0;
    memcpy(fac->a, m, sizeof(double) * MB_NM * MB_NM);
    return mb_lu(fac->a, fac->piv, MB_NM);
}

/* Solve with a factor: b is overwritten with the solution. */
static void mb_solve(const mb_factor *fac, double *b)
{
#if MB_IDENTITY
    (void)fac; (void)b;
    return;
#else
    const int n = MB_NM;
    const double *a = fac->a;
    if (fac->cholesky) {
        for (int i = 0; i < n; ++i)              /* L y = b */
            b[i] -= mb_dot(a + i * n, b, i);
        for (int i = 0; i < n; ++i) b[i] *= fac->inv_d[i];   /* D z = y */
        for (int i = n - 1; i >= 0; --i) {       /* L^T w = z */
            double s = b[i];
            for (int k = i + 1; k < n; ++k) s -= a[k * n + i] * b[k];
            b[i] = s;
        }
        return;
    }
    mb_lu_solve(a, fac->piv, n, b);
#endif
}

/* dx/dt; w (length MB_NM) receives [u', lambda].  0, or -1 if M is singular. */
static int mb_rhs_w(double t, const double *x, const double *p, const double *k,
                    const double *r, double *xdot, double *w, mb_factor *fac)
{
#if MB_IDENTITY
    (void)fac;
    mb_eval(t, x, p, k, r, xdot, NULL, w);
#else
    double m[MB_NMA * MB_NMA];
    mb_eval(t, x, p, k, r, xdot, m, w);
    if (MB_NM > 0) {
        if (mb_factorize(m, fac) != 0) return -1;
        mb_solve(fac, w);
    }
#endif
    for (int i = 0; i < MB_NU; ++i) xdot[MB_NQ + i] = w[i];
    return 0;
}

static int mb_rhs_impl(double t, const double *x, const double *p, const double *k,
                       const double *r, double *xdot)
{
    double w[MB_NMA];
    mb_factor fac;
    return mb_rhs_w(t, x, p, k, r, xdot, w, &fac);
}

/* Sizes, so the loader can check the library matches the model. */
void mb_dims(int *dims)
{
    dims[0] = MB_NX; dims[1] = MB_NQ; dims[2] = MB_NU;
    dims[3] = MB_NM; dims[4] = MB_NP; dims[5] = MB_NR;
}

/* The constants' subexpressions, so callers that evaluate many times with
 * the same p (SciPy's loops, repeated rhs calls) compute them once. */
int mb_nk(void) { return MB_NK; }

void mb_constants_of(const double *p, double *k) { mb_constants(p, k); }

int mb_rhs_k(double t, const double *x, const double *p, const double *k, const double *r,
             double *xdot)
{
    return mb_rhs_impl(t, x, p, k, r, xdot);
}

/* For repeated calls from Python (a PyDy-style rhs driven by odeint): every
 * buffer in one struct, so a call passes two arguments through ctypes, and
 * the constants' subexpressions k computed again only when p differs from
 * the p they were computed for (p_seen).  A singular M gives NaN for u'. */
typedef struct {
    const double *x, *p, *r;
    double *p_seen, *k, *xdot;
    int fresh;
} mb_call;

int mb_rhs_call(double t, mb_call *c)
{
    if (!c->fresh || memcmp(c->p, c->p_seen, sizeof(double) * MB_NP) != 0) {
        mb_constants(c->p, c->k);
        memcpy(c->p_seen, c->p, sizeof(double) * MB_NP);
        c->fresh = 1;
    }
    int status = mb_rhs_impl(t, c->x, c->p, c->k, c->r, c->xdot);
    if (status != 0)
        for (int i = MB_NQ; i < MB_NX; ++i) c->xdot[i] = NAN;
    return status;
}


#ifdef MB_WITH_JACOBIAN
/* d(dx/dt)/dx, row-major MB_NX x MB_NX.
 *
 * With w = [u', lambda] solving M(x) w = f(x), differentiating gives
 * M dw/dx = d(f - M w)/dx |_(w fixed), so the generated mb_eval_jac only
 * differentiates g(x, w) = f(x) - M(x) w with w as constants (no symbolic
 * inverse) and the n_x right-hand sides reuse the factor of M.
 */
static int mb_jac_impl(double t, const double *x, const double *p, const double *k,
                       const double *r, double *jac);

int mb_jac_k(double t, const double *x, const double *p, const double *k, const double *r,
             double *jac)
{
    return mb_jac_impl(t, x, p, k, r, jac);
}

static int mb_jac_impl(double t, const double *x, const double *p, const double *k,
                       const double *r, double *jac)
{
    double xdot[MB_NXA], w[MB_NMA];
    double dk[(MB_NQ > 0 ? MB_NQ : 1) * MB_NXA];
    double dg[MB_NMA * MB_NXA];
    double col[MB_NMA];
    mb_factor fac;
    if (mb_rhs_w(t, x, p, k, r, xdot, w, &fac) != 0) return -1;
    if (mb_eval_jac(t, x, p, k, r, w, dk, dg) != 0) return -1;
    memcpy(jac, dk, sizeof(double) * MB_NQ * MB_NX);
    for (int j = 0; j < MB_NX; ++j) {
        for (int i = 0; i < MB_NM; ++i) col[i] = dg[i * MB_NX + j];
        mb_solve(&fac, col);
        for (int i = 0; i < MB_NU; ++i) jac[(MB_NQ + i) * MB_NX + j] = col[i];
    }
    return 0;
}
#endif
