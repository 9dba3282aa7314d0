"""A constrained system's states: which are dependent, solving for them, the tangent map.

A system with ``l`` configuration constraints ``f_c(q) = 0`` and ``m``
velocity constraints ``f_v(q, u) = 0`` (linear in ``u``) moves on a manifold:
given the independent coordinates ``q_i`` and speeds ``u_i``, the dependent
coordinates ``q_d`` follow from ``f_c`` (nonlinear: Newton) and the dependent
speeds ``u_d`` from ``f_v`` (linear). Kane's method names the dependent ones
(``q_dependent``, ``u_dependent``); for Lagrange's method they are chosen at
the point, where the constraint Jacobian is best conditioned (QR with column
pivoting), preferring the states the user did not give.

The tangent of that manifold, ``dx/dx_i`` (and ``dx/dr`` where constraints
depend on specified inputs), is what reduces a linearization to the
independent states (:mod:`multibody.analysis.linear`):

.. math::

    \\frac{\\partial q}{\\partial q_i} = C_q, \\quad C_q[q_d] = -f_{c,q_d}^{-1} f_{c,q_i},
    \\qquad
    \\frac{\\partial u_d}{\\partial (q_i, u_i)}
        = -f_{v,u_d}^{-1} \\, (f_{v,q} C_q, \\; f_{v,u_i})

the numeric counterpart of the ``C_0``, ``C_1``, ``C_2`` of sympy's
``Linearizer`` (Peterson, Gede & Hubbard 2015), evaluated from the compiled
constraint Jacobian (:mod:`multibody.codegen.functions`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from ..equations import EquationsOfMotion, symbol_name
from ..errors import ConstraintError, ConvergenceError

if TYPE_CHECKING:
    from ..codegen.functions import ConstraintFunctions

__all__ = ["ConstraintSolver", "Partition", "CHECK_TOLERANCE", "SOLVE_TOLERANCE"]

#: Given states violating a constraint by more than this are refused.
CHECK_TOLERANCE = 1e-8
#: Newton on the configuration constraints stops below this residual.
SOLVE_TOLERANCE = 1e-12


@dataclass(frozen=True)
class Partition:
    """Which states are dependent: indices into the state vector, in state order.

    Parameters
    ----------
    dependent_q, dependent_u : tuple of int
        The dependent coordinates' and speeds' indices.
    n_q : int
        How many coordinates (the speeds' indices start there).
    n_x : int
        How many states.

    Examples
    --------
    >>> part = Partition(dependent_q=(1, 2), dependent_u=(4, 5), n_q=3, n_x=6)
    >>> part.independent, part.dependent
    ((0, 3), (1, 2, 4, 5))
    """

    dependent_q: tuple[int, ...]
    dependent_u: tuple[int, ...]
    n_q: int
    n_x: int

    @property
    def independent_q(self) -> tuple[int, ...]:
        """The independent coordinates' indices.

        Examples
        --------
        >>> Partition((1, 2), (4, 5), 3, 6).independent_q
        (0,)
        """
        return tuple(i for i in range(self.n_q) if i not in self.dependent_q)

    @property
    def independent_u(self) -> tuple[int, ...]:
        """The independent speeds' indices.

        Examples
        --------
        >>> Partition((1, 2), (4, 5), 3, 6).independent_u
        (3,)
        """
        return tuple(i for i in range(self.n_q, self.n_x) if i not in self.dependent_u)

    @property
    def independent(self) -> tuple[int, ...]:
        """``[q_i, u_i]``: the states of a reduced (linear) model.

        Examples
        --------
        >>> Partition((1, 2), (4, 5), 3, 6).independent
        (0, 3)
        """
        return self.independent_q + self.independent_u

    @property
    def dependent(self) -> tuple[int, ...]:
        """``[q_d, u_d]``: the states solved from the constraints.

        Examples
        --------
        >>> Partition((1, 2), (4, 5), 3, 6).dependent
        (1, 2, 4, 5)
        """
        return self.dependent_q + self.dependent_u


def _short(expr: object, limit: int = 70) -> str:
    text = str(expr)
    return text if len(text) <= limit else text[:limit - 3] + "..."


class ConstraintSolver:
    """The constraints of ``equations``, solved and differentiated numerically.

    Parameters
    ----------
    equations : multibody.equations.EquationsOfMotion
        The equations, with their configuration and velocity constraints.
    functions : multibody.codegen.functions.ConstraintFunctions
        The compiled (or NumPy) residuals and Jacobian.

    Examples
    --------
    Made by :func:`multibody.analysis.compiled.constraint_solver` from a System:
    >>> import numpy as np
    >>> from multibody.models import four_bar
    >>> from multibody.analysis.compiled import constraint_solver
    >>> from multibody.analysis.points import constants_vector
    >>> sys = four_bar()
    >>> solver = constraint_solver(sys)
    >>> p = constants_vector(sys, sys.equations.constants)
    >>> x = np.array([sys.initial_conditions.get(s, 0.0) for s in sys.states])
    >>> r = np.zeros(solver.n_r)             # the specified inputs, at 0
    >>> solver.l, solver.m                  # configuration and velocity constraints
    (2, 2)
    """

    def __init__(self, equations: EquationsOfMotion, functions: ConstraintFunctions) -> None:
        self.equations = equations
        self.functions = functions
        self.l = len(equations.configuration_constraints)
        self.m = len(equations.velocity_constraints)
        self.n_q = len(equations.coordinates)
        self.n_x = len(equations.states)
        self.n_r = len(equations.specifieds)
        index = {s: i for i, s in enumerate(equations.states)}
        named_q, named_u = equations.dependent_coordinates, equations.dependent_speeds
        self._named_q = None if named_q is None else tuple(index[s] for s in named_q)
        self._named_u = None if named_u is None else tuple(index[s] for s in named_u)
        exprs = equations.constraint_expressions()
        self._uses_inputs = any(
            e.has(*equations.specifieds) for e in exprs) if equations.specifieds else False

    # -- names -------------------------------------------------------------------------

    def names(self) -> list[str]:
        """Column names for residuals: ``configuration[0]``, ..., ``velocity[0]``, ...

        Returns
        -------
        list of str
            ``l + m`` names.

        Examples
        --------
        >>> import numpy as np
        >>> from multibody.models import four_bar
        >>> from multibody.analysis.compiled import constraint_solver
        >>> from multibody.analysis.points import constants_vector
        >>> sys = four_bar()
        >>> solver = constraint_solver(sys)
        >>> p = constants_vector(sys, sys.equations.constants)
        >>> x = np.array([sys.initial_conditions.get(s, 0.0) for s in sys.states])
        >>> r = np.zeros(solver.n_r)             # the specified inputs, at 0
        >>> solver.names()
        ['configuration[0]', 'configuration[1]', 'velocity[0]', 'velocity[1]']
        """
        return ([f"configuration[{i}]" for i in range(self.l)]
                + [f"velocity[{i}]" for i in range(self.m)])

    def describe(self, i: int) -> str:
        """Constraint ``i`` in words, with its expression (shortened).

        Parameters
        ----------
        i : int
            The constraint's index, configuration ones first.

        Returns
        -------
        str
            ``'configuration constraint 0 (... = 0)'``, for messages.

        Examples
        --------
        >>> import numpy as np
        >>> from multibody.models import four_bar
        >>> from multibody.analysis.compiled import constraint_solver
        >>> from multibody.analysis.points import constants_vector
        >>> sys = four_bar()
        >>> solver = constraint_solver(sys)
        >>> p = constants_vector(sys, sys.equations.constants)
        >>> x = np.array([sys.initial_conditions.get(s, 0.0) for s in sys.states])
        >>> r = np.zeros(solver.n_r)             # the specified inputs, at 0
        >>> solver.describe(0)
        'configuration constraint 0 (a*cos(q1(t)) + b*cos(q2(t)) - c*cos(q3(t)) - d = 0)'
        """
        exprs = self.equations.constraint_expressions()
        kind = "configuration" if i < self.l else "velocity"
        number = i if i < self.l else i - self.l
        return f"{kind} constraint {number} ({_short(exprs[i])} = 0)"

    @property
    def uses_inputs(self) -> bool:
        """Whether a constraint depends on a specified input (prescribed motion).

        Examples
        --------
        >>> import numpy as np
        >>> from multibody.models import four_bar
        >>> from multibody.analysis.compiled import constraint_solver
        >>> from multibody.analysis.points import constants_vector
        >>> sys = four_bar()
        >>> solver = constraint_solver(sys)
        >>> p = constants_vector(sys, sys.equations.constants)
        >>> x = np.array([sys.initial_conditions.get(s, 0.0) for s in sys.states])
        >>> r = np.zeros(solver.n_r)             # the specified inputs, at 0
        >>> solver.uses_inputs
        False
        """
        return self._uses_inputs

    # -- numbers -----------------------------------------------------------------------

    def residuals(self, t: float, x: np.ndarray, p: np.ndarray, r: np.ndarray) -> np.ndarray:
        """``[f_c; f_v]`` at the point.

        Parameters
        ----------
        t : float
            The time.
        x : numpy.ndarray
            The state vector (``n_x``).
        p : numpy.ndarray
            The constants, in ``equations.constants`` order.
        r : numpy.ndarray
            The specified inputs (``n_r``).

        Returns
        -------
        numpy.ndarray
            ``(l + m,)``: the configuration, then the velocity residuals.

        Examples
        --------
        >>> import numpy as np
        >>> from multibody.models import four_bar
        >>> from multibody.analysis.compiled import constraint_solver
        >>> from multibody.analysis.points import constants_vector
        >>> sys = four_bar()
        >>> solver = constraint_solver(sys)
        >>> p = constants_vector(sys, sys.equations.constants)
        >>> x = np.array([sys.initial_conditions.get(s, 0.0) for s in sys.states])
        >>> r = np.zeros(solver.n_r)             # the specified inputs, at 0
        >>> solver.residuals(0.0, x, p, r).shape
        (4,)
        """
        return self.functions.values(t, x, p, r)

    def residuals_along(self, times: np.ndarray, states: np.ndarray, p: np.ndarray,
                        inputs: Callable[[float, np.ndarray], np.ndarray]) -> np.ndarray:
        """The residuals at every row of a run.

        Parameters
        ----------
        times : numpy.ndarray
            ``(n,)``.
        states : numpy.ndarray
            ``(n, n_x)``.
        p : numpy.ndarray
            The constants, in ``equations.constants`` order.
        inputs : callable
            ``inputs(t, x)`` gives ``r`` (only called if a constraint uses them).

        Returns
        -------
        numpy.ndarray
            Shape ``(len(times), l + m)``.

        Examples
        --------
        >>> import numpy as np
        >>> from multibody.models import four_bar
        >>> from multibody.analysis.compiled import constraint_solver
        >>> from multibody.analysis.points import constants_vector
        >>> sys = four_bar()
        >>> solver = constraint_solver(sys)
        >>> p = constants_vector(sys, sys.equations.constants)
        >>> x = np.array([sys.initial_conditions.get(s, 0.0) for s in sys.states])
        >>> r = np.zeros(solver.n_r)             # the specified inputs, at 0
        >>> solver.residuals_along([0.0, 1.0], np.array([x, x]), p, lambda t, x: r).shape
        (2, 4)
        """
        out = np.empty((len(times), self.l + self.m))
        r0 = np.zeros(self.n_r)
        for i, (t, x) in enumerate(zip(times, states)):
            r = inputs(t, x) if self._uses_inputs else r0
            out[i] = self.functions.values(t, x, p, r)
        return out

    def partition(self, t: float, x: np.ndarray, p: np.ndarray, r: np.ndarray,
                  prefer: Sequence[int] = ()) -> Partition:
        """The dependent states at this point: as named by the method, or chosen.

        ``prefer`` (state indices) are solved for first when choosing
        (Lagrange's method): the states the user did not give, or gave as
        guesses. A state outside ``prefer`` is chosen only when ``prefer`` has
        too few; if the constraints cannot be solved for those in ``prefer``,
        a ConstraintError names them (never a given value moved instead).

        Parameters
        ----------
        t : float
            The time.
        x : numpy.ndarray
            The state vector (``n_x``).
        p : numpy.ndarray
            The constants, in ``equations.constants`` order.
        r : numpy.ndarray
            The specified inputs (``n_r``).
        prefer : sequence of int, default ()
            State indices to solve for first.

        Returns
        -------
        Partition
            The dependent coordinates and speeds.

        Raises
        ------
        ConstraintError
            If the constraints cannot be solved for those in ``prefer`` here.

        Examples
        --------
        >>> import numpy as np
        >>> from multibody.models import four_bar
        >>> from multibody.analysis.compiled import constraint_solver
        >>> from multibody.analysis.points import constants_vector
        >>> sys = four_bar()
        >>> solver = constraint_solver(sys)
        >>> p = constants_vector(sys, sys.equations.constants)
        >>> x = np.array([sys.initial_conditions.get(s, 0.0) for s in sys.states])
        >>> r = np.zeros(solver.n_r)             # the specified inputs, at 0
        >>> solver.partition(0.0, x, p, r).dependent     # q2, q3, u2, u3
        (1, 2, 4, 5)
        """
        if self._named_q is not None and self._named_u is not None:
            return Partition(self._named_q, self._named_u, self.n_q, self.n_x)
        try:
            return self._choose_partition(t, x, p, r, prefer)
        except _Unsolvable as failure:
            raise self._unsolvable(failure.columns, x) from None

    def _unsolvable(self, columns: list, x: np.ndarray) -> ConstraintError:
        states = self.equations.states
        kind = "configuration" if columns and columns[0] < self.n_q else "velocity"
        names = ", ".join(symbol_name(states[i]) for i in columns)
        values = ", ".join(f"{symbol_name(states[i])} = {x[i]:.6g}" for i in columns)
        return ConstraintError(
            f"the {kind} constraints cannot be solved for {names} at this point "
            f"({values}): their Jacobian with respect to {names} is singular there. Give "
            "them starting values nearer a solution (in initial_conditions, or "
            "consistent_initial_conditions(guess=...)), or give them and leave out "
            "other states, which are then solved for")

    def _choose_partition(self, t: float, x: np.ndarray, p: np.ndarray, r: np.ndarray,
                          prefer: Sequence[int]) -> Partition:
        jac = self.functions.jacobian(t, x, p, r)
        coordinates = list(range(self.n_q))
        dq = self._named_q
        if dq is None:
            dq = _choose(jac[:self.l, :self.n_q], coordinates, self.l,
                         [i for i in prefer if i < self.n_q])
        du = self._named_u
        if du is None:
            jv = jac[self.l:, self.n_q:self.n_x]
            speeds = list(range(self.n_q, self.n_x))
            # Lagrange's speeds are the q': the rows that differentiate f_c
            # take the rates of the dependent coordinates, the rest are chosen
            # on what those leave.
            first = [self.n_q + i for i in dq] if self.n_x == 2 * self.n_q else []
            first = first[:min(len(first), self.m)]
            rest = self.m - len(first)
            if rest:
                local = [i - self.n_q for i in first]
                a = jv[:len(first), :][:, local] if first else np.zeros((0, 0))
                schur = jv[len(first):, :]
                if first:
                    schur = schur - jv[len(first):, local] @ np.linalg.lstsq(
                        a, jv[:len(first), :], rcond=None)[0]
                others = [i for i in speeds if i not in first]
                picked = _choose(schur[:, [i - self.n_q for i in others]] if others else
                                 np.zeros((rest, 0)), others, rest,
                                 [i for i in prefer if i in others])
                du = tuple(first) + tuple(picked)
            else:
                du = tuple(first)
        return Partition(tuple(sorted(dq)), tuple(sorted(du)), self.n_q, self.n_x)

    def solve(self, t: float, x: np.ndarray, p: np.ndarray, r: np.ndarray, part: Partition,
              what: str = "the initial conditions") -> np.ndarray:
        """``x`` with its dependent states solved from the constraints.

        The dependent coordinates by Newton from their values in ``x`` (to
        :data:`SOLVE_TOLERANCE`), then the dependent speeds (linear).

        Parameters
        ----------
        t : float
            The time.
        x : numpy.ndarray
            The state vector (``n_x``).
        p : numpy.ndarray
            The constants, in ``equations.constants`` order.
        r : numpy.ndarray
            The specified inputs (``n_r``).
        part : Partition
            Which states to solve for.
        what : str, default 'the initial conditions'
            Where this is, for the messages.

        Returns
        -------
        numpy.ndarray
            A copy of ``x`` with the dependent states solved.

        Raises
        ------
        ConvergenceError
            If Newton does not converge; it names the worst constraint.
        ConstraintError
            If the constraints cannot be solved for the dependent states here
            (their Jacobian is singular).

        Examples
        --------
        >>> import numpy as np
        >>> from multibody.models import four_bar
        >>> from multibody.analysis.compiled import constraint_solver
        >>> from multibody.analysis.points import constants_vector
        >>> sys = four_bar()
        >>> solver = constraint_solver(sys)
        >>> p = constants_vector(sys, sys.equations.constants)
        >>> x = np.array([sys.initial_conditions.get(s, 0.0) for s in sys.states])
        >>> r = np.zeros(solver.n_r)             # the specified inputs, at 0
        >>> solved = solver.solve(0.0, x, p, r, solver.partition(0.0, x, p, r))
        >>> bool(np.abs(solver.residuals(0.0, solved, p, r)).max() < 1e-12)
        True
        """
        x = np.array(x, dtype=float)
        dq, du = list(part.dependent_q), list(part.dependent_u)
        if self.l:
            x = self._newton(t, x, p, r, dq, what)
        if self.m:
            for _ in range(3):  # linear in u: one step, then refinement
                values = self.functions.values(t, x, p, r)[self.l:]
                block = self.functions.jacobian(t, x, p, r)[self.l:, du]
                step = self._solve_block(block, values, du, "velocity", what)
                x[du] -= step
                if np.max(np.abs(step)) <= 4 * np.finfo(float).eps * (1 + np.max(np.abs(x[du]))):
                    break
        return x

    def _solve_block(self, block: np.ndarray, values: np.ndarray, columns: list[int],
                     kind: str, what: str) -> np.ndarray:
        try:
            step = np.linalg.solve(block, values)
        except np.linalg.LinAlgError:
            step = None
        if step is None or not np.all(np.isfinite(step)) or _singular(block):
            names = ", ".join(symbol_name(self.equations.states[i]) for i in columns)
            raise ConstraintError(
                f"the {kind} constraints cannot be solved for {names} at {what}: their "
                f"Jacobian with respect to {names} is singular there (a singular "
                "configuration, or a poor starting point: give a guess near the assembly "
                "you want, sys.consistent_initial_conditions(guess={...}))")
        return step

    def _newton(self, t: float, x: np.ndarray, p: np.ndarray, r: np.ndarray, dq: list[int],
                what: str) -> np.ndarray:
        start = x.copy()
        values = self.functions.values(t, x, p, r)[:self.l]
        norm = np.max(np.abs(values))
        polished = False
        for _ in range(60):
            if norm <= SOLVE_TOLERANCE:
                if polished or norm == 0.0:
                    return x
                polished = True  # one more step: quadratic convergence, to roundoff
            block = self.functions.jacobian(t, x, p, r)[:self.l, dq]
            step = self._solve_block(block, values, dq, "configuration", what)
            # Backtracking: a full Newton step that makes things worse is halved.
            for _ in range(30):
                trial = x.copy()
                trial[dq] -= step
                trial_values = self.functions.values(t, trial, p, r)[:self.l]
                trial_norm = np.max(np.abs(trial_values))
                if np.isfinite(trial_norm) and (trial_norm < norm or (
                        polished and trial_norm <= SOLVE_TOLERANCE)):
                    break
                step = step / 2
            else:
                if polished:
                    return x
                break
            small = np.max(np.abs(step)) <= 4 * np.finfo(float).eps * (1 + np.max(np.abs(x[dq])))
            x, values, norm = trial, trial_values, trial_norm
            if small and norm <= 1e3 * SOLVE_TOLERANCE:
                return x  # at roundoff: as close as doubles get
        worst = int(np.argmax(np.abs(values)))
        names = ", ".join(symbol_name(self.equations.states[i]) for i in dq)
        start_text = ", ".join(f"{symbol_name(self.equations.states[i])} = {start[i]:.6g}"
                               for i in dq)
        raise ConvergenceError(
            f"solving the configuration constraints for {names} at {what} did not converge "
            f"from {start_text}: the {self.describe(worst)} is still off by "
            f"{values[worst]:.3g}. Give a better guess for {names} (e.g. "
            "sys.consistent_initial_conditions(guess={...})), or check that the "
            "independent coordinates admit an assembly", residual=values,
            state={s: float(v) for s, v in zip(self.equations.states, x)})

    def check(self, t: float, x: np.ndarray, p: np.ndarray, r: np.ndarray, given: set,
              what: str = "the initial conditions") -> None:
        """Raise ConstraintError if ``x`` violates a constraint by more than
        :data:`CHECK_TOLERANCE`.

        ``given`` (state indices) are those the user set, named in the message.

        Parameters
        ----------
        t : float
            The time.
        x : numpy.ndarray
            The state vector (``n_x``).
        p : numpy.ndarray
            The constants, in ``equations.constants`` order.
        r : numpy.ndarray
            The specified inputs (``n_r``).
        given : set of int
            The state indices the user set.
        what : str, default 'the initial conditions'
            Where this is, for the message.

        Raises
        ------
        ConstraintError
            Naming the worst constraint and the states it involves.

        Examples
        --------
        >>> import numpy as np
        >>> from multibody.models import four_bar
        >>> from multibody.analysis.compiled import constraint_solver
        >>> from multibody.analysis.points import constants_vector
        >>> sys = four_bar()
        >>> solver = constraint_solver(sys)
        >>> p = constants_vector(sys, sys.equations.constants)
        >>> x = np.array([sys.initial_conditions.get(s, 0.0) for s in sys.states])
        >>> r = np.zeros(solver.n_r)             # the specified inputs, at 0
        >>> solver.check(0.0, x, p, r, set())           # four_bar's start assembles
        """
        values = self.functions.values(t, x, p, r)
        bad = np.flatnonzero(~(np.abs(values) <= CHECK_TOLERANCE))
        if not bad.size:
            return
        i = int(bad[np.argmax(np.abs(values[bad]))])
        jac = self.functions.jacobian(t, x, p, r)[i, :self.n_x]
        involved = [j for j in np.flatnonzero(jac) if j in given] or list(np.flatnonzero(jac))
        names = ", ".join(symbol_name(self.equations.states[j]) for j in involved)
        raise ConstraintError(
            f"the {self.describe(i)} is violated by {what}: its residual is {values[i]:.3g} "
            f"(more than {CHECK_TOLERANCE:g}). It involves {names}. Give values that satisfy it, "
            "or leave the dependent states out to have them solved "
            "(sys.consistent_initial_conditions() returns every state)")

    def tangent(self, t: float, x: np.ndarray, p: np.ndarray, r: np.ndarray, part: Partition
                ) -> tuple[np.ndarray, np.ndarray]:
        """``(dx/dx_i, dx/dr)`` on the constraint manifold at ``x``.

        Shapes ``(n_x, n_i)`` and ``(n_x, n_r)``, ``x_i = [q_i, u_i]`` in
        :attr:`Partition.independent` order.

        Parameters
        ----------
        t : float
            The time.
        x : numpy.ndarray
            The state vector (``n_x``).
        p : numpy.ndarray
            The constants, in ``equations.constants`` order.
        r : numpy.ndarray
            The specified inputs (``n_r``).
        part : Partition
            Which states are independent.

        Returns
        -------
        dx_dxi : numpy.ndarray
            ``(n_x, n_i)``.
        dx_dr : numpy.ndarray
            ``(n_x, n_r)``.

        Examples
        --------
        >>> import numpy as np
        >>> from multibody.models import four_bar
        >>> from multibody.analysis.compiled import constraint_solver
        >>> from multibody.analysis.points import constants_vector
        >>> sys = four_bar()
        >>> solver = constraint_solver(sys)
        >>> p = constants_vector(sys, sys.equations.constants)
        >>> x = np.array([sys.initial_conditions.get(s, 0.0) for s in sys.states])
        >>> r = np.zeros(solver.n_r)             # the specified inputs, at 0
        >>> dx_dxi, dx_dr = solver.tangent(0.0, x, p, r, solver.partition(0.0, x, p, r))
        >>> dx_dxi.shape, dx_dr.shape
        ((6, 2), (6, 1))
        """
        jac = self.functions.jacobian(t, x, p, r)
        n_q, n_x, n_r = self.n_q, self.n_x, self.n_r
        qi, qd = list(part.independent_q), list(part.dependent_q)
        ui, ud = list(part.independent_u), list(part.dependent_u)
        rc = list(range(n_x, n_x + n_r))
        jc, jv = jac[:self.l], jac[self.l:]
        cq = np.zeros((n_q, len(qi)))
        cr = np.zeros((n_q, n_r))
        cq[qi, range(len(qi))] = 1.0
        if qd:
            cq[qd] = -self._lu(jc[:, qd], jc[:, qi], qd, "configuration")
            if n_r:
                cr[qd] = -self._lu(jc[:, qd], jc[:, rc], qd, "configuration")
        tangent = np.zeros((n_x, len(qi) + len(ui)))
        tangent_r = np.zeros((n_x, n_r))
        tangent[:n_q, :len(qi)] = cq
        tangent_r[:n_q] = cr
        tangent[ui, len(qi) + np.arange(len(ui))] = 1.0
        if ud:
            jq = jv[:, :n_q]
            block = jv[:, ud]
            tangent[ud, :len(qi)] = -self._lu(block, jq @ cq, ud, "velocity")
            tangent[ud, len(qi):] = -self._lu(block, jv[:, ui], ud, "velocity")
            if n_r:
                tangent_r[ud] = -self._lu(block, jq @ cr + jv[:, rc], ud, "velocity")
        return tangent, tangent_r

    def _lu(self, block: np.ndarray, rhs: np.ndarray, columns: list[int], kind: str
            ) -> np.ndarray:
        if _singular(block):
            names = ", ".join(symbol_name(self.equations.states[i]) for i in columns)
            raise ConstraintError(
                f"the {kind} constraints do not determine {names} here: their Jacobian "
                f"with respect to {names} is singular at this point")
        return np.linalg.solve(block, rhs)


def _singular(block: np.ndarray) -> bool:
    if block.size == 0:
        return False
    s = np.linalg.svd(block, compute_uv=False)
    return not (s[-1] > 1e-12 * max(s[0], 1e-300)) or not np.isfinite(s[0])


class _Unsolvable(Exception):
    """The constraints cannot be solved for ``columns`` (state indices) at this point."""

    def __init__(self, columns: list):
        super().__init__(columns)
        self.columns = columns


def _best(block: np.ndarray, k: int, scale: float) -> list | None:
    """The ``k`` best conditioned columns of ``block`` (pivoted QR), or None if rank < ``k``."""
    if k == 0:
        return []
    if block.shape[1] < k:
        return None
    _, r, pivots = scipy.linalg.qr(block, pivoting=True, mode="economic")
    diagonal = np.abs(np.diag(r))
    if len(diagonal) >= k and diagonal[k - 1] > 1e-10 * scale:
        return list(pivots[:k])
    return None


def _choose(jac: np.ndarray, columns: list, k: int, prefer: list) -> tuple:
    """``k`` of ``columns`` to solve the constraints ``jac`` for: ``prefer`` first.

    If ``prefer`` has ``k`` or more, the best conditioned ``k`` of them
    (pivoted QR); if fewer, all of them and the rest the best conditioned of
    the others on what they leave. Never a column outside ``prefer`` while
    ``prefer`` could hold them all: those are values the user gave, which
    must not move. Raises :class:`_Unsolvable` with the columns that cannot
    be solved for.
    """
    if k == 0:
        return ()
    position = {c: i for i, c in enumerate(columns)}
    pool = [c for c in columns if c in prefer]
    scale = max(float(np.abs(jac).max()) if jac.size else 0.0, 1e-300)
    if len(pool) >= k:
        sub = jac[:, [position[c] for c in pool]]
        picked = _best(sub, k, max(float(np.abs(sub).max()), 1e-300))
        if picked is None:
            raise _Unsolvable(pool)
        return tuple(sorted(pool[i] for i in picked))
    others = [c for c in columns if c not in pool]
    rest = jac[:, [position[c] for c in others]]
    if pool:
        sub = jac[:, [position[c] for c in pool]]
        if _best(sub, len(pool), scale) is None:
            raise _Unsolvable(pool)
        basis, _ = np.linalg.qr(sub)                 # what the pool's columns span
        rest = rest - basis @ (basis.T @ rest)
    picked = _best(rest, k - len(pool), scale)
    if picked is None:
        raise _Unsolvable(columns)
    return tuple(sorted(pool + [others[i] for i in picked]))
