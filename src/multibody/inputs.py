"""Specified inputs in every form a user may give them.

A system's specified inputs ``r`` (forces, torques, prescribed motions: the
functions of time in the equations that are not states) can be given as a
dictionary in any of these forms, mixed freely::

    {F: 0.0, T: 1.0}                           # a constant per symbol
    {(F, T): np.array([0.0, 1.0])}             # an array for a tuple of symbols
    {F: lambda x, t: np.sin(t), T: 1.0}        # a callable f(x, t) per symbol
    {(F, T): lambda x, t: np.array([...])}     # one callable for a tuple
    {F: 5 * sm.sin(2 * sm.pi * t)}             # a SymPy expression
    {F: Tabulated(times, values)}              # a table of time (multibody.tabulated)

``x`` is the state vector in the order of ``System.states`` and ``t`` the time.
A SymPy expression may use the time ``t``, the states and any constant
symbols: a symbol that appears only there (a feedback gain ``k_p`` in
``-k_p * x``) is a constant of the system like those of the equations, set in
``System.constants``. It is compiled into the generated code together with
the equations, with its numbers as runtime parameters
(:func:`parametrize`): changing ``5 * sin(t)`` to ``6 * sin(t)`` reuses the
compiled code. A specified that is not given is 0.0, as in PyDy, unless it is
an ``implemented_function`` of the states and the time (``f(x(t))`` with
``f = implemented_function('f', lambda x: 2 * x)``): then its implementation is
called, as a callable would be. With ``trace=True`` a callable that is
plain elementwise NumPy math of ``(x, t)`` is turned into such expressions
too, once its traced form is checked to give the same numbers (see
:mod:`multibody.tracing`); any other callable is called back.

:func:`resolve_inputs` checks all of that once, before any integration, and
returns an :class:`InputPlan` that the numerical backends consume.
"""

from __future__ import annotations

import builtins
import contextlib
import math
import numbers
import sys
import types
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import sympy as sm
from sympy.core.function import AppliedUndef

from .equations import symbol_name
from .errors import InputError
from .keys import resolve_key
from .parametrize import parametrize
from .tabulated import Tabulated
from .tracing import trace_callable

__all__ = ["InputPlan", "check_keys", "expression_symbols", "parametrize", "resolve_inputs",
           "still_holds"]


@dataclass
class Callback:
    """A user's function ``f(x, t)`` that gives the values of ``slots``."""

    function: Callable
    slots: tuple[int, ...]
    names: tuple[str, ...]

    def __call__(self, x: np.ndarray, t: float) -> np.ndarray:
        value = self.function(x, t)
        return self._checked(value, x, t)

    def check(self, x0: np.ndarray, t0: float) -> np.ndarray:
        """Call the function once at ``(x0, t0)``, before integrating; its checked value.

        A function written ``f(t, x)`` (SciPy's order) instead of ``f(x, t)``
        fails here or returns the state's shape; it is then called the other
        way round once, and if that works the error says to swap them.

        Raises
        ------
        InputError
            If the function fails or returns the wrong shape or non-finite values.
        """
        x0 = np.array(x0, dtype=float)
        self.check_signature()
        try:
            return self(x0.copy(), float(t0))
        except Exception as error:
            if self._works_swapped(x0, t0):
                raise InputError(
                    f"the specified input function for {_joined(self.names)} seems to take "
                    "(t, x): it works when called as f(t, x), but multibody (like PyDy) "
                    "calls f(x, t), x the state vector and t the time. Swap its "
                    "arguments") from error
            if isinstance(error, InputError):
                raise
            raise InputError(
                f"the specified input function for {_joined(self.names)} failed when "
                f"called as f(x0, t0={t0:g}): {error!r}") from error

    def check_signature(self) -> None:
        """InputError if the parameter names say ``f(t, x)`` (SciPy's order)."""
        first, second = _parameter_names(self.function)
        if first in _TIME_NAMES and second in _STATE_NAMES:
            raise InputError(
                f"the specified input function for {_joined(self.names)} takes ({first}, "
                f"{second}), but multibody (like PyDy) calls f(x, t), x the state vector and "
                "t the time. Swap its arguments")

    def _works_swapped(self, x0: np.ndarray, t0: float) -> bool:
        """Whether ``f(t0, x0)`` gives what ``f(x0, t0)`` should have."""
        try:
            with np.errstate(all="ignore"):
                self._checked(self.function(float(t0), x0.copy()), x0, t0)
        except Exception:
            return False
        return True

    def _checked(self, value, x: np.ndarray, t: float) -> np.ndarray:
        if type(value) is np.ndarray and value.dtype is _FLOAT and value.shape == (
                len(self.slots),) and all(map(math.isfinite, value.tolist())):
            return value.reshape(-1)     # what most functions return: all that follows holds
        if value is None:
            raise InputError(
                f"the specified input function for {_joined(self.names)} returned None at "
                f"t = {t:.9g}: does it lack a return statement?")
        raw = np.asarray(value)
        if raw.dtype.kind in "USOb" and not _all_numbers(raw):
            # text ('1', b'1') or booleans, which NumPy would take as numbers
            raise InputError(
                f"the specified input function for {_joined(self.names)} returned {value!r} "
                f"at t = {t:.9g}: not a number (return floats, e.g. float(...))")
        value = raw.astype(float, copy=False)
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
        ``{slot: sympy.Expr}`` for inputs given as SymPy expressions or traced
        functions, with their numbers replaced by parameter symbols
        (:func:`parametrize`): what is compiled, the same for ``5 sin t`` and
        ``6 sin t``.
    callbacks : list of Callback
        User functions ``f(x, t)``, each filling one or more slots.
    parameters : dict
        ``{parameter symbol: value}``: the numbers taken out of
        ``expressions``, passed to the compiled code with the constants.
    missing : tuple
        The specified symbols that were not given (left at 0.0).
    """

    symbols: tuple
    constant: np.ndarray
    expressions: dict[int, sm.Expr] = field(default_factory=dict)
    callbacks: list[Callback] = field(default_factory=list)
    parameters: dict = field(default_factory=dict)
    missing: tuple = ()
    #: ``(function, slots, names, traced expressions or None)`` for each user
    #: function, as resolved (for :func:`still_holds`); None if the plan
    #: depends on something :func:`still_holds` cannot see (a mutable value).
    functions: list | None = field(default_factory=list)

    def copy(self) -> InputPlan:
        """A copy whose containers can be changed without changing this one."""
        return InputPlan(self.symbols, self.constant.copy(), dict(self.expressions),
                         list(self.callbacks), dict(self.parameters), self.missing,
                         None if self.functions is None else list(self.functions))

    def values(self, x: np.ndarray, t: float) -> np.ndarray:
        """All input values at state ``x`` and time ``t`` (expression slots left 0)."""
        if not self.callbacks:
            return self.constant
        r = self.constant.copy()
        for callback in self.callbacks:
            r[list(callback.slots)] = callback(x, t)
        return r


_FLOAT = np.dtype(float)
_TIME_NAMES = ("t", "time")
_STATE_NAMES = ("x", "y", "q", "state", "states")


def _parameter_names(function) -> tuple:
    """The names of ``function``'s first two parameters (``None`` where unknown)."""
    import inspect

    # Remembered per function (its code and defaults): inspect.signature took
    # a quarter of the Python around the seed's run.
    code = getattr(function, "__code__", None)
    key = (code, getattr(function, "__defaults__", None)) if code is not None else None
    if key is not None:
        with contextlib.suppress(TypeError):
            names = _NAMES.get(key)
            if names is not None:
                return names
    try:
        parameters = list(inspect.signature(function).parameters)
    except (TypeError, ValueError):
        return None, None
    names = (tuple(parameters[:2]) + (None, None))[:2]
    if key is not None and len(_NAMES) < 1024:
        with contextlib.suppress(TypeError):
            _NAMES[key] = names
    return names


#: (code, defaults) of a plain function -> its first two parameter names.
_NAMES: dict = {}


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
        :func:`multibody.tracing.trace_callable`, so that it is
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
    check_keys(specifieds or {}, frozenset(symbols))
    index = {s: i for i, s in enumerate(symbols)}
    plan = InputPlan(tuple(symbols), np.zeros(len(symbols)))
    allowed = set(states) | set(constants) | {time}
    given: set = set()
    for key, value in (specifieds or {}).items():
        group = _group(key)
        given.update(group)
        slots = tuple(index[s] for s in group)
        names = tuple(symbol_name(s) for s in group)
        if callable(value) and not isinstance(value, sm.Basic):
            _add_callable(plan, value, slots, names, states, time, x0, t0, t_end, trace)
            continue
        if not isinstance(value, (sm.Basic, numbers.Number)):
            plan.functions = None   # a list or an array can change in place, unseen
        if _is_symbolic(value):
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
                if expr.has(sm.DiracDelta):
                    raise InputError(
                        f"the expression given for {name}, {expr}, contains an impulse "
                        "(DiracDelta): no integrator steps through one; give a short "
                        "smooth pulse of the same area instead")
                unknown = (expr.free_symbols | _functions(expr)) - allowed
                if unknown:
                    raise InputError(
                        f"the expression given for {name}, {expr}, uses "
                        f"{', '.join(sorted(map(str, unknown)))}: an input expression may "
                        "use the time, the states and constant symbols, but no other "
                        "function of time")
                plan.expressions[slot] = expr
        else:
            array = _as_numbers(value, names)
            if array.size == 1 and len(group) > 1:
                array = np.full(len(group), float(array.reshape(-1)[0]))  # one for each
            if array.size != len(group):
                raise InputError(
                    f"specifieds gives {array.size} value(s) for {_joined(names)}; "
                    f"expected {_expected(len(group))}")
            plan.constant[list(slots)] = array.reshape(-1)
    for slot, symbol in enumerate(symbols):
        if symbol not in given and _implementation(symbol) is not None:
            # Its Python implementation is its value: called like a user's f(x, t).
            _add_callable(plan, _implemented_callable(symbol, states, time), (slot,),
                          (symbol_name(symbol),), states, time, x0, t0, t_end, trace)
            plan.functions = None   # made anew at every call: never the same function
            given.add(symbol)
    _derive_prescribed(plan, given, symbols, states, time)
    if plan.expressions:   # equal numbers one parameter (see _parametrized_all)
        templates, parameters = _parametrized_all(tuple(sorted(plan.expressions.items())))
        plan.expressions.update(templates)
        plan.parameters.update(parameters)
    plan.missing = tuple(s for s in symbols if s not in given)
    return plan


def _derive_prescribed(plan: InputPlan, given: set, symbols: tuple, states: tuple,
                       time: sm.Symbol) -> None:
    """Fill the derivatives of a prescribed motion given as an expression of time.

    With ``beta'`` and ``beta''`` in the equations and only ``beta`` given as
    a SymPy expression (of time and constants), the derivatives are that
    expression differentiated; given values are never overridden. With a
    number for ``beta``, they are 0.0 (a constant does not move).
    """
    index = {s: i for i, s in enumerate(symbols)}
    for symbol in symbols:
        if symbol in given or not isinstance(symbol, sm.Derivative):
            continue
        base = symbol.expr
        if base not in given:
            continue
        slot = index[base]
        if slot in plan.expressions:
            expr = plan.expressions[slot]
            moving = expr.atoms(AppliedUndef) & set().union(
                *(s.atoms(AppliedUndef) for s in states))
            if moving:
                raise InputError(
                    f"{symbol_name(base)} is given as {expr}, which depends on the states, "
                    f"but the equations also need {symbol_name(symbol)}: give it too")
            derivative = expr.diff(time, symbol.derivative_count)
            if derivative.has(sm.DiracDelta):     # a jump: its rate is an impulse
                raise InputError(
                    f"{symbol_name(base)} is given as {expr}, which jumps, and the equations "
                    f"need {symbol_name(symbol)}, an impulse there ({derivative}): no "
                    "integrator steps through it. Give a smooth motion (a ramp, a "
                    f"tanh), or give {symbol_name(symbol)} too")
            if expr.has(*_MAY_JUMP):
                # SymPy differentiates a Piecewise branch by branch: a jump between
                # branches would lose its impulse without a word (floor, Mod, ... do
                # not differentiate at all)
                raise InputError(
                    f"{symbol_name(base)} is given as {expr}, and the equations need "
                    f"{symbol_name(symbol)}: multibody does not differentiate a "
                    "Piecewise, sign, floor, ceiling or Mod (a jump's rate is an impulse, "
                    f"which branch-by-branch derivatives drop). Give {symbol_name(symbol)} "
                    "too, or a smooth motion")
            plan.expressions[index[symbol]] = derivative
            given.add(symbol)
        elif not any(slot in c.slots for c in plan.callbacks):
            given.add(symbol)   # a constant base: its rates are exactly the 0.0 left


#: Functions through which an expression of time may jump.
_MAY_JUMP = (sm.Piecewise, sm.sign, sm.floor, sm.ceiling, sm.Mod, sm.frac)


def expression_symbols(specifieds: Mapping | None, time: sm.Symbol) -> set:
    """The constant symbols that the SymPy expressions among ``specifieds`` use.

    They are constants of the system like those of the equations (a feedback
    gain ``k_p`` in ``{F: -k_p * x}``): ``System.constants`` must give them.

    Examples
    --------
    >>> import sympy as sm, sympy.physics.mechanics as me
    >>> F = me.dynamicsymbols('F'); x = me.dynamicsymbols('x'); k_p = sm.Symbol('k_p')
    >>> expression_symbols({F: -k_p * x}, me.dynamicsymbols._t)
    {k_p}
    """
    found = set()
    for value in (specifieds or {}).values():
        if _is_symbolic(value):
            items = (np.asarray(value, dtype=object).reshape(-1)
                     if isinstance(value, (list, tuple, sm.MatrixBase, np.ndarray)) else [value])
            for item in items:
                if isinstance(item, sm.Basic):
                    found |= item.free_symbols
    found.discard(time)
    return found


@lru_cache(maxsize=512)
def _parametrized(expr: sm.Expr, prefix: str) -> tuple[sm.Expr, dict]:
    # The same input at every integrate(): taken apart once.
    return parametrize(expr, prefix)


@lru_cache(maxsize=256)
def _parametrized_all(expressions: tuple) -> tuple[dict, dict]:
    """``{slot: template}`` and ``{parameter: value}`` for ``((slot, expr), ...)``.

    Equal numbers are one parameter across the inputs: the seed's
    5 sin(2 pi t), 10 cos(2 pi t) then compile to one sincos of one argument
    (two separate calls were a fifth of the seed's run). A number changed
    later so that it equals another, or no longer does, compiles once more.
    """
    shared: dict[float, sm.Symbol] = {}
    templates: dict = {}
    parameters: dict = {}
    for slot, expr in expressions:
        template, found = _parametrized(expr, f"r{slot}")
        same = {symbol: shared.setdefault(value, symbol) for symbol, value in found.items()}
        renamed = {a: b for a, b in same.items() if a != b}
        templates[slot] = template.xreplace(renamed) if renamed else template
        parameters.update((b, found[a]) for a, b in same.items() if a == b)
    return templates, parameters


def _group(key) -> tuple:
    return tuple(key) if isinstance(key, tuple) else (key,)


def check_keys(specifieds: Mapping, symbols: Collection) -> None:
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
    >>> check_keys({G: 1.0}, (F,))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    multibody.errors.UnknownSymbolError: specifieds has the key G(t), ... inputs (they are: F)
    """
    given = set()
    for key in specifieds:
        for s in _group(key):
            resolve_key(s, symbols, "specifieds")
            if s in given:
                raise InputError(f"specifieds gives {s!r} more than once")
            given.add(s)


def _traced(function, n_values, states, time, x0, t0, t_end, first=None):
    return trace_callable(function, tuple(states), time, n_values, np.array(x0, dtype=float),
                          float(t0), t_end, first)


def _add_callable(plan: InputPlan, function: Callable, slots: tuple, names: tuple,
                  states: tuple, time, x0, t0: float, t_end: float | None,
                  trace: bool) -> None:
    """Plan ``function(x, t)`` for ``slots``: as traced expressions if it traces, else called."""
    callback = Callback(function, slots, names)
    # Called once at (x0, t0), traced or not: a trace reads text ('1') and
    # booleans as numbers, which a function's value must not be taken for.
    first = callback.check(x0, t0)
    # A table of time is what it says (np.searchsorted, which does not trace): not traced.
    traced = _traced(function, len(slots), states, time, x0, t0, t_end, first) \
        if trace and not isinstance(function, Tabulated) else None
    if plan.functions is not None:
        plan.functions.append((function, slots, names, traced, behaviour_key(function)))
    if traced is None:
        plan.callbacks.append(callback)
    else:
        plan.expressions.update(zip(slots, traced))


def still_holds(plan: InputPlan, states: tuple, time, x0: np.ndarray, t0: float,
                trace: bool, t_end: float | None) -> bool:
    """Whether ``plan``, from :func:`resolve_inputs` with these arguments, still holds.

    For a System whose inputs were not written to since (the caller knows
    that from the stamps of its dicts): every user function is called again
    as :func:`resolve_inputs` calls it (checked at ``(x0, t0)``, and traced
    again if it was traced: a number it reads may have changed) and must give
    the same plan. False for a plan that holds a value that can change
    unseen (a NumPy array, a list) or an implemented function's input.
    """
    if plan.functions is None:
        return False
    for function, slots, names, traced, key in plan.functions:
        if key is not None and _same_behaviour(key, function):
            continue    # the same calls would give the same values: not made again
        first = Callback(function, slots, names).check(x0, t0)
        # (the call of the check stands for one of the trace's at (x0, t0))
        again = _traced(function, len(slots), states, time, x0, t0, t_end, first) \
            if trace and not isinstance(function, Tabulated) else None
        if (again is None) != (traced is None):
            return False
        if again is not None and any(a is not b and a != b for a, b in zip(again, traced)):
            return False
    return True


def behaviour_key(function: Callable) -> tuple | None:
    """All that a plain function's values can depend on besides its arguments, or None.

    Its code, its defaults, the values in its closure and the objects its
    names are bound to, when each of them cannot change in place: numbers,
    strings, None, the modules ``numpy``, ``math`` and ``cmath`` (of which
    only ufuncs, constants and plain array functions are used) and pure
    builtins. A function that still has its key (:func:`_same_behaviour`:
    the very same objects) gives the same values for the same calls. None for anything else (a
    method, a callable object, a function that reads an array, a list, an
    object's attributes, a file, a random number or another function of the
    user's, or has functions of its own inside): such a function is called
    again at every run.

    Examples
    --------
    >>> import numpy as np
    >>> behaviour_key(lambda x, t: 2.0 * np.sin(t)) is not None
    True
    >>> gains = [2.0]
    >>> behaviour_key(lambda x, t: gains[0] * np.sin(t)) is None     # a list can change
    True
    >>> behaviour_key(lambda x, t: np.random.normal() * t) is None
    True
    """
    if type(function) is not types.FunctionType:
        return None
    code = function.__code__
    if function.__kwdefaults__ or any(isinstance(c, types.CodeType) for c in code.co_consts):
        return None
    defaults = function.__defaults__
    try:
        closure = tuple(cell.cell_contents for cell in function.__closure__ or ())
    except ValueError:       # a cell not filled yet
        return None
    if not all(map(_unchanging, defaults or ())) or not all(map(_unchanging, closure)):
        return None
    namespace = function.__globals__
    given = namespace.get("__builtins__", builtins)
    builtin = given.__dict__ if isinstance(given, types.ModuleType) else given
    modules = [v for v in (*(defaults or ()), *closure) if isinstance(v, types.ModuleType)]
    bound = []
    for name in code.co_names:      # names of globals and of attributes alike
        value = _bound(namespace, builtin, name)
        if value is _IMPURE or (name in namespace and not _unchanging(value)):
            return None             # open, input, print, eval, ...; a list, an array
        if isinstance(value, types.ModuleType):
            modules.append(value)
        bound.append(value)
    if modules and not _pure_attributes(code, tuple(modules)):
        return None
    return (code, defaults, namespace, given, builtin, closure, tuple(bound))


def _bound(namespace: dict, builtin: dict, name: str) -> object:
    """What ``name`` is bound to in a function's globals, else its builtins (_IMPURE: impure)."""
    value = namespace.get(name, _ABSENT)
    if value is _ABSENT and name in builtin:
        return builtin[name] if name in _PURE_BUILTINS else _IMPURE
    return value


def _same_behaviour(key: tuple, function: Callable) -> bool:
    """Whether ``function`` still has the :func:`behaviour_key` ``key``: the very same objects.

    Cheaper than a new key: the objects that are the same need no new check.
    """
    code, defaults, namespace, given, builtin, closure, bound = key
    if (getattr(function, "__code__", None) is not code or function.__defaults__ is not defaults
            or function.__globals__ is not namespace or function.__kwdefaults__):
        return False
    cells = function.__closure__ or ()
    if len(cells) != len(closure):
        return False
    for cell, value in zip(cells, closure):
        if cell.cell_contents is not value:
            return False
    if namespace.get("__builtins__", builtins) is not given:
        return False
    get = namespace.get
    for name, value in zip(function.__code__.co_names, bound):   # (the key's code)
        found = get(name, _ABSENT)      # _bound, inlined: a global is what most names are
        if found is not value and (found is not _ABSENT
                                   or _bound(namespace, builtin, name) is not value):
            return False
    return True


def _pure_attributes(code: types.CodeType, modules: tuple) -> bool:
    """Whether every name of ``code`` that is an attribute of NumPy is a pure one."""
    key = (code, modules)
    verdict = _PURE_ATTRIBUTES.get(key)
    if verdict is None:
        # Remembered: NumPy's module __getattr__ (for the names it has not) is slow.
        verdict = not any(
            module is np and name not in _PURE_NUMPY and not isinstance(
                getattr(module, name, None), (np.ufunc, float))
            and hasattr(module, name)
            for name in code.co_names for module in modules)
        if len(_PURE_ATTRIBUTES) > 1024:
            _PURE_ATTRIBUTES.clear()
        _PURE_ATTRIBUTES[key] = verdict
    return verdict


#: (code, modules) -> whether its NumPy attributes are pure (see _pure_attributes).
_PURE_ATTRIBUTES: dict = {}


_ABSENT, _IMPURE = object(), object()
_UNCHANGING = (int, float, complex, str, bytes, bool, type(None))
#: The modules a function of a behaviour_key may use (all of math and cmath is pure).
_MODULES = ("numpy", "math", "cmath")
_PURE_BUILTINS = frozenset({
    "abs", "float", "int", "complex", "bool", "min", "max", "round", "pow", "len", "sum",
    "range", "divmod", "tuple", "list", "zip", "enumerate", "isinstance", "map", "any", "all",
    "ValueError", "TypeError"})
#: NumPy's functions (beyond its ufuncs and constants) whose values are their arguments'.
_PURE_NUMPY = frozenset({
    "array", "asarray", "asanyarray", "ascontiguousarray", "atleast_1d", "ravel", "reshape",
    "squeeze", "transpose", "stack", "hstack", "vstack", "column_stack", "concatenate",
    "zeros", "ones", "zeros_like", "ones_like", "full", "full_like", "where", "clip", "dot",
    "sum", "prod", "mean", "amax", "amin", "max", "min", "round", "around", "interp",
    "piecewise", "select", "cross", "outer", "linalg", "float64", "newaxis"})


def _unchanging(value: object) -> bool:
    """A value that cannot change in place: a number, text, None or one of the modules."""
    if isinstance(value, types.ModuleType):
        return value.__name__ in _MODULES and sys.modules.get(value.__name__) is value
    return type(value) in _UNCHANGING or isinstance(value, (np.number, np.bool_))


def _implementation(symbol):
    """The Python implementation of an applied ``implemented_function``, else None."""
    if isinstance(symbol, AppliedUndef):
        return getattr(type(symbol), "_imp_", None)
    return None


def _implemented_callable(symbol: sm.Expr, states: tuple, time: sm.Symbol) -> Callable:
    """``f(x, t)`` calling the implementation of ``symbol``, an applied implemented function.

    Raises
    ------
    InputError
        If its arguments use anything but the states and the time (the
        implementation is called with those alone).
    """
    allowed = set(states) | {time}
    used = set()
    for arg in symbol.args:
        used |= arg.free_symbols | {f for f in _functions(arg) if _implementation(f) is None}
        used |= arg.atoms(sm.Derivative)
    unknown = used - allowed
    if unknown:
        raise InputError(
            f"{symbol} is an implemented_function whose arguments use "
            f"{', '.join(sorted(map(str, unknown)))}: multibody calls its implementation with "
            "the states and the time only. Give sys.specifieds[" + str(symbol) + "] as a "
            "function f(x, t) or a SymPy expression instead")
    plain = sm.symbols(f"_x0:{len(states)}")
    return sm.lambdify([plain, time], symbol.xreplace(dict(zip(states, plain))),
                       modules="numpy")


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
        if np.asarray(value).dtype.kind in "USOb" and not _all_numbers(value):
            raise TypeError      # text ('2.0', b'2') or booleans, which NumPy would convert
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise InputError(
            f"specifieds gives {value!r} for {_joined(names)}: not a number, an "
            "array, a callable f(x, t) or a SymPy expression") from error
    if not np.all(np.isfinite(array)):
        raise InputError(f"specifieds gives {value!r} for {_joined(names)}: not finite")
    return array


def _all_numbers(value) -> bool:
    """Whether every item of ``value`` is a real number (not text, not a bool)."""
    items = np.asarray(value, dtype=object).reshape(-1)
    return all(isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))
               for v in items)
