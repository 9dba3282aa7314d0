"""Specified inputs in every form a user may give them.

A system's specified inputs ``r`` (forces, torques, prescribed motions: the
functions of time in the equations that are not states) can be given as a
dictionary in any of these forms, mixed freely::

    {F: 0.0, T: 1.0}                           # a constant per symbol
    {(F, T): np.array([0.0, 1.0])}             # an array for a tuple of symbols
    {F: lambda x, t: np.sin(t), T: 1.0}        # a callable f(x, t) per symbol
    {(F, T): lambda x, t: np.array([...])}     # one callable for a tuple
    {F: 5 * sm.sin(2 * sm.pi * t)}             # a SymPy expression

``x`` is the state vector in the order of ``System.states`` and ``t`` the time.
A SymPy expression may use the time ``t``, the states and the constants; it is
compiled into the generated code together with the equations. A specified
that is not given is 0.0, as in PyDy. With ``trace=True`` a callable that is
plain elementwise NumPy math of ``(x, t)`` is turned into such expressions
too, once its traced form is checked to give the same numbers (see
:mod:`multibody.codegen.tracing`); any other callable is called back.

:func:`resolve_inputs` checks all of that once, before any integration, and
returns an :class:`InputPlan` that the numerical backends consume.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
import sympy as sm
from sympy.core.function import AppliedUndef

from .equations import symbol_name
from .errors import InputError, UnknownSymbolError

__all__ = ["InputPlan", "check_keys", "resolve_inputs"]


@dataclass
class Callback:
    """A user's function ``f(x, t)`` that gives the values of ``slots``."""

    function: Callable
    slots: tuple[int, ...]
    names: tuple[str, ...]

    def __call__(self, x: np.ndarray, t: float) -> np.ndarray:
        value = self.function(x, t)
        if value is None:
            raise InputError(
                f"the specified input function for {_joined(self.names)} returned None at "
                f"t = {t:.9g}: does it lack a return statement?")
        value = np.asarray(value, dtype=float)
        if value.size != len(self.slots) or value.ndim > 1:
            raise InputError(
                f"the specified input function for {_joined(self.names)} returned shape "
                f"{value.shape} at t = {t:.9g}; expected {_expected(len(self.slots))}")
        if not np.all(np.isfinite(value)):
            raise InputError(
                f"the specified input function for {_joined(self.names)} returned "
                f"{value.tolist()} at t = {t:.9g}: not finite")
        return value.reshape(-1)


@dataclass
class InputPlan:
    """How each specified input gets its value.

    Attributes
    ----------
    symbols : tuple
        All specified symbols, in ``System.specifieds_symbols`` order.
    constant : numpy.ndarray
        Values of the constant inputs (0.0 for the others and the missing).
    expressions : dict
        ``{slot: sympy.Expr}`` for inputs given as SymPy expressions.
    callbacks : list of Callback
        User functions ``f(x, t)``, each filling one or more slots.
    """

    symbols: tuple
    constant: np.ndarray
    expressions: dict[int, sm.Expr] = field(default_factory=dict)
    callbacks: list[Callback] = field(default_factory=list)

    def values(self, x: np.ndarray, t: float) -> np.ndarray:
        """All input values at state ``x`` and time ``t`` (expression slots left 0)."""
        if not self.callbacks:
            return self.constant
        r = self.constant.copy()
        for callback in self.callbacks:
            r[list(callback.slots)] = callback(x, t)
        return r


def _joined(names) -> str:
    return ", ".join(names)


def _expected(n: int) -> str:
    return "a scalar" if n == 1 else f"{n} values"


def resolve_inputs(specifieds: Mapping | None, symbols: tuple, states: tuple,
                   constants: tuple, time: sm.Symbol, x0: np.ndarray,
                   t0: float, trace: bool = False, t_end: float | None = None) -> InputPlan:
    """Check the user's ``specifieds`` and sort them into an :class:`InputPlan`.

    Parameters
    ----------
    specifieds : dict or None
        The user's inputs, in any of the forms in this module's docstring.
    symbols, states, constants : tuple
        The system's specified symbols, states and constant symbols.
    time : sympy.Symbol
        The time symbol of the equations.
    x0 : numpy.ndarray
        Initial state, used to check each callable once before integrating.
    t0 : float
        Initial time, likewise.
    trace : bool, default False
        Try to turn each callable into SymPy expressions with
        :func:`multibody.codegen.tracing.trace_callable`, so that it is
        compiled in (``plan.expressions``) instead of called back. A callable
        moves only if all its values trace and check out; the others stay
        callbacks. A traced callable is called a few extra times here.
    t_end : float, optional
        End of the integration span, where tracing samples times.

    Raises
    ------
    UnknownSymbolError
        For a key that is not a specified symbol of the system, or a symbol
        given twice.
    InputError
        For a value of the wrong size, a non-finite value, a callable that
        fails or returns the wrong shape at ``(x0, t0)``, or an expression in
        unknown symbols.

    Examples
    --------
    >>> import numpy as np, sympy as sm, sympy.physics.mechanics as me
    >>> F, T = me.dynamicsymbols('F T')
    >>> plan = resolve_inputs({(F, T): np.array([0.0, 1.0])}, (F, T), (), (),
    ...                       me.dynamicsymbols._t, np.zeros(0), 0.0)
    >>> plan.values(np.zeros(0), 0.0)
    array([0., 1.])
    """
    check_keys(specifieds or {}, symbols)
    index = {s: i for i, s in enumerate(symbols)}
    plan = InputPlan(tuple(symbols), np.zeros(len(symbols)))
    allowed = set(states) | set(constants) | {time}
    for key, value in (specifieds or {}).items():
        group = _group(key)
        slots = tuple(index[s] for s in group)
        names = tuple(symbol_name(s) for s in group)
        if callable(value) and not isinstance(value, sm.Basic):
            callback = Callback(value, slots, names)
            try:
                callback(np.array(x0, dtype=float), float(t0))
            except InputError:
                raise
            except Exception as error:
                raise InputError(
                    f"the specified input function for {_joined(names)} failed when "
                    f"called as f(x0, t0={t0:g}): {error!r}") from error
            traced = _traced(value, len(slots), states, time, x0, t0, t_end) if trace else None
            if traced is None:
                plan.callbacks.append(callback)
            else:
                plan.expressions.update(zip(slots, traced))
        elif _is_symbolic(value):
            exprs = (list(np.asarray(value, dtype=object).reshape(-1))
                     if isinstance(value, (list, tuple, sm.MatrixBase, np.ndarray)) else [value])
            if len(exprs) != len(group):
                raise InputError(
                    f"specifieds gives {len(exprs)} expressions for {_joined(names)}")
            for slot, name, expr in zip(slots, names, exprs):
                expr = sm.sympify(expr)
                derivatives = expr.atoms(sm.Derivative) - allowed
                if derivatives:
                    raise InputError(
                        f"the expression given for {name}, {expr}, contains the derivative "
                        f"{', '.join(sorted(map(str, derivatives)))}: write it in terms of "
                        "the states (e.g. a speed u instead of q') and the time")
                unknown = (expr.free_symbols | _functions(expr)) - allowed
                if unknown:
                    raise InputError(
                        f"the expression given for {name}, {expr}, uses "
                        f"{', '.join(sorted(map(str, unknown)))}: an input expression may "
                        "use only the time, the states and the constants")
                plan.expressions[slot] = expr
        else:
            array = _as_numbers(value, names)
            if array.size != len(group):
                raise InputError(
                    f"specifieds gives {array.size} value(s) for {_joined(names)}; "
                    f"expected {_expected(len(group))}")
            plan.constant[list(slots)] = array.reshape(-1)
    return plan


def _group(key) -> tuple:
    return tuple(key) if isinstance(key, tuple) else (key,)


def check_keys(specifieds: Mapping, symbols: tuple) -> None:
    """Check that every key of ``specifieds`` names the system's specified symbols.

    Raises
    ------
    UnknownSymbolError
        For a symbol that is not one of ``symbols``.
    InputError
        For a symbol given more than once (alone and in a tuple, say).

    Examples
    --------
    >>> import sympy.physics.mechanics as me
    >>> F, G = me.dynamicsymbols('F G')
    >>> check_keys({G: 1.0}, (F,))
    Traceback (most recent call last):
    ...
    multibody.errors.UnknownSymbolError: specifieds has the key G(t), which is not a specified input of this system (its specifieds are: F)
    """
    known, given = set(symbols), set()
    for key in specifieds:
        for s in _group(key):
            if s not in known:
                names = ", ".join(symbol_name(k) for k in symbols) or "none"
                raise UnknownSymbolError(
                    f"specifieds has the key {s!r}, which is not a specified input of "
                    f"this system (its specifieds are: {names})")
            if s in given:
                raise InputError(f"specifieds gives {s!r} more than once")
            given.add(s)


def _traced(function, n_values, states, time, x0, t0, t_end):
    # Imported here: the codegen package imports this module.
    from .codegen.tracing import trace_callable

    return trace_callable(function, tuple(states), time, n_values,
                          np.array(x0, dtype=float), float(t0), t_end)


def _functions(expr: sm.Expr) -> set:
    return set(expr.atoms(AppliedUndef))


def _is_symbolic(value) -> bool:
    if isinstance(value, sm.Basic) and not isinstance(value, sm.Number):
        return True
    if isinstance(value, (list, tuple, sm.MatrixBase, np.ndarray)):
        return any(isinstance(v, sm.Basic) and not isinstance(v, sm.Number)
                   for v in np.asarray(value, dtype=object).reshape(-1))
    return False


def _as_numbers(value, names) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise InputError(
            f"specifieds gives {value!r} for {_joined(names)}: not a number, an "
            "array, a callable f(x, t) or a SymPy expression") from error
    if not np.all(np.isfinite(array)):
        raise InputError(f"specifieds gives {value!r} for {_joined(names)}: not finite")
    return array
