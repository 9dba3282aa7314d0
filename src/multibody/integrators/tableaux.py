"""Coefficient tables of the Dormand-Prince 8(5,3) integrator, as C (and as JavaScript).

The C integrators in ``dopri.c`` are our own code; the DOP853 coefficients are
the published ones (Dormand & Prince 1980; Hairer, Norsett & Wanner, *Solving
Ordinary Differential Equations I*, 2nd ed., 1993), about 200 numbers with 30
significant digits. Rather than transcribe them by hand we copied the doubles
of the table SciPy ships for its own DOP853 (a data module, no code) into
:mod:`multibody.integrators._dop853_data` (with SciPy's BSD-3 notice; a test
checks them against the installed SciPy), and print them as C arrays in
front of ``dopri.c``. Vendored, not imported: importing
``scipy.integrate`` took about 0.3 s of every C engine build. The
Dormand-Prince 5(4) coefficients are short rationals written directly in
``dopri.c``. The live page's DOP853 (``codegen/dop853.js``) takes the same
doubles and the same sums, as JavaScript (:func:`dop853_js`).

Examples
--------
>>> text = dop853_tables()
>>> "static const double dp8_a[16][16]" in text
True
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

from . import _dop853_data as k

__all__ = ["dop853_sums", "dop853_tables", "dop853_js", "radau5_tables", "compute_radau5"]


def _array(name: str, values: tuple) -> str:
    """``values`` (a tuple of floats, or of equal-length tuples) as a C array."""
    if isinstance(values[0], tuple):
        dims = f"[{len(values)}][{len(values[0])}]"
        body = ",\n    ".join("{" + ", ".join(repr(float(v)) for v in row) + "}"
                              for row in values)
    else:
        dims = f"[{len(values)}]"
        body = ", ".join(repr(float(v)) for v in values)
    return f"static const double {name}{dims} = {{\n    {body}}};\n"


def _sum(coefficients: tuple) -> str:
    """``c_0 k_0[i] + c_1 k_1[i] + ...`` over the nonzero coefficients, in their order."""
    terms = [f"{float(c)!r} * k[{j} * MB_NX + i]" for j, c in enumerate(coefficients) if c != 0]
    return " + ".join(terms) if terms else "0.0"


def _combinations() -> str:
    """The stage sums of DOP853 as C, one unrolled expression per row of its tables.

    ``dp8_row(row, k, acc)`` sets ``acc = sum_j A[row][j] k_j``; ``dp8_sum_b``,
    ``_e3``, ``_e5`` and ``dp8_sum_d(r, ...)`` do the same for the weights, the
    error estimates and the dense output. The coefficients are literals and the
    zero ones are left out (half of them), and each component is its own
    expression over the state's size (MB_NX, known here), which the compiler
    unrolls and vectorizes: a loop over the table inside one over the
    components cost as much as the seed's right-hand side. The terms are summed
    in the order of the table, as that loop did, so the results are the same.
    """
    def body(rows: list[tuple[int, tuple]]) -> str:
        cases = "".join(f"    case {r}: for (int i = 0; i < MB_NX; ++i) acc[i] = {_sum(c)}; "
                        "break;\n" for r, c in rows)
        return f"    switch (row) {{\n{cases}    default: break;\n    }}\n"

    def one(name: str, coefficients: tuple) -> str:
        return (f"static inline void {name}(const double *k, double *acc)\n{{\n"
                f"    for (int i = 0; i < MB_NX; ++i) acc[i] = {_sum(coefficients)};\n}}\n")

    return "".join([
        "static inline void dp8_row(int row, const double *k, double *acc)\n{\n",
        body([(r, k.A[r][:r]) for r in range(1, len(k.A))]), "}\n",
        one("dp8_sum_b", k.B), one("dp8_sum_e3", k.E3), one("dp8_sum_e5", k.E5),
        "static inline void dp8_sum_d(int row, const double *k, double *acc)\n{\n",
        body(list(enumerate(k.D))), "}\n",
    ])


def dop853_sums() -> str:
    """The stage sums of DOP853 as C (see :func:`_combinations`), for a vector form too."""
    return _combinations()


@lru_cache(maxsize=1)
def dop853_tables() -> str:
    """C definitions of ``dp8_c``, ``dp8_a``, ``dp8_b``, ``dp8_e3``, ``dp8_e5``, ``dp8_d``,
    and the stage sums over them (``dp8_row``, ``dp8_sum_*``; see :func:`_combinations`).

    ``repr`` of a float round-trips exactly, so the C doubles equal SciPy's.
    """
    return "".join([
        "/* Dormand-Prince 8(5,3): published coefficients (values via SciPy's table). */\n",
        _array("dp8_c", k.C),
        _array("dp8_a", k.A),
        _array("dp8_b", k.B),
        _array("dp8_e3", k.E3),
        _array("dp8_e5", k.E5),
        _array("dp8_d", k.D),
        _combinations(),
    ])


def _js_sum(coefficients: tuple) -> str:
    """``c_0*k0[i] + c_1*k1[i] + ...`` over the nonzero coefficients, in the C sums' order."""
    terms = [f"{float(c)!r} * k{j}[i]" for j, c in enumerate(coefficients) if c != 0]
    return " + ".join(terms) if terms else "0"


def _js_function(coefficients: tuple, value: str) -> str:
    """``(k, out, n, y, h) => ...`` setting ``out[i]`` to ``value`` of the sum ``S``."""
    used = [j for j, c in enumerate(coefficients) if c != 0]
    names = ", ".join(f"k{j} = k[{j}]" for j in used)
    body = value.replace("S", f"({_js_sum(coefficients)})")
    return (f"function (k, out, n, y, h) {{\n    const {names};\n"
            f"    for (let i = 0; i < n; i++) out[i] = {body};\n  }}")


@lru_cache(maxsize=1)
def dop853_js() -> str:
    """``var multibodyDop853Tables = {...}``: DOP853's nodes and stage sums as JavaScript.

    The same doubles and the same sums, term by term in the same order, as
    :func:`dop853_tables` gives the C loop: ``stage[s](k, out, n, y, h)``
    sets ``out = y + h sum_j A[s][j] k_j`` (rows 1 to 15), ``b`` the same with
    the weights, ``e3``/``e5`` (``k, out, n``) the two error sums, ``d[r]``
    the dense-output sums. ``k`` is the array of stage vectors.

    Examples
    --------
    >>> text = dop853_js()
    >>> "var multibodyDop853Tables = {" in text and "stage: [null," in text
    True
    """
    stages = ",\n  ".join(_js_function(k.A[r][:r], "y[i] + h * S") for r in range(1, len(k.A)))
    d = ",\n  ".join(_js_function(row, "S") for row in k.D)
    return "".join([
        ("// Dormand-Prince 8(5,3): published coefficients (values via SciPy's table), the\n"
         "// stage sums as in the C loop (multibody.integrators.tableaux.dop853_js).\n"),
        "var multibodyDop853Tables = {\n",
        f"  C: [{', '.join(repr(float(v)) for v in k.C)}],\n",
        f"  stage: [null,\n  {stages}],\n",
        f"  b: {_js_function(k.B, 'y[i] + h * S')},\n",
        f"  e3: {_js_function(k.E3, 'S')},\n",
        f"  e5: {_js_function(k.E5, 'S')},\n",
        f"  d: [\n  {d}],\n",
        "};\n",
    ])


def compute_radau5() -> dict:
    """The constants of the 3-stage Radau IIA method (order 5), from its definition.

    Computed with mpmath at 40 digits (Hairer & Wanner, *Solving Ordinary
    Differential Equations II*, sec. IV.5 and IV.8), not transcribed: the
    nodes ``c = (4 -+ sqrt 6)/10, 1``; the collocation matrix ``A`` (``a_ij``
    the integral from 0 to ``c_i`` of the j-th Lagrange polynomial on the
    nodes); the eigen-decomposition ``A^-1 = T diag(gamma, [[alpha, beta],
    [-beta, alpha]]) T^-1`` with ``T = [v_gamma, Re v, Im v]`` (``v`` the
    eigenvector of ``alpha + i beta``), which turns the Newton iteration into
    one real and one complex linear system of size n; and the weights ``e`` of
    the embedded error estimate ``(gamma/h - J)^-1 (f(t0, y0) + sum e_i z_i / h)``
    (of order 3). Takes about 0.5 s, so :data:`_radau5_data` keeps the
    doubles and a test compares them with this.
    """
    import mpmath as mp

    with mp.workdps(40):
        s6 = mp.sqrt(6)
        c = [(4 - s6) / 10, (4 + s6) / 10, mp.mpf(1)]
        A = mp.matrix(3, 3)
        for i in range(3):
            for j in range(3):
                others = [c[m] for m in range(3) if m != j]
                basis = (lambda s, j=j, o=others:
                         (s - o[0]) * (s - o[1]) / ((c[j] - o[0]) * (c[j] - o[1])))
                A[i, j] = mp.quad(basis, [0, c[i]])
        eigenvalues, vectors = mp.eig(A ** -1)
        real = min(range(3), key=lambda m: abs(mp.im(eigenvalues[m])))
        pair = max(range(3), key=lambda m: mp.im(eigenvalues[m]))  # alpha + i beta, beta > 0
        gamma = mp.re(eigenvalues[real])
        alpha, beta = mp.re(eigenvalues[pair]), mp.im(eigenvalues[pair])
        T = mp.matrix(3, 3)
        for i in range(3):
            T[i, 0] = mp.re(vectors[i, real])
            T[i, 1] = mp.re(vectors[i, pair])
            T[i, 2] = mp.im(vectors[i, pair])
        TI = T ** -1
        want = mp.matrix([[gamma, 0, 0], [0, alpha, beta], [0, -beta, alpha]])
        assert mp.mnorm(TI * A ** -1 * T - want, 1) < mp.mpf(10) ** -30
        e = [(-13 - 7 * s6) / 3, (-13 + 7 * s6) / 3, mp.mpf(-1) / 3]

        def rows(M: Any) -> tuple[tuple[float, ...], ...]:
            return tuple(tuple(float(M[i, j]) for j in range(3)) for i in range(3))
        return {"C": tuple(float(x) for x in c), "A": rows(A), "T": rows(T), "TI": rows(TI),
                "E": tuple(float(x) for x in e), "GAMMA": float(gamma), "ALPHA": float(alpha),
                "BETA": float(beta)}


@lru_cache(maxsize=1)
def radau5_tables() -> str:
    """C definitions of ``rd_c``, ``rd_T``, ``rd_TI``, ``rd_e``, ``rd_gamma``, ``rd_alpha`` and
    ``rd_beta``.

    From :mod:`multibody.integrators._radau5_data` (see :func:`compute_radau5`).

    Examples
    --------
    >>> "static const double rd_T[3][3]" in radau5_tables()
    True
    """
    from . import _radau5_data as r

    return "".join([
        "/* Radau IIA, 3 stages, order 5: constants computed by tableaux.compute_radau5. */\n",
        _array("rd_c", r.C),
        _array("rd_T", r.T),
        _array("rd_TI", r.TI),
        _array("rd_e", r.E),
        (f"static const double rd_gamma = {r.GAMMA!r}, rd_alpha = {r.ALPHA!r}, "
         f"rd_beta = {r.BETA!r};\n"),
    ])
