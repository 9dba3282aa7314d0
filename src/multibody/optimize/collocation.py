"""The collocation schemes: each interval's defects and quadrature, as symbolic blocks.

A problem is cut into *blocks*, each a small set of symbolic equations on a
few local variables, repeated over the nodes (see :class:`Block`):

- an **interval** block ties the points of one interval together (the
  defects of the scheme);
- a **point** block holds what must hold at each collocation point (the
  implicit dynamics ``M(q) u' - f = 0`` where the scheme carries the
  accelerations ``u'`` as variables, the path constraints) and the
  integrand of the objective times its quadrature weight;
- a **final** block holds the objective's terms of the final state.

The dynamics are always collocated in implicit form, ``M(q) u' = f`` and
``q' = k(q, u)``: no scheme inverts ``M``.

================  =====  ==========================================================
method            order  defect on ``[a, b]`` (``h = T dτ``)
================  =====  ==========================================================
backward_euler    1      ``(q_b - q_a)/h = k(b)``, ``M(b)(u_b - u_a)/h = f(b)`` (opty's)
midpoint          2      the same at the mean of ``a`` and ``b`` (opty's midpoint)
trapezoid         2      ``x_b - x_a = h/2 (ẋ_a + ẋ_b)``, ``M u' = f`` at each node
hermite_simpson   4      Simpson's defect and Hermite's midpoint (separated form)
================  =====  ==========================================================

Examples
--------
>>> SCHEMES['hermite_simpson'].order, SCHEMES['backward_euler'].accelerations
(4, False)
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import sympy as sm

__all__ = ["Block", "Dynamics", "PointSymbols", "Scheme", "SCHEMES", "DEFAULT_METHOD"]

DEFAULT_METHOD = "hermite_simpson"


@dataclass(frozen=True)
class Block:
    """Symbolic equations on local variables, evaluated at many instances.

    Parameters
    ----------
    name : str
        A C identifier (the generated functions are ``<name>_eval`` ...).
    variables : tuple of sympy.Symbol
        The local variables (each instance maps them to the problem's variables).
    parameters : tuple of sympy.Symbol
        Numbers that differ per instance (an interval's ``dτ``, a quadrature weight).
    constraints : tuple of sympy.Expr
        The block's constraint functions (their bounds are set by the problem).
    objective : sympy.Expr
        The block's term of the objective.
    """

    name: str
    variables: tuple
    parameters: tuple
    constraints: tuple
    objective: sm.Expr


@dataclass(frozen=True)
class PointSymbols:
    """One collocation point: its states, controls, accelerations and its time.

    ``tau`` is the point's scaled time (a parameter of the block), ``t`` its
    time, ``tau`` times the duration. ``k`` are the values of the known
    inputs given as numbers at the point (parameters of the block: functions
    of time evaluated at the point's time).
    """

    x: tuple
    r: tuple
    a: tuple
    tau: sm.Expr = sm.S.Zero
    t: sm.Expr = sm.S.Zero
    k: tuple = ()

    @classmethod
    def named(cls, label: str, n_x: int, n_r: int, n_a: int,
              duration: sm.Expr = sm.S.One, n_k: int = 0) -> PointSymbols:
        """Real symbols ``x<label>_i``, ``r<label>_j``, ``a<label>_k``, ``tau<label>``
        (and ``k<label>_j``)."""
        def make(kind: str, n: int) -> tuple:
            return tuple(sm.symbols(f"{kind}{label}_0:{n}", real=True)) if n else ()
        tau = sm.Symbol(f"tau{label}", real=True)
        return cls(make("x", n_x), make("r", n_r), make("a", n_a), tau, tau * duration,
                   make("k", n_k))

    @property
    def all(self) -> tuple:
        """States, controls and accelerations, in the order of a point's variables."""
        return self.x + self.r + self.a

    def mean(self, other: PointSymbols) -> PointSymbols:
        """The mean of two points (for the midpoint rule; the known inputs too, as opty's)."""
        half = sm.Rational(1, 2)
        return PointSymbols(tuple(half * (a + b) for a, b in zip(self.x, other.x)),
                            tuple(half * (a + b) for a, b in zip(self.r, other.r)), (),
                            half * (self.tau + other.tau), half * (self.t + other.t),
                            tuple(half * (a + b) for a, b in zip(self.k, other.k)))


@dataclass(frozen=True)
class Dynamics:
    """The implicit equations of motion as functions of one point.

    ``kinematics(point)`` gives ``k`` of ``q' = k``; ``mass(point)`` and
    ``forcing(point)`` give ``M`` (row-major rows) and ``f`` of ``M u' = f``;
    ``integrand(point)`` the objective's integrand (0 if none).
    """

    n_q: int
    n_u: int
    kinematics: Callable[[PointSymbols], list]
    mass: Callable[[PointSymbols], list]
    forcing: Callable[[PointSymbols], list]
    integrand: Callable[[PointSymbols], sm.Expr]

    def residual(self, point: PointSymbols, qdot: Sequence, udot: Sequence) -> list:
        """``q' - k`` then ``M u' - f`` at a point whose rates are ``qdot``, ``udot``."""
        kin = self.kinematics(point)
        mass, forcing = self.mass(point), self.forcing(point)
        out = [qd - k for qd, k in zip(qdot, kin)]
        out += [sum((m * a for m, a in zip(row, udot)), sm.S.Zero) - f
                for row, f in zip(mass, forcing)]
        return out

    def rates(self, point: PointSymbols) -> list:
        """``ẋ = (k(x, r), u')`` at a point that carries its accelerations (and λ after)."""
        return list(self.kinematics(point)) + list(point.a[:self.n_u])


@dataclass(frozen=True)
class Scheme:
    """A collocation method: its interval block and the points it needs.

    ``midpoints``: whether each interval has a point of its own in the
    middle (Hermite–Simpson); ``accelerations``: whether the points carry
    ``u'`` as variables, with ``M u' = f`` as a point constraint.
    """

    name: str
    order: int
    midpoints: bool
    accelerations: bool
    defects: Callable[[Dynamics, list, sm.Expr], tuple[list, sm.Expr]]

    @property
    def points_per_interval(self) -> int:
        """How many points an interval block reads (2, or 3 with a midpoint)."""
        return 3 if self.midpoints else 2

    def weights(self, n_nodes: int, dtau: float) -> list[float]:
        """The quadrature weight of each point's integrand (in units of τ)."""
        if self.name == "trapezoid":
            return [dtau / 2 if i in (0, n_nodes - 1) else dtau for i in range(n_nodes)]
        if self.name == "hermite_simpson":
            n_points = 2 * n_nodes - 1
            return [dtau / 6 if i in (0, n_points - 1) else
                    (4 * dtau / 6 if i % 2 else 2 * dtau / 6) for i in range(n_points)]
        if self.name == "backward_euler":
            return [0.0] + [dtau] * (n_nodes - 1)
        return [0.0] * n_nodes   # midpoint: its integrand is on the interval


def _backward_euler(dyn: Dynamics, points: list, h: sm.Expr) -> tuple[list, sm.Expr]:
    a, b = points
    rates = [(xb - xa) / h for xa, xb in zip(a.x, b.x)]
    defect = dyn.residual(b, rates[:dyn.n_q], rates[dyn.n_q:])
    return defect, sm.S.Zero


def _midpoint(dyn: Dynamics, points: list, h: sm.Expr) -> tuple[list, sm.Expr]:
    a, b = points
    mid = a.mean(b)
    rates = [(xb - xa) / h for xa, xb in zip(a.x, b.x)]
    defect = dyn.residual(mid, rates[:dyn.n_q], rates[dyn.n_q:])
    return defect, h * dyn.integrand(mid)


def _trapezoid(dyn: Dynamics, points: list, h: sm.Expr) -> tuple[list, sm.Expr]:
    a, b = points
    fa, fb = dyn.rates(a), dyn.rates(b)
    defect = [xb - xa - h / 2 * (da + db) for xa, xb, da, db in zip(a.x, b.x, fa, fb)]
    return defect, sm.S.Zero


def _hermite_simpson(dyn: Dynamics, points: list, h: sm.Expr) -> tuple[list, sm.Expr]:
    a, m, b = points
    fa, fm, fb = dyn.rates(a), dyn.rates(m), dyn.rates(b)
    hermite = [xm - (xa + xb) / 2 - h / 8 * (da - db)
               for xa, xm, xb, da, db in zip(a.x, m.x, b.x, fa, fb)]
    simpson = [xb - xa - h / 6 * (da + 4 * dm + db)
               for xa, xb, da, dm, db in zip(a.x, b.x, fa, fm, fb)]
    return hermite + simpson, sm.S.Zero


#: The methods by name.
SCHEMES: dict[str, Scheme] = {
    "backward_euler": Scheme("backward_euler", 1, False, False, _backward_euler),
    "midpoint": Scheme("midpoint", 2, False, False, _midpoint),
    "trapezoid": Scheme("trapezoid", 2, False, True, _trapezoid),
    "hermite_simpson": Scheme("hermite_simpson", 4, True, True, _hermite_simpson),
}
