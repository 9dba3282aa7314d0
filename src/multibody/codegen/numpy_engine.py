"""The portable engine: :func:`sympy.lambdify` with common subexpressions."""

from __future__ import annotations

import numpy as np
import sympy as sm

from .engine import Engine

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
        self._evaluate = sm.lambdify((plain["t"], plain["x"], plain["p"], plain["r"]),
                                     flat, modules="numpy",
                                     cse=(lambda exprs: (program, exprs)) if program else True)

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
