/*
 * The seed system (block + compound pendulum + simple pendulum, PyDy's
 * "multidof-holonomic" example) written by hand in C: the limit that generated
 * code can approach.
 *
 * Equations, derived on paper with Lagrange's equations in the angles
 * theta = (q1, q2, q3) and velocities w = theta' (then mapped to the seed's
 * speeds), with a = 2 l / 3, s2 = sin q2, c2 = cos q2, s23 = sin(q2 + q3),
 * c23 = cos(q2 + q3):
 *
 *   block at   (q1, 0)
 *   B's centre (q1 + a s2, -a c2)           mass m_b, inertia I about it
 *   bob        (q1 + l s2 + l s23, -l c2 - l c23)   mass m_c
 *
 *   Jacobians  J_B = [[1, a c2, 0], [0, a s2, 0]]
 *              J_C = [[1, l (c2 + c23), l c23], [0, l (s2 + s23), l s23]]
 *   M = m_a e1 e1' + m_b J_B' J_B + I e2 e2' + m_c J_C' J_C
 *   Q = (F - k q1 - c w1, T, -kT q3) + J_B' (0, -m_b g) + J_C' (0, -m_c g)
 *       - m_b J_B' (-a s2 w2^2, a c2 w2^2)
 *       - m_c J_C' (-l (s2 w2^2 + s23 w23^2), l (c2 w2^2 + c23 w23^2))
 *   M theta'' = Q   (3x3, solved by Gaussian elimination with pivoting)
 *
 * The seed's speeds: u1 = q1', u2 = q1' c2 + a q2' (B's centre along B.x),
 * u3 = q3'. So q2' = (u2 - u1 c2) / a and u2' = q1'' c2 - q1' s2 q2' + a q2''.
 *
 * Integrator: Dormand-Prince 5(4) with the step size control of SciPy's RK45
 * (RMS error norm, safety 0.9, factors 0.2..10, same initial step choice) and
 * Hairer's dense output, rtol = atol = 1e-9, output at 500 times over 20 s:
 * what multibody's integrate(method='RK45') does (its default 'auto' takes DOP853
 * at these tolerances).
 *
 *   cc -O2 -o seed seed.c -lm
 *   ./seed [repeats]            time repeats runs; print the median and final state
 *   ./seed --rhs x1..x6 t       print dx/dt at one state (for checking)
 *   ./seed --trajectory         print every output row
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define NX 6
#define PI 3.14159265358979323846
#define NT 500

/* Constants of the seed. */
static const double ma = 1.0, mb = 2.0, mc = 1.0, g = 9.81, l = 2.0, IB = 2.0,
                    c = 10.0, k = 60.0, kT = 10.0;

static void rhs(double t, const double *x, double *dx)
{
    const double q1 = x[0], q2 = x[1], q3 = x[2], u1 = x[3], u2 = x[4], u3 = x[5];
    const double F = 5.0 * sin(2.0 * PI * t), T = 10.0 * cos(2.0 * PI * t);
    const double a = 2.0 * l / 3.0;
    const double s2 = sin(q2), c2 = cos(q2), s23 = sin(q2 + q3), c23 = cos(q2 + q3);
    const double w1 = u1, w2 = (u2 - u1 * c2) / a, w3 = u3, w23 = w2 + w3;

    /* Jacobian entries of the two moving mass centres (rows x and y). */
    const double jb1 = a * c2, jb2 = a * s2;
    const double jcx1 = l * (c2 + c23), jcx2 = l * c23;
    const double jcy1 = l * (s2 + s23), jcy2 = l * s23;

    double m[3][4];
    m[0][0] = ma + mb + mc;
    m[0][1] = mb * jb1 + mc * jcx1;
    m[0][2] = mc * jcx2;
    m[1][1] = mb * (jb1 * jb1 + jb2 * jb2) + IB + mc * (jcx1 * jcx1 + jcy1 * jcy1);
    m[1][2] = mc * (jcx1 * jcx2 + jcy1 * jcy2);
    m[2][2] = mc * (jcx2 * jcx2 + jcy2 * jcy2);
    m[1][0] = m[0][1];
    m[2][0] = m[0][2];
    m[2][1] = m[1][2];

    /* Velocity-dependent accelerations of the mass centres (theta'' = 0). */
    const double abx = -a * s2 * w2 * w2, aby = a * c2 * w2 * w2;
    const double acx = -l * (s2 * w2 * w2 + s23 * w23 * w23);
    const double acy = l * (c2 * w2 * w2 + c23 * w23 * w23);
    const double fbx = -mb * abx, fby = -mb * g - mb * aby;  /* applied minus inertial bias */
    const double fcx = -mc * acx, fcy = -mc * g - mc * acy;
    m[0][3] = F - k * q1 - c * w1 + fbx + fcx;
    m[1][3] = T + jb1 * fbx + jb2 * fby + jcx1 * fcx + jcy1 * fcy;
    m[2][3] = -kT * q3 + jcx2 * fcx + jcy2 * fcy;

    /* Gaussian elimination with partial pivoting on [M | Q]. */
    for (int col = 0; col < 3; ++col) {
        int p = col;
        for (int r = col + 1; r < 3; ++r)
            if (fabs(m[r][col]) > fabs(m[p][col])) p = r;
        if (p != col)
            for (int j = 0; j < 4; ++j) {
                double tmp = m[col][j]; m[col][j] = m[p][j]; m[p][j] = tmp;
            }
        for (int r = col + 1; r < 3; ++r) {
            const double f = m[r][col] / m[col][col];
            for (int j = col; j < 4; ++j) m[r][j] -= f * m[col][j];
        }
    }
    double acc[3];
    for (int r = 2; r >= 0; --r) {
        double s = m[r][3];
        for (int j = r + 1; j < 3; ++j) s -= m[r][j] * acc[j];
        acc[r] = s / m[r][r];
    }

    dx[0] = w1;
    dx[1] = w2;
    dx[2] = w3;
    dx[3] = acc[0];
    dx[4] = acc[0] * c2 - w1 * s2 * w2 + a * acc[1];
    dx[5] = acc[2];
}

/* ---- Dormand-Prince 5(4) ------------------------------------------------------------ */

static const double C2 = 1.0 / 5, C3 = 3.0 / 10, C4 = 4.0 / 5, C5 = 8.0 / 9;
static const double A21 = 1.0 / 5;
static const double A31 = 3.0 / 40, A32 = 9.0 / 40;
static const double A41 = 44.0 / 45, A42 = -56.0 / 15, A43 = 32.0 / 9;
static const double A51 = 19372.0 / 6561, A52 = -25360.0 / 2187, A53 = 64448.0 / 6561,
                    A54 = -212.0 / 729;
static const double A61 = 9017.0 / 3168, A62 = -355.0 / 33, A63 = 46732.0 / 5247,
                    A64 = 49.0 / 176, A65 = -5103.0 / 18656;
static const double B1 = 35.0 / 384, B3 = 500.0 / 1113, B4 = 125.0 / 192,
                    B5 = -2187.0 / 6784, B6 = 11.0 / 84;
/* Fifth minus fourth order weights: the local error estimate. */
static const double E1 = 71.0 / 57600, E3 = -71.0 / 16695, E4 = 71.0 / 1920,
                    E5 = -17253.0 / 339200, E6 = 22.0 / 525, E7 = -1.0 / 40;
/* Hairer's dense output coefficients. */
static const double D1 = -12715105075.0 / 11282082432.0, D3 = 87487479700.0 / 32700410799.0,
                    D4 = -10690763975.0 / 1880347072.0, D5 = 701980252875.0 / 199316789632.0,
                    D6 = -1453857185.0 / 822651844.0, D7 = 69997945.0 / 29380423.0;

static double rms_norm(const double *v, const double *scale)
{
    double s = 0.0;
    for (int i = 0; i < NX; ++i) {
        const double r = v[i] / scale[i];
        s += r * r;
    }
    return sqrt(s / NX);
}

/* SciPy's select_initial_step, for a method whose error estimator has order 4. */
static double initial_step(double t0, const double *x0, const double *f0, double rtol,
                           double atol, double span)
{
    double scale[NX], tmp[NX], x1[NX], f1[NX];
    for (int i = 0; i < NX; ++i) scale[i] = atol + fabs(x0[i]) * rtol;
    const double d0 = rms_norm(x0, scale), d1 = rms_norm(f0, scale);
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    if (h0 > span) h0 = span;
    for (int i = 0; i < NX; ++i) x1[i] = x0[i] + h0 * f0[i];
    rhs(t0 + h0, x1, f1);
    for (int i = 0; i < NX; ++i) tmp[i] = f1[i] - f0[i];
    const double d2 = rms_norm(tmp, scale) / h0;
    double h1;
    if (d1 <= 1e-15 && d2 <= 1e-15)
        h1 = fmax(1e-6, h0 * 1e-3);
    else
        h1 = pow(0.01 / fmax(d1, d2), 1.0 / 5.0);
    return fmin(fmin(100 * h0, h1), span);
}

/* Integrate from times[0]; out[i*NX + j] is state j at times[i]. Returns the step count. */
static long integrate(const double *times, int nt, const double *x0, double rtol,
                      double atol, double *out)
{
    double x[NX], xn[NX], k1[NX], k2[NX], k3[NX], k4[NX], k5[NX], k6[NX], k7[NX];
    double tmp[NX], err[NX], scale[NX], r[5][NX];
    const double t_end = times[nt - 1];
    double t = times[0];
    long steps = 0;
    memcpy(x, x0, sizeof x);
    memcpy(out, x0, sizeof x);
    int next = 1;
    rhs(t, x, k1);
    double h = initial_step(t, x, k1, rtol, atol, t_end - t);
    while (next < nt) {
        int rejected = 0;
        for (;;) {
            if (t + h > t_end) h = t_end - t;
            for (int i = 0; i < NX; ++i) tmp[i] = x[i] + h * A21 * k1[i];
            rhs(t + C2 * h, tmp, k2);
            for (int i = 0; i < NX; ++i) tmp[i] = x[i] + h * (A31 * k1[i] + A32 * k2[i]);
            rhs(t + C3 * h, tmp, k3);
            for (int i = 0; i < NX; ++i)
                tmp[i] = x[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
            rhs(t + C4 * h, tmp, k4);
            for (int i = 0; i < NX; ++i)
                tmp[i] = x[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
            rhs(t + C5 * h, tmp, k5);
            for (int i = 0; i < NX; ++i)
                tmp[i] = x[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i]
                                     + A65 * k5[i]);
            rhs(t + h, tmp, k6);
            for (int i = 0; i < NX; ++i)
                xn[i] = x[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i]
                                    + B6 * k6[i]);
            rhs(t + h, xn, k7);
            for (int i = 0; i < NX; ++i) {
                err[i] = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i]
                              + E7 * k7[i]);
                scale[i] = atol + fmax(fabs(x[i]), fabs(xn[i])) * rtol;
            }
            const double e = rms_norm(err, scale);
            if (e < 1.0) {
                double factor = e == 0.0 ? 10.0 : fmin(10.0, 0.9 * pow(e, -0.2));
                if (rejected) factor = fmin(1.0, factor);
                /* Dense output on [t, t + h] before moving on. */
                for (int i = 0; i < NX; ++i) {
                    const double dy = xn[i] - x[i], bspl = h * k1[i] - dy;
                    r[0][i] = x[i];
                    r[1][i] = dy;
                    r[2][i] = bspl;
                    r[3][i] = dy - h * k7[i] - bspl;
                    r[4][i] = h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i]
                                   + D6 * k6[i] + D7 * k7[i]);
                }
                const double t_new = t + h;
                while (next < nt && times[next] <= t_new) {
                    const double th = (times[next] - t) / h, th1 = 1.0 - th;
                    for (int i = 0; i < NX; ++i)
                        out[next * NX + i] = r[0][i] + th * (r[1][i] + th1 * (r[2][i]
                                             + th * (r[3][i] + th1 * r[4][i])));
                    ++next;
                }
                t = t_new;
                memcpy(x, xn, sizeof x);
                memcpy(k1, k7, sizeof k1);  /* first same as last */
                h *= factor;
                ++steps;
                break;
            }
            h *= fmax(0.2, 0.9 * pow(e, -0.2));
            rejected = 1;
        }
    }
    return steps;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int compare(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    static double times[NT], out[NT * NX];
    const double x0[NX] = {1.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    for (int i = 0; i < NT; ++i) times[i] = 20.0 * i / (NT - 1);

    if (argc == 9 && strcmp(argv[1], "--rhs") == 0) {
        double x[NX], dx[NX];
        for (int i = 0; i < NX; ++i) x[i] = atof(argv[2 + i]);
        rhs(atof(argv[8]), x, dx);
        for (int i = 0; i < NX; ++i) printf("%.17g%c", dx[i], i + 1 < NX ? ' ' : '\n');
        return 0;
    }
    if (argc == 2 && strcmp(argv[1], "--trajectory") == 0) {
        integrate(times, NT, x0, 1e-9, 1e-9, out);
        for (int i = 0; i < NT; ++i) {
            printf("%.17g", times[i]);
            for (int j = 0; j < NX; ++j) printf(" %.17g", out[i * NX + j]);
            printf("\n");
        }
        return 0;
    }
    if (argc == 4 && strcmp(argv[1], "--tol") == 0) {
        /* Work-precision: the best time of `repeats` runs at rtol = atol = tol,
         * then the trajectory. */
        const double tol = atof(argv[2]);
        const int n = atoi(argv[3]);
        double best = 1e300;
        long n_steps = 0;
        for (int r = 0; r < (n > 0 ? n : 1); ++r) {
            const double start = now();
            n_steps = integrate(times, NT, x0, tol, tol, out);
            const double e = now() - start;
            if (e < best) best = e;
        }
        printf("min_s %.9g\nsteps %ld\n", best, n_steps);
        for (int i = 0; i < NT; ++i) {
            printf("%.17g", times[i]);
            for (int j = 0; j < NX; ++j) printf(" %.17g", out[i * NX + j]);
            printf("\n");
        }
        return 0;
    }
    const int repeats = argc > 1 ? atoi(argv[1]) : 101;
    if (repeats < 1) {
        fprintf(stderr, "usage: %s [repeats] | --rhs x1..x6 t | --trajectory | "
                "--tol TOL repeats\n", argv[0]);
        return 2;
    }
    double *elapsed = malloc(sizeof(double) * repeats);
    long steps = 0;
    for (int r = 0; r < repeats; ++r) {
        const double start = now();
        steps = integrate(times, NT, x0, 1e-9, 1e-9, out);
        elapsed[r] = now() - start;
    }
    qsort(elapsed, repeats, sizeof(double), compare);
    printf("median_s %.9g\nmin_s %.9g\nrepeats %d\nsteps %ld\nfinal", elapsed[repeats / 2],
           elapsed[0], repeats, steps);
    for (int j = 0; j < NX; ++j) printf(" %.17g", out[(NT - 1) * NX + j]);
    printf("\n");
    free(elapsed);
    return 0;
}
