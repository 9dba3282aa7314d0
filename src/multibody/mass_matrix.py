"""A mass matrix singular everywhere is found when the System is made, naming the speeds.

A speed that moves no mass (a point with velocity ``u2 N.y`` but no
particle there, a body with no inertia about the axis it turns) leaves a
zero row and column in ``M``: the equations cannot be solved for ``u2'``
at any state, and integrating would fail at the first step with "the state
derivative is not finite". :func:`check_mass_matrix` looks for that when
the :class:`~multibody.System` is made: structurally (a row of exact zeros:
free), and, for models small enough to evaluate in a few milliseconds, at
two random states with random positive constants (a rank lost at generic
values is lost everywhere, since the cells are analytic in them): the
speeds in the null space are named.
"""

from __future__ import annotations

import numpy as np
import sympy as sm

from .equations import EquationsOfMotion, symbol_name
from .errors import ModelError

__all__ = ["check_mass_matrix", "singular_unknowns"]

#: Expression nodes (program and mass matrix) up to which ``M`` is evaluated at
#: random states (1 to 2 ms; benchmarks/mass_matrix_check.py); bigger models get the
#: structural check only.
NUMERIC_NODES = 1000


def _unknown_names(eom: EquationsOfMotion) -> list[str]:
    return [symbol_name(u) for u in eom.speeds] + [
        f"the multiplier lambda{j}" for j in range(eom.n_extra)]


def _nodes_within(expressions, limit: int) -> bool:
    count = 0
    for expression in expressions:
        for _ in sm.preorder_traversal(expression):
            count += 1
            if count > limit:
                return False
    return True


def _at_random_state(eom: EquationsOfMotion, seed: int) -> np.ndarray | None:
    """``M`` at random states, inputs, time and positive constants; None if not finite real."""
    rng = np.random.default_rng(seed)
    values = {s: sm.Float(rng.uniform(0.5, 1.5))
              for s in (*eom.states, *eom.specifieds, *eom.constants)}
    values[eom.time] = sm.Float(rng.uniform(0.5, 1.5))
    try:
        for symbol, expression in eom.program:
            values[symbol] = expression.xreplace(values)
        M = np.array(eom.mass_matrix.xreplace(values).evalf(), dtype=complex)
    except (TypeError, ValueError, ZeroDivisionError):
        return None
    if not np.all(np.isfinite(M)) or np.abs(M.imag).max(initial=0.0) > 0:
        return None
    return M.real


def singular_unknowns(eom: EquationsOfMotion) -> tuple[list[str], bool]:
    """The dynamic unknowns (speeds, multipliers) ``M`` gives no inertia, and whether alone.

    Returns
    -------
    names : list of str
        Empty if ``M`` is (or may be) regular.
    alone : bool
        True if each named one has a zero row and column of its own; False if
        only a combination of them moves no mass (found numerically).

    Examples
    --------
    >>> import sympy as sm, sympy.physics.mechanics as me
    >>> from multibody.formulation import equations_of_motion
    >>> q1, q2, u1, u2 = me.dynamicsymbols('q1 q2 u1 u2')
    >>> N = me.ReferenceFrame('N'); O = me.Point('O'); O.set_vel(N, 0)
    >>> P = O.locatenew('P', q1 * N.x + q2 * N.y); P.set_vel(N, u1 * N.x + u2 * N.y)
    >>> kane = me.KanesMethod(N, [q1, q2], [u1, u2], kd_eqs=[q1.diff() - u1, q2.diff() - u2])
    >>> _ = kane.kanes_equations([], [(P, -q1 * N.x)])
    >>> singular_unknowns(equations_of_motion(kane))
    (['u1', 'u2'], True)
    """
    M = eom.mass_matrix
    n = M.shape[0]
    names = _unknown_names(eom)
    if n == 0 or sm.eye(n) == M:    # the identity (the articulated path's): regular
        return [], True
    flat = M.flat()                 # one list: M[i, j] costs microseconds each
    zero = [i for i in range(n) if all(flat[i * n + j] == 0 for j in range(n))
            and all(flat[j * n + i] == 0 for j in range(n))]
    if zero:
        return [names[i] for i in zero], True
    expressions = [e for _, e in eom.program] + flat
    if not _nodes_within(expressions, NUMERIC_NODES):
        return [], True
    null = None
    for seed in (1, 2):    # singular at both: not an unlucky point
        values = _at_random_state(eom, seed)
        if values is None:
            return [], True
        _, s, vh = np.linalg.svd(values)
        small = s <= 1e-11 * s[0]
        if not small.any():
            return [], True
        null = vh[small]
    assert null is not None     # the loop returned, or found it at both seeds
    weight = np.abs(null).max(axis=0)
    return [names[i] for i in np.flatnonzero(weight > 1e-6 * weight.max())], False


def check_mass_matrix(eom: EquationsOfMotion) -> None:
    """ModelError naming the speeds with no inertia, if ``M`` is singular at every state.

    Raises
    ------
    ModelError
        If a speed's row and column of ``M`` are zero, or ``M`` is singular at
        random states and constants.
    """
    names, alone = singular_unknowns(eom)
    if not names:
        return
    listed = ", ".join(names)
    if alone:
        raise ModelError(
            f"the mass matrix is singular: {listed} {'has' if len(names) == 1 else 'have'} "
            "no inertia (its row and column of M are zero: no body with a mass or an inertia "
            "moves with it), so its derivative cannot be solved for at any state. Give the "
            "point that moves with it a Particle with a mass (or its body an inertia), or "
            "remove the speed")
    raise ModelError(
        f"the mass matrix is singular at random states and constants: a combination of "
        f"{listed} moves no mass or inertia, so their derivatives cannot be solved for. "
        "Check the bodies' masses and inertias and the speeds' definitions")
