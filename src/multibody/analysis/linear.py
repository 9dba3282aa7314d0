"""Linear models about an operating point: ``x' = A x + B r``, their modes, an LQR gain.

:func:`linearize` (``System.linearize``) evaluates the compiled, exact
Jacobians of the equations of motion at the point
(:class:`~multibody.codegen.functions.LinearFunctions`: forward-mode
derivatives of ``[q', f - M w]``, one solve per column with the factor of
``M``; no finite differences, no symbolic inverse). For a constrained system
the model is in the independent states ``x_i = [q_i, u_i]``, as sympy's
``Linearizer`` gives it: the full Jacobian is composed with the tangent of
the constraint manifold (:meth:`ConstraintSolver.tangent`),

.. math::

    A = P_i \\, \\frac{\\partial F}{\\partial x} \\, \\frac{\\partial x}{\\partial x_i},
    \\qquad
    B = P_i \\left(\\frac{\\partial F}{\\partial r}
        + \\frac{\\partial F}{\\partial x} \\frac{\\partial x}{\\partial r}\\right)

with ``P_i`` the rows of the independent states. The point may be a steady
motion rather than an equilibrium (``lin.xdot`` is then not zero): the
model is that of the deviations from it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..equations import symbol_name
from ..errors import InputError
from .compiled import AnalysedSystem, constraint_solver, linear_functions

if TYPE_CHECKING:
    import pandas as pd
from .points import constants_vector, parse_point, state_at

__all__ = ["LinearModel", "linearize"]


@dataclass(frozen=True)
class LinearModel:
    """``x' = A x + B r`` about an operating point.

    Parameters
    ----------
    A : numpy.ndarray
        ``(n, n)``, ``d x'/d x``.
    B : numpy.ndarray
        ``(n, k)``, ``d x'/d r``.
    states : tuple
        The state symbols, in the row and column order of ``A`` (for a
        constrained system, the independent ones).
    inputs : tuple
        The specified-input symbols, in the column order of ``B``.
    operating_point : dict
        Every state (dependent ones included) and input at the point.
    xdot : numpy.ndarray
        ``x'`` of :attr:`states` at the point: zero at an equilibrium, not
        for a steady motion.

    Examples
    --------
    >>> from multibody.models import mass_spring_damper
    >>> lin = mass_spring_damper(c=0.5, k=4.0).linearize()
    >>> lin.A
    array([[ 0. ,  1. ],
           [-4. , -0.5]])
    >>> lin.eigenvalues().round(4)
    array([-0.25+1.9843j, -0.25-1.9843j])
    """

    A: np.ndarray
    B: np.ndarray
    states: tuple
    inputs: tuple
    operating_point: dict = field(default_factory=dict)
    xdot: np.ndarray | None = None

    @property
    def state_names(self) -> list[str]:
        """The plain names of :attr:`states` (``'q1'``, ``'u1'``).

        Examples
        --------
        >>> import numpy as np, sympy.physics.mechanics as me
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> lin = LinearModel(np.array([[0.0, 1.0], [-4.0, 0.0]]), np.array([[0.0], [1.0]]),
        ...                   (x, v), (F,))
        >>> lin.state_names
        ['x', 'v']
        """
        return [symbol_name(s) for s in self.states]

    @property
    def input_names(self) -> list[str]:
        """The plain names of ``inputs``.

        Examples
        --------
        >>> import numpy as np, sympy.physics.mechanics as me
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> lin = LinearModel(np.array([[0.0, 1.0], [-4.0, 0.0]]), np.array([[0.0], [1.0]]),
        ...                   (x, v), (F,))
        >>> lin.input_names
        ['F']
        """
        return [symbol_name(s) for s in self.inputs]

    def eigenvalues(self) -> np.ndarray:
        """The eigenvalues of ``A`` (as :func:`numpy.linalg.eigvals` returns them).

        Returns
        -------
        numpy.ndarray
            ``(n,)``, complex where ``A`` has complex pairs.

        Examples
        --------
        The undamped mass on a spring (m = 1, k = 4) oscillates at 2 rad/s:

        >>> from multibody.models import mass_spring_damper
        >>> mass_spring_damper(c=0.0, k=4.0).linearize().eigenvalues().imag
        array([ 2., -2.])
        """
        return np.linalg.eigvals(self.A)

    def modes(self) -> pd.DataFrame:
        """The modes of ``A`` as a :class:`pandas.DataFrame`, one row per eigenvalue.

        Columns: ``eigenvalue`` (complex), ``real``, ``imag``,
        ``frequency_hz`` (the damped frequency ``|Im| / 2 pi``),
        ``natural_frequency_hz`` (``|lambda| / 2 pi``), ``damping_ratio``
        (``-Re / |lambda|``; NaN for a zero eigenvalue), then the mode shape:
        one complex column per state, scaled so that its largest component is 1.
        Rows are sorted by natural frequency, then imaginary part.

        Returns
        -------
        pandas.DataFrame
            One row per eigenvalue, the columns above.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> modes = mass_spring_damper(c=0.4, k=4.0).linearize().modes()
        >>> modes[["frequency_hz", "damping_ratio"]].round(4)
           frequency_hz  damping_ratio
        0        0.3167            0.1
        1        0.3167            0.1
        """
        import pandas as pd

        values, vectors = np.linalg.eig(self.A)
        order = np.lexsort((values.imag, np.abs(values)))
        values, vectors = values[order], vectors[:, order]
        size = np.abs(values)
        with np.errstate(invalid="ignore", divide="ignore"):
            zeta = np.where(size > 0, -values.real / np.where(size > 0, size, 1.0), np.nan)
        columns = {
            "eigenvalue": values,
            "real": values.real,
            "imag": values.imag,
            "frequency_hz": np.abs(values.imag) / (2 * np.pi),
            "natural_frequency_hz": size / (2 * np.pi),
            "damping_ratio": zeta,
        }
        big = np.argmax(np.abs(vectors), axis=0)
        scale = vectors[big, np.arange(vectors.shape[1])]
        shapes = vectors / np.where(scale == 0, 1.0, scale)
        columns.update(zip(self.state_names, shapes))
        return pd.DataFrame(columns)

    def to_statespace(self, library: str = "scipy") -> Any:
        """The model as a state-space system with all states as outputs (``C = I``, ``D = 0``).

        Parameters
        ----------
        library : {'scipy', 'control'}, default 'scipy'
            :class:`scipy.signal.StateSpace`, or python-control's
            ``StateSpace`` with the state and input names as labels (install
            it with ``pip install 'multibody[control]'``).

        Returns
        -------
        scipy.signal.StateSpace or control.StateSpace
            ``A``, ``B``, ``C = I``, ``D = 0``.

        Raises
        ------
        ImportError
            For ``'control'`` without python-control installed.
        ValueError
            For another ``library``.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> ss = mass_spring_damper().linearize().to_statespace()
        >>> type(ss).__name__, ss.B.shape
        ('StateSpaceContinuous', (2, 1))
        """
        n, k = self.B.shape
        c, d = np.eye(n), np.zeros((n, k))
        if library == "scipy":
            from scipy.signal import StateSpace

            return StateSpace(self.A, self.B, c, d)
        if library == "control":
            try:
                import control
            except ImportError as error:
                raise ImportError(
                    "to_statespace(library='control') needs python-control: "
                    "pip install 'multibody[control]' (or pip install control)") from error
            return control.ss(self.A, self.B, c, d, states=self.state_names,
                              inputs=self.input_names, outputs=self.state_names)
        raise ValueError(f"library must be 'scipy' or 'control', not {library!r}")

    def lqr(self, Q: ArrayLike, R: ArrayLike) -> np.ndarray:
        """The LQR gain ``K`` for ``r = -K x``, minimizing the integral of ``x'Qx + r'Rr``.

        From SciPy's continuous algebraic Riccati solver
        (:func:`scipy.linalg.solve_continuous_are`): ``K = R^-1 B^T P``.

        Parameters
        ----------
        Q : array_like
            ``(n, n)``, symmetric positive semi-definite (state weights), or a
            1-D array of its diagonal.
        R : array_like
            ``(k, k)``, symmetric positive definite (input weights), or a 1-D
            array of its diagonal.

        Returns
        -------
        numpy.ndarray
            ``(k, n)``: the rows in ``inputs`` order, the columns in
            :attr:`states` order.

        Raises
        ------
        InputError
            For weights of the wrong shape or sign, a model without inputs,
            or ``(A, B)`` that no gain stabilizes.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> lin = mass_spring_damper(c=0.0, k=0.0).linearize()   # a free mass
        >>> lin.lqr(Q=[1.0, 0.0], R=[1.0]).round(6)               # K = [1, sqrt(2)]
        array([[1.      , 1.414214]])
        """
        import scipy.linalg

        n, k = self.B.shape
        if k == 0:
            raise InputError("this linear model has no inputs (no specified inputs): "
                             "there is no gain to compute")
        q = _weight(Q, n, "Q")
        r = _weight(R, k, "R")
        if np.min(np.linalg.eigvalsh(q)) < -1e-12 * max(1.0, np.abs(q).max()):
            raise InputError("Q must be positive semi-definite")
        if np.min(np.linalg.eigvalsh(r)) <= 0:
            raise InputError("R must be positive definite")
        try:
            p = scipy.linalg.solve_continuous_are(self.A, self.B, q, r)
        except (np.linalg.LinAlgError, ValueError) as error:
            raise InputError(
                f"no stabilizing LQR gain: the Riccati equation has no solution ({error}). "
                "The inputs cannot stabilize every unstable or undamped mode here (e.g. "
                "an ignorable coordinate no input reaches): remove such states or give "
                "them zero weight with a stabilizable pair") from error
        return np.linalg.solve(r, self.B.T @ p)

    def __repr__(self) -> str:
        return (f"LinearModel(states=[{', '.join(self.state_names)}], "
                f"inputs=[{', '.join(self.input_names)}])")


def _weight(value: ArrayLike, n: int, name: str) -> np.ndarray:
    w = np.array(value, dtype=float)
    if w.ndim == 1 and w.shape == (n,):
        w = np.diag(w)
    if w.shape != (n, n):
        raise InputError(f"{name} must have shape ({n}, {n}) (or ({n},) for a diagonal), "
                         f"not {w.shape}")
    if not np.all(np.isfinite(w)):
        raise InputError(f"{name} is not finite")
    if not np.allclose(w, w.T, rtol=1e-12, atol=0.0):
        raise InputError(f"{name} must be symmetric")
    return (w + w.T) / 2


def linearize(system: AnalysedSystem, operating_point: Mapping | None = None) -> LinearModel:
    """The linear model of ``system`` about ``operating_point``: see :meth:`System.linearize`.

    Parameters
    ----------
    system : multibody.System
        The model.
    operating_point : dict, optional
        ``{state or specified: value}`` (symbols or names); the rest from
        the system's initial conditions and specifieds.

    Returns
    -------
    LinearModel
        ``A``, ``B`` and the names of their rows and columns.

    Raises
    ------
    UnknownSymbolError, InputError
        For a key that is no state or specified, a value that is not a
        finite number, or a point where the mass matrix is singular.
    ConstraintError, ConvergenceError
        For dependent states that violate or cannot solve the constraints.

    Examples
    --------
    >>> from multibody.models import mass_spring_damper
    >>> linearize(mass_spring_damper(c=0.5, k=4.0)).A
    array([[ 0. ,  1. ],
           [-4. , -0.5]])
    """
    eom = system.equations
    point = parse_point(operating_point, "operating_point", eom.states, eom.specifieds)
    p = constants_vector(system, eom.constants)
    solver = constraint_solver(system)
    at = state_at(system, solver, point, "the operating point", p=p)
    functions = linear_functions(system)
    evaluated = functions.evaluate(at.t, at.x, p, at.r)
    if evaluated is None:
        raise InputError(
            "the mass matrix is singular at the operating point "
            f"({_describe(eom.states, at.x)}): the equations do not determine the "
            "accelerations there (a singular configuration?)")
    xdot, jx, jr = evaluated
    if not (np.all(np.isfinite(jx)) and np.all(np.isfinite(jr)) and np.all(np.isfinite(xdot))):
        raise InputError(
            "the equations or their derivatives are not finite at the operating point "
            f"({_describe(eom.states, at.x)}): a division by zero there? Move the point "
            "slightly")
    if solver is None or at.partition is None:   # unconstrained: state_at has no partition
        rows = list(range(len(eom.states)))
        a, b = jx, jr
    else:
        rows = list(at.partition.independent)
        tangent, tangent_r = solver.tangent(at.t, at.x, p, at.r, at.partition)
        a = jx[rows] @ tangent
        b = jr[rows] + jx[rows] @ tangent_r
    full = {s: float(v) for s, v in zip(eom.states, at.x)}
    full.update({s: float(v) for s, v in zip(eom.specifieds, at.r)})
    return LinearModel(np.ascontiguousarray(a), np.ascontiguousarray(b),
                       tuple(eom.states[i] for i in rows), tuple(eom.specifieds), full,
                       xdot[rows].copy())


def _describe(symbols: Iterable, values: Iterable[float]) -> str:
    text = ", ".join(f"{symbol_name(s)} = {v:.6g}" for s, v in zip(symbols, values))
    return text if len(text) < 300 else text[:297] + "..."
