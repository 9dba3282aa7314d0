"""Points of a system's state space: from the user's dictionaries to consistent numbers.

:func:`state_at` turns an operating point (or a guess, or the initial
conditions) into a full state vector and input vector, checked before any
work: keys must be states or specified inputs (symbols or names), values
finite numbers; what is not given comes from the system's initial conditions
and specifieds; dependent states not given are solved from the constraints
and given ones are checked against them.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sm

from ..equations import symbol_name
from ..errors import InputError, MissingConstantError
from ..inputs import resolve_inputs
from ..keys import names_of, resolve_key
from ..model_numbers import checked_number
from .compiled import AnalysedSystem, constraint_solver
from .constraints import ConstraintSolver, Partition

__all__ = ["Point", "constants_vector", "constraint_residuals", "input_values",
           "inputs_follow_states", "parse_point", "state_at"]


@dataclass
class Point:
    """A state and input vector at a time, with how its dependent states were found."""

    t: float
    x: np.ndarray
    r: np.ndarray
    partition: Partition | None


def constants_vector(system: AnalysedSystem, symbols: Iterable[sm.Basic]) -> np.ndarray:
    """The values of ``symbols`` from ``system.constants``.

    Raises MissingConstantError naming any that is missing.
    """
    missing = [s for s in symbols if s not in system.constants]
    if missing:
        raise MissingConstantError(
            f"no value for the constant(s) {names_of(missing)}: set "
            "sys.constants[symbol] = value (there is no default)")
    return np.array([float(system.constants[s]) for s in symbols], dtype=float)


def parse_point(point: Mapping | None, what: str, states: Iterable[sm.Basic],
                specifieds: Iterable[sm.Basic] = ()) -> dict:
    """``{symbol: float}`` from the user's ``point``, keys resolved, values checked.

    Raises
    ------
    UnknownSymbolError
        For a key that is no state (or specified, where allowed), naming it.
    InputError
        For a value that is not a finite number.
    """
    if point is None:
        return {}
    if not isinstance(point, Mapping):
        raise InputError(f"{what} must be a dict, not {type(point).__name__}")
    allowed = tuple(states) + tuple(specifieds)
    kind = "states or specified inputs" if specifieds else "states"
    by_name: dict[str, list[sm.Basic]] = {}
    for s in allowed:  # the common case without printing every symbol (resolve_key does)
        by_name.setdefault(symbol_name(s), []).append(s)
    out = {}
    for key, value in point.items():
        named: Sequence[sm.Basic] = by_name.get(key, ()) if isinstance(key, str) else ()
        symbol = named[0] if len(named) == 1 else resolve_key(key, allowed, kind)
        out[symbol] = float(checked_number(what, key, value))
    return out


def input_values(system: AnalysedSystem, x: np.ndarray, t: float, given: dict | None = None
                 ) -> np.ndarray:
    """Every specified input's value at ``(x, t)``: from ``given``, else ``system.specifieds``.

    Constants are their values, callables ``f(x, t)`` are called, SymPy
    expressions are evaluated with the system's constants; specifieds that are
    not given are 0.0.
    """
    eom = system.equations
    given = given or {}
    symbols = eom.specifieds
    if not symbols:
        return np.zeros(0)
    needed = [s for s in symbols if s not in given]
    r = np.zeros(len(symbols))
    if needed:
        plan = resolve_inputs(system.specifieds, symbols, eom.states,
                              tuple(system.constants_symbols), eom.time, x, t, trace=False)
        r = np.array(plan.values(x, t), dtype=float)
        if plan.expressions:
            rule = {s: float(v) for s, v in system.constants.items()}
            rule.update({s: float(v) for s, v in plan.parameters.items()})
            rule.update({s: float(v) for s, v in zip(eom.states, x)})
            rule[eom.time] = float(t)
            for slot, expr in plan.expressions.items():
                value = complex(sm.sympify(expr).xreplace(rule).evalf())
                r[slot] = value.real
    for i, s in enumerate(symbols):
        if s in given:
            r[i] = given[s]
    if not np.all(np.isfinite(r)):
        bad = [names_of([symbols[i]]) for i in np.flatnonzero(~np.isfinite(r))]
        raise InputError(f"the specified input(s) {', '.join(bad)} are not finite at this point")
    return r


def inputs_follow_states(system: AnalysedSystem, given: dict | None = None) -> bool:
    """Whether a specified input not in ``given`` may depend on the state (a feedback law).

    True for a SymPy expression of a state and for any Python function
    ``f(x, t)`` (what it reads cannot be known).
    """
    eom = system.equations
    given = given or {}
    symbols = eom.specifieds
    if all(s in given for s in symbols):
        return False
    plan = resolve_inputs(system.specifieds, symbols, eom.states,
                          tuple(system.constants_symbols), eom.time, np.zeros(len(eom.states)),
                          0.0, trace=False)
    if any(symbols[slot] not in given for c in plan.callbacks for slot in c.slots):
        return True
    return any(symbols[slot] not in given and sm.sympify(expr).has(*eom.states)
               for slot, expr in plan.expressions.items())


def state_at(system: AnalysedSystem, solver: ConstraintSolver | None, point: dict, what: str,
             base: Mapping | None = None, solve_given: bool = False,
             p: np.ndarray | None = None) -> Point:
    """The full state and inputs at ``point`` (parsed), completed and made consistent.

    Parameters
    ----------
    system : multibody.System
    solver : ConstraintSolver or None
        None for an unconstrained system.
    point : dict
        ``{state or specified: value}`` from :func:`parse_point`.
    what : str
        How messages call the point ("the operating point").
    base : mapping, optional
        Where states not in ``point`` come from (default the initial conditions).
    solve_given : bool, default False
        Treat the given dependent states as guesses to solve from (True), or
        as values to check (False: a violation is a ConstraintError).
    p : numpy.ndarray, optional
        The equations' constants (default from ``system.constants``).
    """
    eom = system.equations
    base = dict(system.initial_conditions if base is None else base)  # plain: fast lookups
    t = float(system.times[0]) if len(system.times) else 0.0
    x = np.array([point.get(s, base.get(s, 0.0)) for s in eom.states], dtype=float)
    specified = {s: v for s, v in point.items() if s in set(eom.specifieds)}
    if p is None:
        p = constants_vector(system, eom.constants)
    r = input_values(system, x, t, specified)
    if solver is None:
        return Point(t, x, r, None)
    given = {i for i, s in enumerate(eom.states) if s in point or s in base}
    not_given = [i for i in range(len(eom.states)) if i not in given]
    if solve_given:
        # Guesses: where to start Newton, and (Lagrange) which states to solve for.
        guessed = [i for i, s in enumerate(eom.states) if s in point]
        part = solver.partition(t, x, p, r, prefer=guessed + not_given)
        x = solver.solve(t, x, p, r, part, what)
    else:
        part = solver.partition(t, x, p, r, prefer=not_given)
        if any(i not in given for i in part.dependent):
            values = x.copy()
            x = solver.solve(t, x, p, r, part, what)
            # The solved ones replace only what was not given; the given ones
            # keep their values and are checked with the rest.
            for i in set(part.dependent) & given:
                x[i] = values[i]
        solver.check(t, x, p, r, given, what)
    if specified or solver.uses_inputs:
        r = input_values(system, x, t, specified)
    return Point(t, x, r, part)


def consistent_initial_conditions(system: AnalysedSystem, guess: Mapping | None = None) -> dict:
    """Every state, the dependent ones solved: see :meth:`System.consistent_initial_conditions`.

    Parameters
    ----------
    system : multibody.System
        The model; its initial conditions give the independent states.
    guess : dict, optional
        ``{dependent state: value}``: where to start solving.

    Returns
    -------
    dict
        ``{state: value}`` for every state.

    Raises
    ------
    InputError
        For a guess of an independent state (or any guess, without constraints).
    ConstraintError, ConvergenceError
        If the constraints cannot be solved there.

    Examples
    --------
    >>> from multibody.models import four_bar
    >>> sys = four_bar()
    >>> sys.initial_conditions = {'q1': 2.0, 'u1': 1.5}
    >>> state = consistent_initial_conditions(sys, {'q2': 0.3, 'q3': 1.8})
    >>> round(state[sys.states[1]], 3)
    0.509
    """
    eom = system.equations
    guess = parse_point(guess, "guess", eom.states)
    solver = constraint_solver(system)
    p = constants_vector(system, eom.constants)

    def check(dependent: set[int]) -> None:
        wrong = [s for s in guess if eom.states.index(s) not in dependent]
        if wrong:
            raise InputError(
                f"guess gives {names_of(wrong)}, which the constraints do not determine "
                "(independent states): set them in sys.initial_conditions; a guess is "
                "where to start solving for the dependent ones")

    if solver is None:
        if guess:
            raise InputError(
                f"guess gives {names_of(list(guess))}, but this system has no constraints: "
                "every state is independent; set them in sys.initial_conditions")
        at = state_at(system, None, {}, "the initial conditions", p=p)
        return {s: float(v) for s, v in zip(eom.states, at.x)}
    named_q, named_u = eom.dependent_coordinates, eom.dependent_speeds
    if named_q is not None and named_u is not None:
        check({eom.states.index(s) for s in (*named_q, *named_u)})   # before any work
    at = state_at(system, solver, guess, "the initial conditions", solve_given=True, p=p)
    assert at.partition is not None  # state_at partitions where there is a solver
    check(set(at.partition.dependent))
    return {s: float(v) for s, v in zip(eom.states, at.x)}


def initial_state(system: AnalysedSystem, x0: np.ndarray, t0: float) -> np.ndarray:
    """``x0`` with the dependent states not in ``initial_conditions`` solved, the rest checked.

    What :meth:`System.integrate` starts from; unconstrained systems pass
    through unchanged.

    Parameters
    ----------
    system : multibody.System
        The model.
    x0 : numpy.ndarray
        The state vector from the initial conditions.
    t0 : float
        The start time.

    Returns
    -------
    numpy.ndarray
        The state vector to start from.

    Raises
    ------
    ConstraintError, ConvergenceError
        For given states that violate the constraints, or constraints that
        cannot be solved.

    Examples
    --------
    >>> import numpy as np
    >>> from multibody.models import mass_spring_damper
    >>> initial_state(mass_spring_damper(), np.array([1.0, 0.0]), 0.0)   # unconstrained
    array([1., 0.])
    """
    solver = constraint_solver(system)
    if solver is None:
        return x0
    at = state_at(system, solver, {}, "the initial conditions")
    return at.x


def constraint_residuals(system: AnalysedSystem, times: np.ndarray, states: np.ndarray
                         ) -> tuple[np.ndarray | None, tuple]:
    """The constraints' residuals along a run, and their names (None, () if unconstrained)."""
    solver = constraint_solver(system)
    if solver is None:
        return None, ()
    p = constants_vector(system, system.equations.constants)
    residuals = solver.residuals_along(times, states, p,
                                       lambda t, x: input_values(system, x, t))
    return residuals, tuple(solver.names())
