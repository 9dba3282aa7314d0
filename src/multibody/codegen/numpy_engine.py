"""The portable engine: :func:`sympy.lambdify` with common subexpressions."""

from __future__ import annotations

import numpy as np
import sympy as sm

from .engine import Direct, Engine

__all__ = ["NumpyEngine"]


class NumpyEngine(Engine):
    """Evaluates the equations with NumPy and solves ``M u' = f`` with LAPACK.

    Works everywhere NumPy does; the compiled engine is faster.

    Examples
    --------
    >>> import numpy as np
    >>> from multibody.models import mass_spring_damper
    >>> sys = mass_spring_damper()
    >>> engine = NumpyEngine(sys.equations, {})
    >>> engine.rhs(0.0, np.array([1.0, 0.0]), np.array([0.0, 1.0, 1.0]), np.zeros(1))
    array([ 0., -1.])
    """

    def __init__(self, equations, expressions):
        super().__init__(equations, expressions)
        plain = equations.plain_symbols
        flat = self.plain_expressions()
        program = self.plain_program()
        self._n_q = len(equations.coordinates)
        self._n_u = len(equations.speeds)
        self._n_m = equations.mass_matrix.shape[0]
        # One function returning every entry: lambdify's cse shares work
        # between the kinematics, the mass matrix and the forcing. Equations
        # with a program have their sharing already: its assignments are the
        # function's statements.
        # CSE once: direct() lambdifies the same statements again for scalars.
        shared = (program, flat) if program else sm.cse(flat)
        self._arguments = (plain["t"], plain["x"], plain["p"], plain["r"])
        self._shared = shared
        self._evaluate = sm.lambdify(self._arguments, flat, modules="numpy",
                                     cse=lambda exprs: shared)

    def rhs(self, t, x, p, r):
        values = np.asarray(self._evaluate(t, x, p, r), dtype=float)
        n_q, n_m = self._n_q, self._n_m
        mass = values[n_q:n_q + n_m * n_m].reshape(n_m, n_m)
        forcing = values[n_q + n_m * n_m:]
        try:
            accelerations = np.linalg.solve(mass, forcing)
        except np.linalg.LinAlgError:
            accelerations = np.full(n_m, np.nan)  # reported as a non-finite derivative
        return np.concatenate((values[:n_q], accelerations[:self._n_u]))

    def direct(self) -> Direct:
        """See :meth:`Engine.direct`: the same statements on Python floats, math's functions.

        One state at a time (a PyDy-style rhs) NumPy's scalars cost more than
        the arithmetic; Python floats with :mod:`math` are several times
        faster, and LAPACK's ``dgesv`` is called directly. Where Python's
        floats raise (a division by zero, ``math.sqrt`` of a negative) or
        give a complex number, that call is evaluated as :meth:`rhs`
        evaluates it, NumPy's way (inf and nan, never an exception).

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> d = NumpyEngine(mass_spring_damper().equations, {}).direct()
        >>> d.x[:] = [1.0, 0.0]; d.p[:] = [0.0, 4.0, 1.0]     # c, k, m
        >>> d.call(0.0)
        array([ 0., -4.])
        """
        from scipy.linalg.lapack import dgesv

        eom = self.equations
        x, p, r = (np.zeros(len(eom.states)), np.zeros(len(eom.constants)),
                   np.zeros(len(eom.specifieds)))
        shared = self._shared
        scalar = sm.lambdify(self._arguments, list(shared[1]), modules=["math", "numpy"],
                             cse=lambda exprs: shared)
        n_q, n_u, n_m, n_x = self._n_q, self._n_u, self._n_m, len(eom.states)
        cells = n_q + n_m * n_m

        def call(t):
            try:
                values = np.array(scalar(t, x.tolist(), p.tolist(), r.tolist()), dtype=float)
            except (ArithmeticError, ValueError, TypeError):
                return self.rhs(t, x, p, r)
            out = np.empty(n_x)
            out[:n_q] = values[:n_q]
            if n_m:
                solution, info = dgesv(values[n_q:cells].reshape(n_m, n_m), values[cells:])[2:]
                out[n_q:] = solution[:n_u] if info == 0 else np.nan   # singular M
            return out
        return Direct(x, p, r, call)
