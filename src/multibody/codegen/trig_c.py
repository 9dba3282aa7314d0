"""Sine and cosine of its own for ``mb_eval``: the same numbers scalar and four runs at once.

:func:`own_trig` rewrites the generated ``mb_eval`` (its plain form: one
function of ``const double`` statements) to call ``mb_sin``, ``mb_cos`` and,
for a sine and a cosine of one argument, one ``mb_sincos``, instead of the C
library's ``sin`` and ``cos``; ``SCALAR_C`` defines them in every model
source. The reason is the sweeps: they evaluate four runs per instruction
(:mod:`multibody.codegen.lanes`), and the lanes must compute each run's
numbers bit for bit as the scalar code does. The C library has no vector
sine equal to its scalar one, so the lanes called ``sin`` and ``cos`` lane by
lane: half of a lane evaluation's time on the seed. ``LANES_C`` is the
same computation as ``SCALAR_C`` on vectors, the same IEEE operations in
the same order, so the lanes give the scalar numbers at a tenth of the cost.
The scalar code is as fast as with glibc's ``sincos`` (the seed's right-hand
side 68-72 ns against 80 ns). Big models, whose ``mb_eval`` is split into
functions, keep the C library's.

The method is fdlibm's (Sun Microsystems, 1993: "Permission to use, copy,
modify, and distribute this software is freely granted, provided that this
notice is preserved"), its polynomial coefficients on ``[-pi/4, pi/4]``
(``__kernel_sin``, ``__kernel_cos``): the argument is reduced by the nearest
multiple of pi/2 in three exact parts with the rounding error kept
(``x = n pi/2 + r + y``), both kernels are evaluated at ``r + y``, and the
quadrant ``n mod 4`` picks and signs them without a branch (bit operations,
which lanes do alike). Above ``|x| = 2^19 pi/2`` (where ``n pi/2`` needs more
than the three parts) and for infinities and NaN, the C library's ``sin``
and ``cos`` are called, by the scalar code and by each lane alike. The error
is below 0.8 units in the last place (the C library's: 0.52), checked
against 120-bit references by ``tests/engine/test_trig.py``.

Examples
--------
>>> src = EVAL_SIGNATURE + '''
... {
...     const double c0 = cos(x[1]);
...     f[0] = c0*sin(x[1]) + sin(p[0]*t);
... }
... '''
>>> print(own_trig(src)[len(EVAL_SIGNATURE):].strip())
{
    double mb_s0, mb_c0; mb_sincos(x[1], &mb_s0, &mb_c0);
    const double c0 = mb_c0;
    f[0] = c0*mb_s0 + mb_sin(p[0]*t);
}
"""

from __future__ import annotations

import re

__all__ = ["EVAL_SIGNATURE", "eval_lines", "own_trig"]   # and the C texts SCALAR_C, LANES_C

EVAL_SIGNATURE = ("static void mb_eval(double t, const double *x, const double *p, "
                  "const double *k, const double *r, double *kin, double *M, double *f)")

#: A statement of the plain form: a temporary or an output, and its expression.
STATEMENT = re.compile(r"    (?:const double ([a-z]\d+)|((?:kin|M|f)\[\d+\])) = (.+);")
#: The ``(void)t; ...`` line.
UNUSED = re.compile(r"    (?:\(void\)\w+; ?)+")
#: :func:`own_trig`'s sine and cosine of one argument.
SINCOS = re.compile(r"    double (mb_s\d+), (mb_c\d+); mb_sincos\((.+), &\1, &\2\);")
_PAIR = re.compile(r"\b(sin|cos)\((t|[a-z]\d+|[xpk]\[\d+\])\)")


def eval_lines(model: str) -> tuple[int, int, list[str]] | None:
    """``(start, end, lines)`` of the plain ``mb_eval``'s body in ``model``, or None.

    ``model[start:end]`` is the body between the braces; ``lines`` its
    non-blank lines. None if there is no plain ``mb_eval`` (a big model's
    is split into functions).
    """
    start = model.find(EVAL_SIGNATURE + "\n{\n")
    if start < 0:
        return None
    start += len(EVAL_SIGNATURE) + 3
    end = model.find("\n}\n", start - 1)
    if end < 0:
        return None
    lines = [line for line in model[start:end].split("\n") if line.strip()]
    if not all(UNUSED.fullmatch(line) or STATEMENT.fullmatch(line) or SINCOS.fullmatch(line)
               for line in lines):
        return None
    return start, end, lines


def own_trig(model: str) -> str:
    """``model`` with its plain ``mb_eval`` calling ``SCALAR_C``'s sine and cosine.

    A ``sin`` and a ``cos`` of one argument (a number of ``t``, ``x``,
    ``p``, ``k`` or a temporary) become one ``mb_sincos``, placed where the
    argument is known (first for the inputs, after its temporary's line),
    the others ``mb_sin`` and ``mb_cos``. A model without a plain
    ``mb_eval`` is returned as it is.
    """
    found = eval_lines(model)
    if found is None:
        return model
    start, end, lines = found
    arguments: dict[str, set[str]] = {}
    for function, argument in _PAIR.findall("\n".join(lines)):
        arguments.setdefault(argument, set()).add(function)
    pairs = {argument: i for i, argument in
             enumerate(a for a, functions in arguments.items() if len(functions) == 2)}

    def sincos(argument: str) -> str:
        i = pairs[argument]
        return f"    double mb_s{i}, mb_c{i}; mb_sincos({argument}, &mb_s{i}, &mb_c{i});"

    def rewrite(line: str) -> str:
        line = _PAIR.sub(lambda m: m.group(0) if m.group(2) not in pairs else
                         f"mb_{m.group(1)[0]}{pairs[m.group(2)]}", line)
        return re.sub(r"\b(sin|cos)\(", r"mb_\1(", line)

    defined = {m.group(1) for m in map(STATEMENT.fullmatch, lines) if m and m.group(1)}
    out = [line for line in lines if UNUSED.fullmatch(line)]
    out += [sincos(a) for a in pairs if a not in defined]
    for line in lines:
        match = STATEMENT.fullmatch(line)
        if match is None:
            if SINCOS.fullmatch(line):      # own_trig's already: where it was
                out.append(line)
            continue
        out.append(rewrite(line))
        if match.group(1) in pairs:
            out.append(sincos(match.group(1)))
    return model[:start] + "\n".join(out) + model[end:]

#: Constants and the reduction and kernels, for a type ``T`` (double or a
#: vector of doubles): ``t`` (its low bits hold n), ``ks`` and ``kc``.
_BODY = r"""
#define MB_TRIG_LIMIT 823549.0     /* 2^19 pi/2: n pi/2 in three exact parts below */
static const double mb_tr_2opi = 6.36619772367581382433e-01, mb_tr_shift = 6755399441055744.0,
    mb_tr_p1 = 1.57079632673412561417e+00, mb_tr_p2 = 6.07710050630396597660e-11,
    mb_tr_p3 = 2.02226624871116645580e-21, mb_tr_p3t = 8.47842766036889956997e-32,
    mb_tr_s1 = -1.66666666666666324348e-01, mb_tr_s2 = 8.33333333332248946124e-03,
    mb_tr_s3 = -1.98412698298579493134e-04, mb_tr_s4 = 2.75573137070700676789e-06,
    mb_tr_s5 = -2.50507602534068634195e-08, mb_tr_s6 = 1.58969099521155010221e-10,
    mb_tr_c1 = 4.16666666666666019037e-02, mb_tr_c2 = -1.38888888888741095749e-03,
    mb_tr_c3 = 2.48015872894767294178e-05, mb_tr_c4 = -2.75573143513906633035e-07,
    mb_tr_c5 = 2.08757232129817482790e-09, mb_tr_c6 = -1.13596475577881948265e-11;
/* x = fn pi/2 + r + y: fn the nearest integer (the shift rounds; the low
 * bits of t are fn's), fn p1, fn p2, fn p3 exact (parts of at most 33 bits, |fn| <= 2^19),
 * x - fn p1 exact (Sterbenz), the next difference with its rounding error
 * (two-sum). Then fdlibm's kernels at r + y. */
#define MB_TRIG_BODY(T) \
    const T t = x * mb_tr_2opi + mb_tr_shift; \
    const T fn = t - mb_tr_shift; \
    const T a = x - fn * mb_tr_p1; \
    const T b = fn * mb_tr_p2; \
    const T s = a - b; \
    const T bb = s - a; \
    const T e = (a - (s - bb)) - (b + bb); \
    const T tail = -((fn * mb_tr_p3 + fn * mb_tr_p3t) - e);  /* e - (...), and -0 at x = -0 */ \
    const T r = s + tail; \
    const T y = (s - r) + tail; \
    const T z = r * r, w = z * z, v = z * r; \
    const T ps = mb_tr_s2 + z * (mb_tr_s3 + z * mb_tr_s4) + z * w * (mb_tr_s5 + z * mb_tr_s6); \
    const T ks = r - ((z * (0.5 * y - v * ps) - y) - v * mb_tr_s1); \
    const T pc = z * (mb_tr_c1 + z * (mb_tr_c2 + z * mb_tr_c3)) \
        + w * w * (mb_tr_c4 + z * (mb_tr_c5 + z * mb_tr_c6)); \
    const T hz = 0.5 * z, h1 = 1.0 - hz; \
    const T kc = h1 + (((1.0 - h1) - hz) + (z * pc - r * y));
"""

#: The scalar functions, defined once per translation unit (``MB_TRIG_SCALAR``).
SCALAR_C = r"""#ifndef MB_TRIG_SCALAR
#define MB_TRIG_SCALAR 1
/* No a*b + c made one fused multiply-add, even where the user's flags allow
 * it (-march=native): the compiler would fuse differently in the scalar and
 * the vector code, and a sweep's run would no longer be integrate()'s. */
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(__GNUC__) && !defined(__TINYC__)
#pragma GCC optimize("fp-contract=off")
#endif
#if defined(__FAST_MATH__)
/* -ffast-math cancels the reduction's rounding shift (x + s - s is x to it):
 * the C library's, and no lanes (codegen/lanes.py), under such flags. */
#define mb_sin(x) sin(x)
#define mb_cos(x) cos(x)
#define mb_sincos(x, s, c) (*(s) = sin(x), *(c) = cos(x))
#else
/* sin and cos (codegen/trig_c.py): fdlibm's method, the lanes' numbers. */
#if defined(__GNUC__) && !defined(__TINYC__)
#define MB_TR_INLINE __attribute__((always_inline)) static inline
#define MB_TR_LIKELY(c) __builtin_expect(!!(c), 1)
#else
#define MB_TR_INLINE static inline
#define MB_TR_LIKELY(c) (c)
#endif
""" + _BODY + r"""
typedef union { double d; unsigned long long u; } mb_tr_bits;
/* sin and cos of x (|x| < MB_TRIG_LIMIT): quadrant n mod 4 swaps and signs the kernels. */
MB_TR_INLINE void mb_tr_sincos(double x, double *sn, double *cs)
{
    MB_TRIG_BODY(double)
    mb_tr_bits q, S, C;
    q.d = t; S.d = ks; C.d = kc;
    const unsigned long long swap = 0ULL - (q.u & 1ULL);
    const unsigned long long s0 = (S.u & ~swap) | (C.u & swap), c0 = (C.u & ~swap) | (S.u & swap);
    S.u = s0 ^ ((q.u & 2ULL) << 62);
    C.u = c0 ^ (((q.u + 1ULL) & 2ULL) << 62);
    *sn = S.d;
    *cs = C.d;
}
MB_TR_INLINE double mb_sin(double x)
{
    double s, c;
    mb_tr_sincos(x, &s, &c);
    return MB_TR_LIKELY(fabs(x) < MB_TRIG_LIMIT) ? s : sin(x);
}
MB_TR_INLINE double mb_cos(double x)
{
    double s, c;
    mb_tr_sincos(x, &s, &c);
    return MB_TR_LIKELY(fabs(x) < MB_TRIG_LIMIT) ? c : cos(x);
}
MB_TR_INLINE void mb_sincos(double x, double *s, double *c)
{
    mb_tr_sincos(x, s, c);
    if (!MB_TR_LIKELY(fabs(x) < MB_TRIG_LIMIT)) { *s = sin(x); *c = cos(x); }
}
#endif
#endif
"""

#: The vector form for codegen/lanes.py's text: MB_LANE(name), mb_vd and MB_L
#: are its; lane l of the results is mb_sin and mb_cos of lane l.
LANES_C = r"""
typedef long long MB_LANE(mb_tr_vl) __attribute__((vector_size(sizeof(double) * MB_L)));
static inline void MB_LANE(mb_v_own_sincos)(mb_vd x, mb_vd *sn, mb_vd *cs)
{
    typedef MB_LANE(mb_tr_vl) mb_vl;
    MB_TRIG_BODY(mb_vd)
    const mb_vl q = (mb_vl)t, swap = -(q & 1);
    const mb_vl S = (mb_vl)ks, C = (mb_vl)kc;
    const mb_vl s0 = (S & ~swap) | (C & swap), c0 = (C & ~swap) | (S & swap);
    mb_vd so = (mb_vd)(s0 ^ ((q & 2) << 62)), co = (mb_vd)(c0 ^ (((q + 1) & 2) << 62));
    const mb_vl small = (mb_vd)((mb_vl)x & 0x7fffffffffffffffLL) < MB_TRIG_LIMIT;
    int all = 1;
    for (int l = 0; l < MB_L; ++l) all &= small[l] != 0;
    if (!all)                       /* big, infinite or NaN: the C library's, as mb_sin */
        for (int l = 0; l < MB_L; ++l)
            if (!small[l]) { so[l] = sin(x[l]); co[l] = cos(x[l]); }
    *sn = so;
    *cs = co;
}
static inline mb_vd MB_LANE(mb_v_own_sin)(mb_vd x)
{
    mb_vd s, c;
    MB_LANE(mb_v_own_sincos)(x, &s, &c);
    return s;
}
static inline mb_vd MB_LANE(mb_v_own_cos)(mb_vd x)
{
    mb_vd s, c;
    MB_LANE(mb_v_own_sincos)(x, &s, &c);
    return c;
}
"""
