"""An optimal control problem: its variables, bounds, constraint layout and objective.

:func:`optimal_control` checks what it is given against the model, cuts the
problem into the blocks of :mod:`.collocation`, has them compiled
(:mod:`.c_problem`) and lays them out over the nodes. The variables are,
point after point (the nodes, and Hermite–Simpson's midpoints between),
the states, the controls and, for the schemes that carry them, the
accelerations ``u'``; then the free constants and a free duration ``T``.
Time is scaled, ``t = τ T`` with ``τ`` in ``[0, 1]``, so a free duration is
one more variable.

Examples
--------
>>> import sympy as sm
>>> import sympy.physics.mechanics as me
>>> from multibody import System
>>> x, v, F = me.dynamicsymbols('x v F')
>>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
>>> P.set_vel(N, v * N.x)
>>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
>>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
>>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
>>> result = problem.solve(solver='scipy')
>>> round(result.objective, 6)   # 12 D²/T³ = 12: trapezoid and Hermite-Simpson are exact here
12.0
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import sympy as sm
from sympy.core.function import AppliedUndef

from ..tabulated import Tabulated
from .c_problem import CompiledBlocks, compile_blocks, sparsity
from .collocation import DEFAULT_METHOD, SCHEMES, Block, Dynamics, PointSymbols

if TYPE_CHECKING:
    from .results import OptimalControlResult

__all__ = ["OptimalControlProblem", "optimal_control", "OptimizeInputError"]

Bound = tuple[float, float]


class OptimizeInputError(ValueError):
    """An optimal control problem was asked for with input that cannot be right.

    Examples
    --------
    >>> from multibody.models import mass_spring_damper
    >>> sys = mass_spring_damper()
    >>> optimal_control(sys, {'F': (-1, 1)}, 1.0, 1, 'time')
    Traceback (most recent call last):
    ...
    multibody.optimize.problem.OptimizeInputError: nodes must be an integer >= 2, not 1
    """


@dataclass(frozen=True)
class _KnownColumn:
    """Value ``column`` of ``width`` of a known input's function ``f(x, t)`` (``key`` in
    ``system.specifieds``) that did not trace: a function of time, evaluated at the points."""

    function: Callable
    column: int
    width: int
    key: Any

    def __call__(self, x: Any, t: float) -> float:
        return float(np.asarray(self.function(x, t), dtype=float).reshape(-1)[self.column])


def _bound(value: Any, what: str) -> Bound:
    """``(lo, hi)`` of a number (both ends) or a pair (None for unbounded)."""
    if isinstance(value, (tuple, list)) and len(value) == 2:
        lo = -math.inf if value[0] is None else float(value[0])
        hi = math.inf if value[1] is None else float(value[1])
    else:
        try:
            lo = hi = float(value)
        except (TypeError, ValueError):
            raise OptimizeInputError(f"{what} must be a number or a pair (lo, hi), "
                                     f"not {value!r}") from None
    if math.isnan(lo) or math.isnan(hi):
        raise OptimizeInputError(f"{what} is not a number: {value!r}")
    if lo > hi:
        raise OptimizeInputError(f"{what} ({lo}, {hi}) is empty: lo must be <= hi")
    return lo, hi


def _meet(a: Bound, b: Bound, what: str) -> Bound:
    lo, hi = max(a[0], b[0]), min(a[1], b[1])
    if lo > hi:
        raise OptimizeInputError(f"{what}: {a} contradicts the bounds {b}")
    return lo, hi


def _relation(expr: Any, what: str) -> tuple[sm.Expr, Bound]:
    """A path constraint as ``(g, (lo, hi))`` with ``lo <= g <= hi``."""
    if isinstance(expr, tuple) and len(expr) == 3:
        return sm.sympify(expr[0]), _bound(expr[1:], what)
    if isinstance(expr, (sm.LessThan, sm.StrictLessThan)):
        return expr.lhs - expr.rhs, (-math.inf, 0.0)
    if isinstance(expr, (sm.GreaterThan, sm.StrictGreaterThan)):
        return expr.lhs - expr.rhs, (0.0, math.inf)
    if isinstance(expr, sm.Equality):
        return expr.lhs - expr.rhs, (0.0, 0.0)
    raise OptimizeInputError(f"{what} must be a SymPy inequality (g <= b, g >= b), an "
                             f"equality or (g, lo, hi), not {expr!r}")


class OptimalControlProblem:
    """A direct collocation problem on a system's equations of motion.

    Made by :func:`optimal_control`, which takes the same parameters. The
    nonlinear program's functions are :meth:`objective`, :meth:`gradient`,
    :meth:`constraints`, :meth:`jacobian` and :meth:`hessian` of the
    variable vector; :meth:`solve` hands them to IPOPT (or SciPy).

    Parameters
    ----------
    system : multibody.System
        The model (see :func:`optimal_control`).
    controls : dict or sequence
        The specified symbols to find, ``{F: (lo, hi)}``, or a sequence of them.
    duration : float or (float, float)
        The duration, or its bounds for a free duration.
    nodes : int
        How many nodes (including both ends), at least 2.
    objective : sympy expression or 'time'
        What to minimize (see :func:`optimal_control`).
    initial, final : dict, optional
        ``{state: value}`` or ``{state: (lo, hi)}`` at the ends.
    bounds : dict, optional
        ``{state or control: (lo, hi)}`` over the whole motion.
    path_constraints : iterable, optional
        Constraints that must hold at every collocation point.
    free_constants : dict, optional
        ``{constant: (lo, hi)}``: constants to find too.
    method : str, optional
        The collocation scheme; default ``'hermite_simpson'``.

    Raises
    ------
    OptimizeInputError
        For an unknown ``method``, ``nodes`` that is not an integer >= 2,
        and the bad input :func:`optimal_control` lists.
    NotImplementedError
        For equations with Lagrange multipliers and a scheme that does not
        carry the accelerations.

    Examples
    --------
    >>> import sympy as sm, sympy.physics.mechanics as me
    >>> from multibody import System
    >>> from multibody.optimize import optimal_control
    >>> x, v, F = me.dynamicsymbols('x v F')
    >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
    >>> P.set_vel(N, v * N.x)
    >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
    >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
    >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
    ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
    ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
    >>> problem.nodes, problem.n_variables
    (11, 84)
    """

    def __init__(self, system: Any, controls: Mapping | Sequence, duration: float | Bound,
                 nodes: int, objective: Any, initial: Mapping | None = None,
                 final: Mapping | None = None, bounds: Mapping | None = None,
                 path_constraints: Iterable | None = None,
                 free_constants: Mapping | None = None, method: str | None = None) -> None:
        self.system = system
        eom = system.equations
        self.equations = eom
        self.method = DEFAULT_METHOD if method is None else method
        if self.method not in SCHEMES:
            raise OptimizeInputError(f"unknown method {self.method!r}: choose one of "
                                     f"{', '.join(SCHEMES)}")
        self.scheme = SCHEMES[self.method]
        if isinstance(nodes, bool) or not isinstance(nodes, (int, np.integer)) or nodes < 2:
            raise OptimizeInputError(f"nodes must be an integer >= 2, not {nodes!r}")
        self.nodes = int(nodes)
        if eom.n_extra and not self.scheme.accelerations:
            raise NotImplementedError(
                f"{self.method} does not take equations with Lagrange multipliers (Lagrange's "
                "method with constraints): use 'hermite_simpson' or 'trapezoid' (they carry "
                "u' and the multipliers as variables), or form the equations with Kane's method")
        self.states = tuple(eom.states)
        self.n_q, self.n_u = len(eom.coordinates), len(eom.speeds)
        self._check_controls(controls)
        self._check_duration(duration)
        self._known_values()
        self._check_constants(free_constants or {})
        self._build_dynamics()
        self._parse_objective(objective)
        self._parse_path(path_constraints or ())
        self._variable_bounds(initial or {}, final or {}, bounds or {})
        self._blocks()
        self.compiled: CompiledBlocks = compile_blocks(self.blocks, self.plain_constants)
        self._layout()

    # --- checking what was given ---------------------------------------------------

    def _check_controls(self, controls: Mapping | Sequence) -> None:
        eom = self.equations
        specifieds = list(eom.specifieds)
        items = controls.items() if isinstance(controls, Mapping) else \
            [(c, (None, None)) for c in controls]
        self.controls: tuple = ()
        self.control_bounds: list[Bound] = []
        for symbol, bound in items:
            if symbol not in specifieds:
                known = ", ".join(map(str, specifieds)) or "none"
                raise OptimizeInputError(
                    f"the control {symbol} is not a specified input of the model "
                    f"(its specifieds: {known})")
            self.controls += (symbol,)
            self.control_bounds.append(_bound(bound, f"the bounds of the control {symbol}"))
        if not self.controls:
            raise OptimizeInputError("give at least one control (a specified symbol)")
        given = self._given_inputs()
        self.known_inputs: dict = {}
        #: The known inputs given as functions of time that do not trace (tables, np.interp):
        #: ``{symbol: _KnownColumn}``, evaluated at the points' times (opty's
        #: known_trajectory_map), and ``{key: function}`` as the system has them.
        self.known_functions: dict = {}
        self._known_columns: dict = {}
        for s in specifieds:
            if s in self.controls:
                continue
            value = given.get(s, 0.0)
            if isinstance(value, _KnownColumn):
                self._known_columns[s] = value
                if isinstance(value.key, tuple) and set(value.key) & set(self.controls):
                    # One function for a control and known inputs: the known ones alone.
                    self.known_functions[s] = value
                else:
                    self.known_functions[value.key] = value.function
                continue
            if isinstance(value, sm.Basic):
                self.known_inputs[s] = value     # an expression of time, states, constants
                continue
            try:
                self.known_inputs[s] = float(value)
            except (TypeError, ValueError):
                raise OptimizeInputError(
                    f"the specified {s} is not a control, so it must be a number, a SymPy "
                    f"expression (of time, the states and constants) or a function f(x, t) in "
                    f"system.specifieds (of plain NumPy math, or of time alone), not "
                    f"{value!r}") from None

    def _given_inputs(self) -> dict:
        """``system.specifieds`` one symbol at a time, functions traced into expressions.

        A tuple key (``{(F, G): ...}``) is split; a function ``f(x, t)`` is
        traced (:func:`multibody.tracing.trace_callable`); one that does not
        trace (a table, ``np.interp``, a branch on ``t``), and a
        :class:`~multibody.tabulated.Tabulated`, is kept as a function of time,
        evaluated at the points' times (checked in :meth:`_known_values`).
        """
        from ..tracing import trace_callable

        eom = self.equations
        given: dict = {}
        for key, value in self.system.specifieds.items():
            symbols = tuple(key) if isinstance(key, tuple) else (key,)
            if callable(value) and not isinstance(value, sm.Basic):
                traced = None if isinstance(value, Tabulated) else \
                    trace_callable(value, tuple(eom.states), eom.time, len(symbols))
                if traced is None:
                    given.update((s, _KnownColumn(value, j, len(symbols), key))
                                 for j, s in enumerate(symbols))
                    continue
                values: list = list(traced)
            elif len(symbols) > 1:
                values = list(np.broadcast_to(np.asarray(value, dtype=object), len(symbols)))
            else:
                values = [value]
            given.update(zip(symbols, values))
        return given

    def _check_duration(self, duration: float | Bound) -> None:
        if isinstance(duration, (tuple, list)):
            lo, hi = _bound(duration, "the duration")
            if not (0 < lo < hi < math.inf):
                raise OptimizeInputError(
                    f"a free duration needs finite bounds 0 < lo < hi, not {duration!r}")
            self.duration_bounds: Bound | None = (lo, hi)
            self.duration = 0.5 * (lo + hi)
        else:
            try:
                value = float(duration)
            except (TypeError, ValueError):
                raise OptimizeInputError(f"duration must be a number or (lo, hi), not "
                                         f"{duration!r}") from None
            if not (0 < value < math.inf):
                raise OptimizeInputError(f"the duration must be positive and finite, "
                                         f"not {duration!r}")
            self.duration_bounds = None
            self.duration = value

    def _known_values(self) -> None:
        """The known inputs given as functions of time, at every point's time: ``(points, k)``.

        Each is called at the points' times with three different states (zero,
        and large ones of both signs); a function whose values differ depends on
        the states, which a known input evaluated before the solve cannot
        (refused, by name).
        """
        self._plain_k = tuple(sm.Symbol(f"known_{j}", real=True)
                              for j in range(len(self._known_columns)))
        self._known_table = np.zeros((self.n_points, len(self._known_columns)))
        if not self._known_columns:
            return
        names = ", ".join(str(s) for s in self._known_columns)
        if self.free_duration:
            raise OptimizeInputError(
                f"the known input {names} is a function f(x, t) that cannot be traced into "
                "expressions, so it is evaluated at the collocation points' times, which a "
                "free duration leaves unknown: fix the duration, or give the input as a "
                "SymPy expression of time and the states")
        times = self.tau * self.duration
        n_x = len(self.states)
        spread = 10 * np.random.default_rng(0).normal(size=n_x)
        probes = (np.zeros(n_x), spread, -spread)
        for j, (symbol, known) in enumerate(self._known_columns.items()):
            columns = []
            for x in probes:
                try:
                    rows = [np.asarray(known.function(x.copy(), float(t)), dtype=float)
                            .reshape(-1) for t in times]
                except Exception as error:
                    raise OptimizeInputError(
                        f"the known input {known.key} failed when called as f(x, t) at the "
                        f"collocation points' times: {error!r}") from error
                if any(r.size != known.width for r in rows):
                    raise OptimizeInputError(
                        f"the known input {known.key} returned {rows[0].size} value(s), not "
                        f"{known.width}")
                columns.append(np.array([r[known.column] for r in rows]))
            if not np.isfinite(columns[0]).all():
                raise OptimizeInputError(f"the known input {symbol} is not finite at some "
                                         "collocation points' times")
            if not all(np.array_equal(columns[0], c) for c in columns[1:]):
                raise OptimizeInputError(
                    f"the known input {symbol} is a function f(x, t) that cannot be traced "
                    "into expressions and depends on the states (its values change with x): "
                    "give it as a SymPy expression of time and the states, or, for a "
                    "function of time alone (a table, np.interp of t), one that ignores x")
            self._known_table[:, j] = columns[0]

    @property
    def free_duration(self) -> bool:
        """Whether the duration is a variable.

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> from multibody import System
        >>> from multibody.optimize import optimal_control
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
        >>> P.set_vel(N, v * N.x)
        >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
        >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
        ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
        ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
        >>> problem.free_duration
        False
        """
        return self.duration_bounds is not None

    def _check_constants(self, free_constants: Mapping) -> None:
        eom = self.equations
        constants = list(eom.constants)
        self.free_constants: tuple = ()
        self.constant_bounds: list[Bound] = []
        for symbol, bound in free_constants.items():
            if symbol not in constants:
                raise OptimizeInputError(f"the free constant {symbol} is not a constant of "
                                         f"the model ({', '.join(map(str, constants))})")
            self.free_constants += (symbol,)
            self.constant_bounds.append(_bound(bound, f"the bounds of the constant {symbol}"))
        values = self.system.constants
        missing = [c for c in constants if c not in self.free_constants and c not in values]
        if missing:
            raise OptimizeInputError(
                f"the constants {', '.join(map(str, missing))} have no value: give them in "
                "system.constants or make them free_constants")
        self.constant_values = np.array([0.0 if c in self.free_constants else float(values[c])
                                         for c in constants])

    # --- the symbolic problem -------------------------------------------------------

    def _build_dynamics(self) -> None:
        eom = self.equations
        plain = eom.plain_symbols
        exprs = eom.plain()
        inline: dict = {}
        if eom.program:
            for symbol, expr in eom.plain_program():
                inline[symbol] = expr.xreplace(inline)
            exprs = [e.xreplace(inline) for e in exprs]
        # Constrained systems: M u' = f holds the velocity constraints' time
        # derivatives, so the constraints themselves are imposed at the start only
        # (imposed at every node as well they would over-determine the motion).
        n_exprs = len(exprs)
        constraints = [eom.to_plain(c) for c in eom.constraint_expressions()]
        if eom.program and constraints:
            constraints = [c.xreplace(inline) for c in constraints]
        exprs = exprs + constraints
        r_plain = dict(zip(eom.specifieds, plain["r"]))
        known = {r_plain[s]: self._known_plain(s, v) for s, v in self.known_inputs.items()}
        known.update(zip((r_plain[s] for s in self._known_columns), self._plain_k))
        exprs = [sm.sympify(e).xreplace(known) for e in exprs]
        self._constraints = exprs[n_exprs:]
        exprs = exprs[:n_exprs]
        self.plain_constants = tuple(plain["p"])
        self._plain_t = plain["t"]
        self._plain_x = tuple(plain["x"])
        self._plain_r = tuple(r_plain[c] for c in self.controls)
        p_plain = dict(zip(eom.constants, plain["p"]))
        self._plain_free = tuple(p_plain[c] for c in self.free_constants)
        # M is square in the dynamic unknowns [u', λ] (λ: Lagrange multipliers).
        n_q, n_m = self.n_q, self.n_u + eom.n_extra
        kin = exprs[:n_q]
        mass = [exprs[n_q + i * n_m:n_q + (i + 1) * n_m] for i in range(n_m)]
        forcing = exprs[n_q + n_m * n_m:]
        self._kin, self._mass, self._forcing = kin, mass, forcing

    def _known_plain(self, symbol: sm.Expr, value: Any) -> sm.Expr:
        """A known (non-control) input in the plain symbols, checked."""
        if not isinstance(value, sm.Basic):
            return sm.Float(value)
        eom = self.equations
        plain = eom.to_plain(value)
        allowed = set(eom.plain_symbols["x"]) | set(eom.plain_symbols["p"]) | \
            {eom.plain_symbols["t"]}
        unknown = plain.free_symbols - allowed
        if unknown or plain.atoms(AppliedUndef):
            what = ", ".join(sorted(map(str, unknown | plain.atoms(AppliedUndef))))
            raise OptimizeInputError(
                f"the known input {symbol} = {value} uses {what}: only time, the states and "
                "the model's constants may appear in it")
        return plain

    def _local(self, point: PointSymbols) -> dict:
        rule = dict(zip(self._plain_x, point.x))
        rule.update(zip(self._plain_r, point.r))
        rule.update(zip(self._plain_k, point.k))
        rule[self._plain_t] = point.t
        return rule

    def _dynamics(self) -> Dynamics:
        def at(exprs: list) -> Any:
            return lambda point: [sm.sympify(e).xreplace(self._local(point)) for e in exprs]

        return Dynamics(self.n_q, self.n_u, at(self._kin),
                        lambda point: [at(row)(point) for row in self._mass], at(self._forcing),
                        lambda point: self._integrand.xreplace(self._local(point)))

    def _plain(self, expr: sm.Expr, what: str, final: bool) -> sm.Expr:
        """``expr`` in the plain symbols, checked to use only the model's symbols."""
        eom = self.equations
        expr = sm.sympify(expr)
        allowed_functions = set(self.states) | set(self.controls)
        for f in expr.atoms(AppliedUndef, sm.Derivative):
            if f in allowed_functions:
                continue
            if isinstance(f, sm.Derivative) and f in set(self.states):
                continue
            raise OptimizeInputError(
                f"the {what} contains {f}, which is neither a state nor a control of the model")
        plain = eom.to_plain(expr)
        allowed = set(self._plain_x) | set(self._plain_r) | set(self.plain_constants) | \
            {self._plain_t}
        unknown = plain.free_symbols - allowed
        if unknown:
            raise OptimizeInputError(
                f"the {what} contains {', '.join(sorted(map(str, unknown)))}, which the model "
                "lacks (its constants: " + ", ".join(map(str, eom.constants)) + ")")
        if final and (set(self._plain_r) & plain.free_symbols):
            raise OptimizeInputError(f"the {what} (a term of the final state) may not "
                                     "contain the controls")
        return plain

    def _parse_objective(self, objective: Any) -> None:
        self._T = sm.Symbol("T_f", real=True, positive=True)
        eom = self.equations
        integrand: sm.Expr = sm.S.Zero
        mayer: sm.Expr = sm.S.Zero
        if isinstance(objective, str):
            if objective != "time":
                raise OptimizeInputError(f"the objective {objective!r} is not 'time' nor a "
                                         "SymPy expression")
            mayer = self._T
        else:
            try:
                objective = sm.sympify(objective)
            except (sm.SympifyError, TypeError):
                raise OptimizeInputError(f"the objective must be a SymPy expression, an "
                                         f"Integral or 'time', not {objective!r}") from None
            for term in sm.Add.make_args(sm.expand(objective, deep=False, mul=True,
                                                   multinomial=False, power_exp=False,
                                                   power_base=False, log=False)):
                integrals = term.atoms(sm.Integral)
                if not integrals:
                    mayer += term
                    continue
                if len(integrals) > 1:
                    raise OptimizeInputError(f"the objective's term {term} is not a multiple "
                                             "of one Integral")
                (integral,) = integrals
                placeholder = sm.Dummy("integral")
                coefficient = sm.diff(term.xreplace({integral: placeholder}), placeholder)
                if coefficient.has(placeholder, sm.Integral, *self.states, *self.controls):
                    raise OptimizeInputError(f"the objective's term {term} is not a constant "
                                             "multiple of one Integral")
                limits = integral.limits
                if len(limits) != 1 or limits[0][0] != eom.time or len(limits[0]) not in (1, 3):
                    raise OptimizeInputError(
                        f"{integral} must be an integral over time {eom.time} (indefinite, or "
                        "from 0 to the duration)")
                if len(limits[0]) == 3 and not (
                        limits[0][1] == 0 and not self.free_duration
                        and sm.Float(limits[0][2]) == sm.Float(self.duration)):
                    raise OptimizeInputError(
                        f"{integral} must run over the whole motion: give it without limits "
                        "(Integral(g, t)), or from 0 to the (fixed) duration")
                integrand += coefficient * integral.function
            if not objective.free_symbols and not objective.atoms(AppliedUndef):
                raise OptimizeInputError(f"the objective {objective} is a constant")
        self._integrand = self._plain(integrand, "objective's integrand", final=False)
        self._mayer = self._T if mayer == self._T else \
            self._plain(mayer, "objective's final term", final=True)
        if self._T in self._mayer.free_symbols and not self.free_duration:
            raise OptimizeInputError("a minimum-time objective needs a free duration: give "
                                     "duration=(lo, hi)")

    def _parse_path(self, path: Iterable) -> None:
        self._path: list[sm.Expr] = []
        self.path_bounds: list[Bound] = []
        for item in path:
            g, bound = _relation(item, "a path constraint")
            self._path.append(self._plain(g, "path constraint", final=False))
            self.path_bounds.append(bound)

    def _variable_bounds(self, initial: Mapping, final: Mapping, bounds: Mapping) -> None:
        states = list(self.states)
        n = len(states)
        self.state_bounds: list[Bound] = [(-math.inf, math.inf)] * n
        for symbol, bound in bounds.items():
            if symbol in self.controls:
                i = self.controls.index(symbol)
                self.control_bounds[i] = _meet(self.control_bounds[i],
                                               _bound(bound, f"the bounds of {symbol}"),
                                               f"the bounds of {symbol}")
                continue
            if symbol not in states:
                raise OptimizeInputError(f"bounds: {symbol} is neither a state nor a control "
                                         "of the model")
            self.state_bounds[states.index(symbol)] = _bound(bound, f"the bounds of {symbol}")
        self.initial_bounds = list(self.state_bounds)
        self.final_bounds = list(self.state_bounds)
        for name, ends, target in (("initial", initial, self.initial_bounds),
                                   ("final", final, self.final_bounds)):
            for symbol, value in ends.items():
                if symbol not in states:
                    raise OptimizeInputError(f"{name}: {symbol} is not a state of the model "
                                             f"({', '.join(map(str, states))})")
                i = states.index(symbol)
                target[i] = _meet(_bound(value, f"the {name} value of {symbol}"),
                                  self.state_bounds[i], f"the {name} value of {symbol}")

    def _blocks(self) -> None:
        scheme = self.scheme
        n_x, n_r = len(self.states), len(self.controls)
        # The points of the schemes that carry u' carry the multipliers λ with it.
        n_a = self.n_u + self.equations.n_extra if scheme.accelerations else 0
        self.stride = n_x + n_r + n_a
        self._n_a = n_a
        globals_ = self._plain_free + ((self._T,) if self.free_duration else ())
        self._globals = globals_
        T = self._T
        fixed_T = () if self.free_duration else (T,)
        dyn = self._dynamics()
        labels = ["a", "m", "b"] if scheme.midpoints else ["a", "b"]
        # Each point's time is its scaled time τ (a parameter) times the duration.
        # The known inputs given as functions of time: numbers at each point (parameters).
        n_k = len(self._plain_k)
        points = [PointSymbols.named(label, n_x, n_r, n_a, T, n_k) for label in labels]
        dtau = sm.Symbol("dtau", real=True, positive=True)
        defects, interval_objective = scheme.defects(dyn, points, T * dtau)
        blocks = [Block("interval", sum((p.all for p in points), ()) + globals_,
                        (dtau, *(p.tau for p in points), *fixed_T,
                         *sum((p.k for p in points), ())), tuple(defects),
                        interval_objective)]
        point = PointSymbols.named("", n_x, n_r, n_a, T, n_k)
        weight = sm.Symbol("w", real=True)
        point_constraints: list[sm.Expr] = []
        if scheme.accelerations:
            point_constraints += dyn.residual(point, [0] * self.n_q, point.a)[self.n_q:]
        local = self._local(point)
        point_constraints += [g.xreplace(local) for g in self._path]
        point_objective = T * weight * self._integrand.xreplace(local)
        self._has_point = bool(point_constraints) or point_objective != 0
        if self._has_point:
            blocks.append(Block("point", point.all + globals_,
                                (weight, point.tau, *fixed_T, *point.k),
                                tuple(point_constraints), point_objective))
        self._has_start = bool(self._constraints)
        if self._has_start:
            start = PointSymbols.named("s", n_x, n_r, 0, T, n_k)
            rule = self._local(start)
            blocks.append(Block("start", start.x + start.r + globals_,
                                (start.tau, *fixed_T, *start.k),
                                tuple(c.xreplace(rule) for c in self._constraints), sm.S.Zero))
        self._has_final = self._mayer != 0
        if self._has_final:
            end = PointSymbols.named("f", n_x, 0, 0, T)
            blocks.append(Block("final", end.x + globals_, (end.tau, *fixed_T), (),
                                self._mayer.xreplace(self._local(end))))
        self.blocks = blocks

    # --- the layout over the nodes --------------------------------------------------

    @property
    def n_points(self) -> int:
        """Collocation points: the nodes, and Hermite–Simpson's interval midpoints.

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> from multibody import System
        >>> from multibody.optimize import optimal_control
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
        >>> P.set_vel(N, v * N.x)
        >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
        >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
        ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
        ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
        >>> problem.n_points           # 11 nodes and 10 midpoints
        21
        """
        return 2 * self.nodes - 1 if self.scheme.midpoints else self.nodes

    @property
    def node_points(self) -> np.ndarray:
        """Which points are the nodes.

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> from multibody import System
        >>> from multibody.optimize import optimal_control
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
        >>> P.set_vel(N, v * N.x)
        >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
        >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
        ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
        ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
        >>> problem.node_points[:4]
        array([0, 2, 4, 6])
        """
        step = 2 if self.scheme.midpoints else 1
        return np.arange(0, self.n_points, step)

    @property
    def tau(self) -> np.ndarray:
        """The scaled time ``τ`` of each point, in ``[0, 1]``.

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> from multibody import System
        >>> from multibody.optimize import optimal_control
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
        >>> P.set_vel(N, v * N.x)
        >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
        >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
        ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
        ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
        >>> problem.tau[:3]
        array([0.  , 0.05, 0.1 ])
        """
        return np.linspace(0.0, 1.0, self.n_points)

    def _layout(self) -> None:
        s, n_pts, n_int = self.stride, self.n_points, self.nodes - 1
        self.n_variables = n_pts * s + len(self._globals)
        g0 = n_pts * s
        glob = np.arange(g0, g0 + len(self._globals))
        dtau = 1.0 / n_int
        fixed_T = [] if self.free_duration else [self.duration]
        per = self.scheme.points_per_interval
        first = np.arange(n_int) * (per - 1)
        idx = np.concatenate([(first[:, None] + j) * s + np.arange(s)[None, :]
                              for j in range(per)], axis=1)
        tau = self.tau
        taus = np.column_stack([tau[first + j] for j in range(per)])
        known = self._known_table          # (points, k): the known inputs' numbers
        known_per = np.hstack([known[first + j] for j in range(per)])
        instances = {"interval": (np.hstack([idx, np.tile(glob, (n_int, 1))]),
                                  np.column_stack([np.full(n_int, dtau), taus,
                                                   np.tile(fixed_T, (n_int, 1)),
                                                   known_per]))}
        if self._has_point:
            pidx = np.arange(n_pts)[:, None] * s + np.arange(s)[None, :]
            weights = np.array(self.scheme.weights(self.nodes, dtau))
            params = np.column_stack([weights, tau] + ([np.full(n_pts, self.duration)]
                                                       if fixed_T else []) + [known])
            instances["point"] = (np.hstack([pidx, np.tile(glob, (n_pts, 1))]), params)
        if self._has_start:
            sidx = np.arange(len(self.states) + len(self.controls))
            instances["start"] = (np.concatenate([sidx, glob])[None, :],
                                  np.array([[0.0, *fixed_T, *known[0]]]))
        if self._has_final:
            fidx = (n_pts - 1) * s + np.arange(len(self.states))
            instances["final"] = (np.concatenate([fidx, glob])[None, :],
                                  np.array([[1.0, *fixed_T]]))
        self._instances = {name: (np.ascontiguousarray(i, dtype=np.intp),
                                  np.ascontiguousarray(p, dtype=float))
                           for name, (i, p) in instances.items()}
        # Constraint rows, block after block; the sparsity in global indices.
        layout = sparsity(self._instances, self.compiled.structures, self.n_variables)
        self._row_slices, self._lam_shapes = layout.rows, layout.shapes
        self.n_constraints = layout.n_constraints
        self.jacobian_rows, self.jacobian_cols = layout.jacobian_rows, layout.jacobian_cols
        self._grad_cols, self._h_inverse = layout.gradient_cols, layout.hessian_inverse
        self.hessian_rows, self.hessian_cols = layout.hessian_rows, layout.hessian_cols
        # Bounds of the variables and the constraints.
        lb = np.full(self.n_variables, -math.inf)
        ub = np.full(self.n_variables, math.inf)
        pts = lb[:g0].reshape(n_pts, s), ub[:g0].reshape(n_pts, s)
        n_x, n_r = len(self.states), len(self.controls)
        for j in range(n_pts):
            states = self.initial_bounds if j == 0 else \
                self.final_bounds if j == n_pts - 1 else self.state_bounds
            pts[0][j, :n_x] = [b[0] for b in states]
            pts[1][j, :n_x] = [b[1] for b in states]
            pts[0][j, n_x:n_x + n_r] = [b[0] for b in self.control_bounds]
            pts[1][j, n_x:n_x + n_r] = [b[1] for b in self.control_bounds]
        extra: list[Bound] = list(self.constant_bounds)
        if self.duration_bounds is not None:
            extra.append(self.duration_bounds)
        lb[g0:] = [b[0] for b in extra]
        ub[g0:] = [b[1] for b in extra]
        self.lower, self.upper = lb, ub
        cl = np.zeros(self.n_constraints)
        cu = np.zeros(self.n_constraints)
        if self._has_point and self._path:
            n_dyn = self._n_a
            view_l = cl[self._row_slices["point"]].reshape(self._lam_shapes["point"])
            view_u = cu[self._row_slices["point"]].reshape(self._lam_shapes["point"])
            view_l[:, n_dyn:] = [b[0] for b in self.path_bounds]
            view_u[:, n_dyn:] = [b[1] for b in self.path_bounds]
        self.constraint_lower, self.constraint_upper = cl, cu
        self._last_eval: tuple[bytes, float, np.ndarray] | None = None
        self._last_jac: tuple[bytes, np.ndarray, np.ndarray] | None = None

    # --- the nonlinear program ------------------------------------------------------

    def _gather(self, z: np.ndarray, name: str) -> tuple[np.ndarray, np.ndarray]:
        index, params = self._instances[name]
        return np.ascontiguousarray(z[index]), params

    def _evaluate(self, z: np.ndarray) -> tuple[float, np.ndarray]:
        z = np.ascontiguousarray(z, dtype=float)
        key = z.tobytes()
        if self._last_eval is not None and self._last_eval[0] == key:
            return self._last_eval[1], self._last_eval[2]
        total = 0.0
        g = np.empty(self.n_constraints)
        for name in self._instances:
            V, P = self._gather(z, name)
            c, J = self.compiled.evaluate(name, V, P, self.constant_values)
            g[self._row_slices[name]] = c.ravel()
            total += float(J.sum())
        self._last_eval = (key, total, g)
        return total, g

    def _derivatives(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        z = np.ascontiguousarray(z, dtype=float)
        key = z.tobytes()
        if self._last_jac is not None and self._last_jac[0] == key:
            return self._last_jac[1], self._last_jac[2]
        jac, grad = [], []
        for name in self._instances:
            V, P = self._gather(z, name)
            j, gr = self.compiled.jacobian(name, V, P, self.constant_values)
            jac.append(j.ravel())
            grad.append(gr.ravel())
        values = np.concatenate(jac) if jac else np.zeros(0)
        gradient = np.bincount(self._grad_cols, weights=np.concatenate(grad),
                               minlength=self.n_variables)
        self._last_jac = (key, values, gradient)
        return values, gradient

    def objective(self, z: np.ndarray) -> float:
        """The objective at the variables ``z``.

        Parameters
        ----------
        z : numpy.ndarray
            The variable vector (``n_variables``).

        Returns
        -------
        float
            The objective ``J(z)``.

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> from multibody import System
        >>> from multibody.optimize import optimal_control
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
        >>> P.set_vel(N, v * N.x)
        >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
        >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
        ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
        ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
        >>> problem.objective(problem.default_guess())    # F = 0 on the straight line
        0.0
        """
        return self._evaluate(z)[0]

    def gradient(self, z: np.ndarray) -> np.ndarray:
        """The objective's gradient (dense, ``n_variables``).

        Parameters
        ----------
        z : numpy.ndarray
            The variable vector (``n_variables``).

        Returns
        -------
        numpy.ndarray
            ``(n_variables,)``.

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> from multibody import System
        >>> from multibody.optimize import optimal_control
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
        >>> P.set_vel(N, v * N.x)
        >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
        >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
        ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
        ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
        >>> problem.gradient(problem.default_guess()).shape
        (84,)
        """
        return self._derivatives(z)[1]

    def constraints(self, z: np.ndarray) -> np.ndarray:
        """The constraint functions (``n_constraints``; bounds in ``constraint_lower/upper``).

        Parameters
        ----------
        z : numpy.ndarray
            The variable vector (``n_variables``).

        Returns
        -------
        numpy.ndarray
            ``(n_constraints,)``; their bounds are ``constraint_lower`` and
            ``constraint_upper``.

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> from multibody import System
        >>> from multibody.optimize import optimal_control
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
        >>> P.set_vel(N, v * N.x)
        >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
        >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
        ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
        ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
        >>> problem.constraints(problem.default_guess()).shape
        (61,)
        """
        return self._evaluate(z)[1].copy()

    def jacobian(self, z: np.ndarray) -> np.ndarray:
        """The Jacobian's nonzeros at (``jacobian_rows``, ``jacobian_cols``).

        Parameters
        ----------
        z : numpy.ndarray
            The variable vector (``n_variables``).

        Returns
        -------
        numpy.ndarray
            The nonzeros, in the order of ``jacobian_rows`` and ``jacobian_cols``.

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> from multibody import System
        >>> from multibody.optimize import optimal_control
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
        >>> P.set_vel(N, v * N.x)
        >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
        >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
        ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
        ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
        >>> problem.jacobian(problem.default_guess()).shape == problem.jacobian_rows.shape
        True
        """
        return self._derivatives(z)[0]

    def hessian(self, z: np.ndarray, multipliers: np.ndarray, sigma: float) -> np.ndarray:
        """Nonzeros of ``σ ∇²J + Σ λ_i ∇²c_i`` at (``hessian_rows``, ``hessian_cols``).

        Parameters
        ----------
        z : numpy.ndarray
            The variable vector (``n_variables``).
        multipliers : numpy.ndarray
            ``λ``, one per constraint (``n_constraints``).
        sigma : float
            ``σ``, the objective's factor.

        Returns
        -------
        numpy.ndarray
            The nonzeros, in the order of ``hessian_rows`` and ``hessian_cols``.

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> from multibody import System
        >>> from multibody.optimize import optimal_control
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
        >>> P.set_vel(N, v * N.x)
        >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
        >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
        ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
        ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
        >>> import numpy as np
        >>> z = problem.default_guess()
        >>> H = problem.hessian(z, np.zeros(problem.constraints(z).size), 1.0)
        >>> H.shape == problem.hessian_rows.shape
        True
        """
        z = np.ascontiguousarray(z, dtype=float)
        lam = np.asarray(multipliers, dtype=float)
        values = []
        for name in self._instances:
            V, P = self._gather(z, name)
            shape = self._lam_shapes[name]
            lam_b = np.ascontiguousarray(lam[self._row_slices[name]].reshape(shape)) \
                if shape[1] else np.zeros(shape[0])
            values.append(self.compiled.hessian(name, V, P, self.constant_values, lam_b,
                                                sigma).ravel())
        every = np.concatenate(values) if values else np.zeros(0)
        return np.bincount(self._h_inverse, weights=every, minlength=self.hessian_rows.size)

    # --- guesses and results --------------------------------------------------------

    def default_guess(self) -> np.ndarray:
        """A straight line between the ends (mid-range where an end is not fixed).

        Returns
        -------
        numpy.ndarray
            The variable vector (``n_variables``).

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> from multibody import System
        >>> from multibody.optimize import optimal_control
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
        >>> P.set_vel(N, v * N.x)
        >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
        >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
        ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
        ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
        >>> problem.unpack(problem.default_guess())['states'][[0, -1]]
        array([[0., 0.],
               [1., 0.]])
        """
        def value(b: Bound, fallback: float) -> float:
            lo, hi = b
            if math.isfinite(lo) and math.isfinite(hi):
                return 0.5 * (lo + hi)
            return min(max(fallback, lo), hi)

        n_x = len(self.states)
        start = np.array([value(self.initial_bounds[i], value(self.state_bounds[i], 0.0))
                          for i in range(n_x)])
        end = np.array([value(self.final_bounds[i], value(self.state_bounds[i], 0.0))
                        for i in range(n_x)])
        tau = self.tau[:, None]
        states = start + tau * (end - start)
        states = np.clip(states, [b[0] for b in self.state_bounds],
                         [b[1] for b in self.state_bounds])
        controls = np.tile([value(b, 0.0) for b in self.control_bounds], (self.n_points, 1))
        return self.pack(states, controls)

    def pack(self, states: np.ndarray, controls: np.ndarray,
             constants: Sequence[float] | None = None, duration: float | None = None
             ) -> np.ndarray:
        """The variable vector of states and controls at every point ``(n_points, ...)``.

        The accelerations are the finite differences of the speeds; missing
        constants and duration are taken mid-range (or from the system).

        Parameters
        ----------
        states : numpy.ndarray
            ``(n_points, len(states))``.
        controls : numpy.ndarray
            ``(n_points, len(controls))``.
        constants : sequence of float, optional
            The free constants, in ``free_constants``' order.
        duration : float, optional
            For a free duration; default the problem's.

        Returns
        -------
        numpy.ndarray
            The variable vector (``n_variables``).

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> from multibody import System
        >>> from multibody.optimize import optimal_control
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
        >>> P.set_vel(N, v * N.x)
        >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
        >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
        ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
        ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
        >>> import numpy as np
        >>> z = problem.pack(np.zeros((21, 2)), np.ones((21, 1)))
        >>> problem.unpack(z)['controls'][:2, 0]
        array([1., 1.])
        """
        s, n_x, n_r = self.stride, len(self.states), len(self.controls)
        T = self.duration if duration is None else float(duration)
        z = np.zeros(self.n_variables)
        grid = z[:self.n_points * s].reshape(self.n_points, s)
        grid[:, :n_x] = states
        grid[:, n_x:n_x + n_r] = controls
        if self._n_a:
            speeds = np.asarray(states)[:, self.n_q:n_x]
            grid[:, n_x + n_r:n_x + n_r + self.n_u] = np.gradient(speeds, self.tau * T, axis=0)
        extra: list[float] = []
        for symbol, (lo, hi) in zip(self.free_constants, self.constant_bounds):
            guess = constants[len(extra)] if constants is not None else \
                self.system.constants.get(symbol, 0.5 * (lo + hi))
            extra.append(min(max(float(guess), lo), hi))
        if self.free_duration:
            extra.append(T)
        z[self.n_points * s:] = extra
        return z

    def unpack(self, z: np.ndarray) -> dict[str, Any]:
        """``{'states', 'controls', 'accelerations'}`` at every point, the constants, ``T``.

        Parameters
        ----------
        z : numpy.ndarray
            The variable vector (``n_variables``).

        Returns
        -------
        dict
            ``{'states', 'controls', 'accelerations'}`` at every point (arrays
            ``(n_points, ...)``), ``'constants'`` (``{symbol: value}``) and
            ``'duration'``.

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> from multibody import System
        >>> from multibody.optimize import optimal_control
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
        >>> P.set_vel(N, v * N.x)
        >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
        >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
        ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
        ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
        >>> sorted(problem.unpack(problem.default_guess()))
        ['accelerations', 'constants', 'controls', 'duration', 'states']
        """
        s, n_x, n_r = self.stride, len(self.states), len(self.controls)
        grid = np.asarray(z[:self.n_points * s]).reshape(self.n_points, s)
        extra = list(z[self.n_points * s:])
        constants = dict(zip(self.free_constants, extra[:len(self.free_constants)]))
        T = float(extra[-1]) if self.free_duration else self.duration
        return {"states": grid[:, :n_x].copy(), "controls": grid[:, n_x:n_x + n_r].copy(),
                "accelerations": grid[:, n_x + n_r:].copy(), "constants": constants,
                "duration": T}

    def guess_from(self, guess: Any) -> np.ndarray:
        """The variable vector of ``guess``: None, a vector, a Trajectory, or a dict.

        Parameters
        ----------
        guess : None, numpy.ndarray, Trajectory or dict
            None (:meth:`default_guess`), a vector of ``n_variables``, a
            Trajectory (its states interpolated at the points), or
            ``{state or control: values}`` at the nodes or the points.

        Returns
        -------
        numpy.ndarray
            The variable vector (``n_variables``).

        Raises
        ------
        OptimizeInputError
            For a vector of the wrong size or not finite, a Trajectory of other
            states, values of the wrong shape, a symbol that is no state or
            control, or another type.

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> from multibody import System
        >>> from multibody.optimize import optimal_control
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
        >>> P.set_vel(N, v * N.x)
        >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
        >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
        ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
        ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
        >>> import numpy as np
        >>> z = problem.guess_from({x: np.linspace(0, 1, 11)})
        >>> float(problem.unpack(z)['states'][2, 0])      # the second node's x
        0.1
        """
        if guess is None:
            return self.default_guess()
        if isinstance(guess, np.ndarray) and guess.ndim == 1:
            if guess.size != self.n_variables:
                raise OptimizeInputError(f"a guess vector has {self.n_variables} values, not "
                                         f"{guess.size}")
            if not np.isfinite(guess).all():
                raise OptimizeInputError("the guess vector contains NaN or infinite values")
            return guess.astype(float)
        base = self.unpack(self.default_guess())
        T = base["duration"]
        times = self.tau * T
        if hasattr(guess, "times") and hasattr(guess, "states"):
            tr_t, tr_x = np.asarray(guess.times), np.asarray(guess.states)
            if tr_x.ndim != 2 or tr_x.shape[1] != len(self.states):
                raise OptimizeInputError("the guess Trajectory has other states than the model")
            if not np.isfinite(tr_x).all():
                raise OptimizeInputError("the guess Trajectory contains NaN or infinite states")
            states = np.column_stack([np.interp(times, tr_t, tr_x[:, i])
                                      for i in range(tr_x.shape[1])])
            return self.pack(states, base["controls"], duration=T)
        if isinstance(guess, Mapping):
            states, controls = base["states"], base["controls"]
            for symbol, values in guess.items():
                values = np.asarray(values, dtype=float)
                if values.shape == (self.nodes,) and self.n_points != self.nodes:
                    values = np.interp(self.tau, np.linspace(0, 1, self.nodes), values)
                if values.shape != (self.n_points,):
                    raise OptimizeInputError(
                        f"the guess of {symbol} has shape {values.shape}: give one value per "
                        f"node ({self.nodes})")
                if np.isnan(values).any():
                    raise OptimizeInputError(f"the guess of {symbol} contains NaN")
                if symbol in self.states:
                    states[:, self.states.index(symbol)] = values
                elif symbol in self.controls:
                    controls[:, self.controls.index(symbol)] = values
                else:
                    raise OptimizeInputError(f"the guess names {symbol}, which is neither a "
                                             "state nor a control")
            return self.pack(states, controls, duration=T)
        raise OptimizeInputError(f"a guess is None, a vector of {self.n_variables} values, a "
                                 f"Trajectory or a dict {{symbol: values}}, not "
                                 f"{type(guess).__name__}")

    def solve(self, guess: Any = None, solver: str | None = None, **solver_options: Any
              ) -> OptimalControlResult:
        """Solve the problem from ``guess`` (default: a straight line between the ends).

        Parameters
        ----------
        guess : None, numpy.ndarray, Trajectory or dict, optional
            A starting point: the variable vector, a trajectory of the model
            (its states interpolated at the nodes), or ``{symbol: values}``
            over the nodes for some states and controls.
        solver : {'ipopt', 'scipy'}, optional
            Default IPOPT (cyipopt), else SciPy's ``trust-constr``.
        **solver_options
            Passed to the solver (IPOPT's options by name, e.g. ``tol=1e-10``,
            ``print_level=5``; SciPy's ``options`` of ``minimize``).

        Returns
        -------
        multibody.optimize.results.OptimalControlResult
            ``success`` is False (with IPOPT's status in words in ``message``)
            whenever the solver did not converge: never a silent success.

        Examples
        --------
        See :func:`optimal_control`.
        """
        from .results import OptimalControlResult
        from .solvers import solve_nlp

        z0 = self.guess_from(guess)
        outcome = solve_nlp(self, z0, solver, solver_options)
        return OptimalControlResult.of(self, outcome)

    def __repr__(self) -> str:
        duration = self.duration_bounds if self.free_duration else self.duration
        return (f"<OptimalControlProblem {self.method}, {self.nodes} nodes, duration "
                f"{duration}: {self.n_variables} variables, {self.n_constraints} constraints>")


def optimal_control(system: Any, controls: Mapping | Sequence, duration: float | Bound,
                    nodes: int, objective: Any, initial: Mapping | None = None,
                    final: Mapping | None = None, bounds: Mapping | None = None,
                    path_constraints: Iterable | None = None,
                    free_constants: Mapping | None = None,
                    method: str | None = None) -> OptimalControlProblem:
    """A direct collocation problem: which controls drive ``system`` best.

    Parameters
    ----------
    system : multibody.System
        The model; its constants (those not free) and its non-control
        specifieds are taken from it: numbers, SymPy expressions of time, the
        states and constants, functions ``f(x, t)`` that trace into such
        expressions, and functions of time alone that do not (a
        :class:`~multibody.tabulated.Tabulated`, ``np.interp`` of ``t``),
        which are evaluated at the collocation points' times (opty's
        ``known_trajectory_map``; the duration must then be fixed).
    controls : dict or sequence
        The specified symbols to find, ``{F: (lo, hi)}`` (None for an open end),
        or a sequence of them (unbounded).
    duration : float or (float, float)
        The duration, or its bounds for a free duration (``t = τ T``).
    nodes : int
        How many nodes (including both ends).
    objective : sympy expression or 'time'
        ``Integral(g, t)`` over the motion of states, controls and constants,
        an expression of the final state, their sum, or ``'time'`` (minimum time).
    initial, final : dict, optional
        ``{state: value}`` or ``{state: (lo, hi)}`` at the ends.
    bounds : dict, optional
        ``{state or control: (lo, hi)}`` over the whole motion.
    path_constraints : sequence, optional
        SymPy inequalities (``g <= b``, ``g >= b``), equalities, or
        ``(g, lo, hi)`` that must hold at every collocation point.
    free_constants : dict, optional
        ``{constant: (lo, hi)}``: constants to find too.
    method : str, optional
        ``'hermite_simpson'`` (default, fourth order), ``'trapezoid'``,
        ``'midpoint'`` or ``'backward_euler'`` (opty's two).

    Returns
    -------
    OptimalControlProblem
        Call its :meth:`~OptimalControlProblem.solve`.

    Raises
    ------
    OptimizeInputError
        For a control that is not a specified symbol, an objective with
        symbols the model lacks, ends that contradict the bounds, a free
        duration without finite bounds, and the like.

    Examples
    --------
    A unit mass moved by 1 in 2 s, from rest to rest, with the least ∫F² dt
    (the optimum is 12 D²/T³ = 1.5), and the same in the least time with ``|F| <= 1``:

    >>> import sympy as sm, sympy.physics.mechanics as me
    >>> from multibody import System
    >>> x, v, F = me.dynamicsymbols('x v F')
    >>> N = me.ReferenceFrame('N'); P = me.Point('O').locatenew('P', x * N.x)
    >>> P.set_vel(N, v * N.x)
    >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
    >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
    >>> ends = dict(initial={x: 0, v: 0}, final={x: 1, v: 0})
    >>> effort = optimal_control(System(kane), [F], 2.0, 21,
    ...                          sm.Integral(F ** 2, me.dynamicsymbols._t), **ends)
    >>> round(effort.solve(solver='scipy').objective, 9)
    1.5
    >>> fastest = optimal_control(System(kane), {F: (-1, 1)}, (0.5, 5.0), 41, 'time', **ends)
    >>> round(fastest.solve(solver='scipy').duration, 3)   # bang-bang: T = 2 sqrt(D)
    2.0
    """
    return OptimalControlProblem(system, controls, duration, nodes, objective, initial, final,
                                 bounds, path_constraints, free_constants, method)
