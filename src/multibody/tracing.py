"""Turning a user's input function ``f(x, t)`` into SymPy expressions, when that is safe.

A specified input given as a Python function is called back from the
integrator at every step, which costs a trip into Python each time. Many such
functions are plain elementwise NumPy math of the state and time, like the
seed's ``5 sin(2 pi t)``; :func:`trace_callable` calls such a function once with
*proxy* arguments whose arithmetic builds SymPy expressions, so the engine can
compile the input in with the equations.

Tracing never changes what the user computes: the traced expressions are
accepted only if they reproduce the function's own values, to 1e-12
relative, at the initial state and time and at a few deterministic
pseudo-random states and times across the integration span. Anything the
proxies cannot follow makes tracing give up and the function stays a
callback: comparisons and branches (``if t > 1``, ``min(t, 5)``,
``np.where``), conversions to ``float``/``int`` (also filling a float array:
``r = np.zeros(2); r[0] = np.sin(t)``), ``math`` functions, interpolation
tables (``np.interp``), unknown ufuncs, in-place ``out=`` arguments, a value
that is not finite at a sample point, and any exception at all. A function whose values depend on
something else than ``(x, t)`` (random noise, a counter) fails the sample
check.

A successful trace is remembered per function (weakly: it goes with the
function) and, at every later ``integrate()``, checked again before it is
used (at the initial point and ``N_RECHECK`` of the samples, against the
remembered values of the trace): only the proxy call and the SymPy part are
saved, and the check is never skipped. If the function's values changed (it
reads a gain that a parameter sweep varies, say), it is traced again: its new
numbers are runtime parameters of the same compiled code
(:func:`multibody.parametrize.parametrize`), so no value recompiles anything. A
function whose *form* changes (a new compiled model each time) becomes a
callback after :data:`MAX_RETRACES` new forms.

Side effects: a traced function is called a few more times at setup (once
with the proxies, then at the initial point and at ``N_SAMPLES`` more) and then
never again during the integration. A function that must run at every step
(logging, counting) should be given with tracing turned off
(``System.trace_inputs = False``).
"""

from __future__ import annotations

import contextlib
import math
import operator
import weakref
from collections.abc import Callable, Sequence
from functools import lru_cache

import numpy as np
import sympy as sm
from sympy.core.function import AppliedUndef

from .parametrize import parametrize

__all__ = ["MAX_RETRACES", "N_SAMPLES", "RTOL", "trace_callable"]

#: Sample points, beyond the initial one, at which a trace is checked.
N_SAMPLES = 8
#: ... and at which a remembered trace is checked again, at every integrate().
N_RECHECK = 2
#: Relative agreement the traced form must have with the function.
RTOL = 1e-12


class _Untraceable(Exception):
    """The function did something the proxies cannot turn into an expression."""


# NumPy ufunc name -> how to build the SymPy expression from the arguments.
_UNARY: dict[str, Callable] = {
    "negative": operator.neg, "positive": operator.pos,
    "absolute": sm.Abs, "fabs": sm.Abs, "sign": sm.sign,
    "sqrt": sm.sqrt,
    "square": lambda a: a**2, "reciprocal": lambda a: 1 / a,
    "exp": sm.exp, "exp2": lambda a: 2**a, "expm1": lambda a: sm.exp(a) - 1,
    "log": sm.log, "log2": lambda a: sm.log(a, 2), "log10": lambda a: sm.log(a, 10),
    "log1p": lambda a: sm.log(1 + a),
    "sin": sm.sin, "cos": sm.cos, "tan": sm.tan,
    "arcsin": sm.asin, "arccos": sm.acos, "arctan": sm.atan,
    "sinh": sm.sinh, "cosh": sm.cosh, "tanh": sm.tanh,
    "arcsinh": sm.asinh, "arccosh": sm.acosh, "arctanh": sm.atanh,
    "deg2rad": lambda a: a * (np.pi / 180.0), "radians": lambda a: a * (np.pi / 180.0),
    "rad2deg": lambda a: a * (180.0 / np.pi), "degrees": lambda a: a * (180.0 / np.pi),
}
_BINARY: dict[str, Callable] = {
    "add": operator.add, "subtract": operator.sub, "multiply": operator.mul,
    "true_divide": operator.truediv, "divide": operator.truediv,
    "power": operator.pow, "float_power": operator.pow,
    "arctan2": sm.atan2, "hypot": lambda a, b: sm.sqrt(a**2 + b**2),
    "maximum": sm.Max, "minimum": sm.Min, "fmax": sm.Max, "fmin": sm.Min,
}
# Rounded Python floats are kept at 17 significant digits so they print, and
# therefore compile, to exactly the same double.
_DIGITS = 17


def _number(value) -> sm.Expr:
    if isinstance(value, (bool, np.bool_)):
        raise _Untraceable("a boolean in the arithmetic")
    if isinstance(value, (int, np.integer)):
        return sm.Integer(int(value))
    if isinstance(value, (float, np.floating)):
        return sm.Float(float(value), _DIGITS)
    raise _Untraceable(f"an operand of type {type(value).__name__}")


def _expr(value) -> sm.Expr:
    return value.expr if isinstance(value, _Traced) else _number(value)


class _Traced:
    """A number whose arithmetic records a SymPy expression.

    NumPy calls :meth:`__array_ufunc__` for ``np.sin(t)`` on a proxy itself,
    and, for object arrays of proxies (the state ``x``), the method named
    after the ufunc on each element (``x.sin()``): both are provided. Every
    operation that would need an actual number raises :class:`_Untraceable`.
    """

    __slots__ = ("expr",)
    __array_priority__ = 1000  # so ndarray operators defer to the proxy

    def __init__(self, expr: sm.Expr):
        self.expr = expr

    # -- arithmetic --------------------------------------------------------------
    def _binary(self, other, op, reflected=False):
        if isinstance(other, np.ndarray):
            return NotImplemented  # let the array apply the operation elementwise
        a, b = _expr(self), _expr(other)
        return _Traced(op(b, a) if reflected else op(a, b))

    def __add__(self, other): return self._binary(other, operator.add)
    def __radd__(self, other): return self._binary(other, operator.add, True)
    def __sub__(self, other): return self._binary(other, operator.sub)
    def __rsub__(self, other): return self._binary(other, operator.sub, True)
    def __mul__(self, other): return self._binary(other, operator.mul)
    def __rmul__(self, other): return self._binary(other, operator.mul, True)
    def __truediv__(self, other): return self._binary(other, operator.truediv)
    def __rtruediv__(self, other): return self._binary(other, operator.truediv, True)
    def __pow__(self, other): return self._binary(other, operator.pow)
    def __rpow__(self, other): return self._binary(other, operator.pow, True)
    def __neg__(self): return _Traced(-self.expr)
    def __pos__(self): return self
    def __abs__(self): return _Traced(sm.Abs(self.expr))

    # -- what needs a number: give up --------------------------------------------
    def _refuse(self, *args, **kwargs):
        raise _Untraceable("a comparison, branch or conversion to a number")

    __lt__ = __le__ = __gt__ = __ge__ = __eq__ = __ne__ = _refuse
    __bool__ = __float__ = __int__ = __index__ = __complex__ = _refuse
    __floordiv__ = __rfloordiv__ = __mod__ = __rmod__ = __divmod__ = _refuse
    __round__ = __trunc__ = __floor__ = __ceil__ = _refuse
    __hash__ = None  # type: ignore[assignment]

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        if method != "__call__" or kwargs:
            raise _Untraceable(f"np.{ufunc.__name__}.{method} or its keywords {list(kwargs)}")
        if any(isinstance(i, np.ndarray) for i in inputs):
            # Mixed with an array: apply elementwise over object arrays, which
            # calls back into the proxies' methods below.
            return ufunc(*(np.asarray(i, dtype=object) if isinstance(i, _Traced) else i
                           for i in inputs))
        return _apply(ufunc.__name__, inputs)

    def __repr__(self) -> str:
        return f"_Traced({self.expr})"


def _apply(name: str, inputs: Sequence) -> _Traced:
    args = [_expr(i) for i in inputs]
    if len(args) == 1 and name in _UNARY:
        return _Traced(_UNARY[name](args[0]))
    if len(args) == 2 and name in _BINARY:
        return _Traced(_BINARY[name](args[0], args[1]))
    raise _Untraceable(f"np.{name}")


def _add_object_loop_methods():
    # NumPy's object-dtype loop for np.sin calls element.sin(), and so on.
    for name in _UNARY:
        if not hasattr(_Traced, name):
            setattr(_Traced, name, lambda self, _n=name: _apply(_n, (self,)))
    for name in _BINARY:
        if not hasattr(_Traced, name):
            setattr(_Traced, name, lambda self, other, _n=name: _apply(_n, (self, other)))


_add_object_loop_methods()


def _call_with_proxies(function: Callable, states: tuple, time: sm.Symbol,
                       n_values: int) -> list[sm.Expr] | None:
    x = np.empty(len(states), dtype=object)
    for i, s in enumerate(states):
        x[i] = _Traced(s)
    result = function(x, _Traced(time))
    if isinstance(result, (list, tuple)):
        result = np.array(result, dtype=object)
    values = np.asarray(result, dtype=object)
    if values.ndim > 1 or values.size != n_values:
        return None
    out = [_expr(v) for v in values.reshape(-1)]
    if any(not isinstance(e, sm.Expr) for e in out):
        return None
    symbols = {time}.union(*(s.free_symbols for s in states))
    functions = _inner(set(states))
    for e in out:
        if e.has(sm.zoo, sm.nan, sm.oo, -sm.oo, sm.I):
            return None
        # Only the states and the time: anything else came from outside (x, t).
        if e.free_symbols - symbols or e.atoms(AppliedUndef) - functions:
            return None
    return out


def _inner(states: set) -> set:
    # A state may be Derivative(q(t), t) (Lagrange's speeds): q(t) is inside.
    found = set(states)
    for s in states:
        found |= s.atoms(AppliedUndef)
    return found


def _sample_points(x0: np.ndarray, t0: float, t_end: float | None):
    """The initial point and ``N_SAMPLES`` reproducible ones around it."""
    return [(x.copy(), t) for x, t in _points(x0.tobytes(), len(x0), float(t0),
                                              None if t_end is None else float(t_end))]


@lru_cache(maxsize=64)
def _points(x0_bytes: bytes, n: int, t0: float, t_end: float | None) -> tuple:
    x0 = np.frombuffer(x0_bytes, dtype=float, count=n)
    rng = np.random.default_rng(20260312)  # fixed: the same check in every run
    span = (t_end - t0) if t_end is not None and t_end > t0 else 10.0
    scale = np.maximum(1.0, np.abs(x0))
    points = [(x0.copy(), float(t0))]
    points.extend((x0 + scale * rng.standard_normal(x0.size),
                   float(t0 + span * rng.uniform(0.0, 1.0))) for _ in range(N_SAMPLES))
    return tuple(points)


@lru_cache(maxsize=256)
def _expected(exprs: tuple, states: tuple, time, x0_bytes: bytes, t0: float,
              t_end: float | None, count: int) -> np.ndarray:
    """The traced expressions at the first ``count`` sample points, shape (count, values).

    Remembered: a trace that is checked again at every ``integrate()`` is
    evaluated once per initial point.
    """
    points = _points(x0_bytes, len(states), t0, t_end)[:count]
    columns = {s: np.array([xs[i] for xs, _ in points]) for i, s in enumerate(states)}
    columns[time] = np.array([ts for _, ts in points])
    with np.errstate(all="ignore"):
        memo: dict = {}
        return np.column_stack([np.broadcast_to(_evaluate(e, columns, memo), (count,))
                                for e in exprs])


def _agrees(traced: np.ndarray, actual: np.ndarray) -> bool:
    """Shape ``(points, values)``: equal to RTOL relative, per value."""
    if traced.shape != actual.shape:
        return False
    return _rows_agree(traced.tolist(), actual.tolist())


def _rows_agree(rows_t: list, rows_a: list) -> bool:
    """:func:`_agrees` on the rows as lists of floats (of the same lengths)."""
    # In Python floats, in plain loops: a few points and values, where NumPy's
    # per-call cost was most of the check that runs at every integrate().
    isfinite = math.isfinite
    for row in rows_t:
        for v in row:
            if not isfinite(v):
                return False
    # Relative to each value, with a floor relative to the largest of that
    # output, so a value that crosses zero (a sine) is not held to an
    # impossible standard. No absolute floor: tiny values (noise of 1e-13)
    # must agree as well as large ones. (A NaN in actual fails its own test.)
    floors = [RTOL * max([0.0, *map(abs, column)]) for column in zip(*rows_a)]
    for row_t, row_a in zip(rows_t, rows_a):
        for t, a, floor in zip(row_t, row_a, floors):
            if not abs(t - a) <= RTOL * abs(a) + floor:
                return False
    return True


def trace_callable(function: Callable, states: tuple, time: sm.Symbol, n_values: int,
                   x0: np.ndarray | None = None, t0: float = 0.0,
                   t_end: float | None = None, first: np.ndarray | None = None
                   ) -> list[sm.Expr] | None:
    """SymPy expressions equal to ``function(x, t)``, or None if that cannot be shown.

    Parameters
    ----------
    function : callable
        ``f(x, t)`` returning ``n_values`` numbers (a scalar if one).
    states : tuple
        The state symbols, in the order of ``x``.
    time : sympy.Symbol
        The time symbol.
    n_values : int
        How many values ``function`` returns.
    x0 : numpy.ndarray, optional
        Initial state (zeros if not given); the check starts from it.
    t0, t_end : float, optional
        Start and end of the integration span the check samples times in
        (``t0`` to ``t0 + 10`` if ``t_end`` is not given).
    first : numpy.ndarray, optional
        ``function(x0, t0)`` as the caller already called it (flat floats):
        it stands for the second of the two calls at the initial point,
        which is then not made.

    Returns
    -------
    list of sympy.Expr or None
        One expression in ``states`` and ``time`` per value, or None if the
        function is not plain elementwise math of ``(x, t)`` or the traced
        form does not reproduce its values at every sample point.

    Notes
    -----
    ``function`` is called ``3 + N_SAMPLES`` times: once with proxies, then
    twice at the initial point (once fewer with ``first``) and at ``N_SAMPLES``
    more. A remembered trace skips the proxy call and is checked at the
    initial point (``first`` is its value there, if given) and ``N_RECHECK``
    more. A remembered trace that no longer reproduces the function's values
    (a number it reads has changed) is traced again, up to
    :data:`MAX_RETRACES` times.

    Examples
    --------
    >>> import numpy as np, sympy as sm
    >>> t, q = sm.symbols('t q')
    >>> trace_callable(lambda x, t: 2.0 * np.sin(t) + x[0], (q,), t, 1)
    [q + 2.0*sin(t)]
    >>> trace_callable(lambda x, t: 1.0 if t > 1 else 0.0, (q,), t, 1) is None
    True
    """
    x0 = np.zeros(len(states)) if x0 is None else np.asarray(x0, dtype=float)
    states = tuple(states)
    key = (states, time, n_values)
    remembered = _remembered(function).get(key)
    if remembered is _VARIES:
        return None
    if remembered is not None:
        exprs, retraces = remembered
        # Checked again at fewer points: a changed number shows at any of them.
        if _verified(function, exprs, states, time, x0, t0, t_end, N_RECHECK, first,
                     twice=False):
            return list(exprs)
        # Its values changed since the trace: it reads a number that is being
        # varied (a gain in a closure). Traced again, the new number is a runtime
        # parameter of the same compiled code (inputs.parametrize), so a sweep
        # over it does not recompile. A function whose *form* keeps changing
        # becomes a callback after MAX_RETRACES.
        if retraces >= MAX_RETRACES:
            _remember(function, key, _VARIES)
            return None
    else:
        retraces = -1
    try:
        with np.errstate(all="ignore"):
            exprs = _call_with_proxies(function, states, time, n_values)
    except Exception:  # _Untraceable, or anything the function itself raised
        return None
    if exprs is None or not _verified(function, exprs, states, time, x0, t0, t_end,
                                      first=first):
        if retraces >= 0:
            _remember(function, key, _VARIES)
        return None
    # Only a new form counts: new numbers in the same form reuse the compiled code.
    new_form = remembered is None or _forms(exprs) != _forms(remembered[0])
    _remember(function, key, (tuple(exprs), retraces + 1 if new_form else retraces))
    return exprs


def _forms(exprs) -> tuple:
    """The expressions with their numbers taken out: what the compiled code depends on."""
    return tuple(parametrize(e, "f")[0] for e in exprs)


# function -> {(states, time, n_values): (traced expressions, times traced again),
# or _VARIES}; weak, so a trace lives exactly as long as its function.
_VARIES = object()  # the function cannot be traced reliably: keep it a callback
#: How many new forms (not new numbers) a function's trace may take before it
#: is left a callback: each new form is a new compiled model.
MAX_RETRACES = 4
_TRACES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _remembered(function) -> dict:
    try:
        return _TRACES.get(function, {})
    except TypeError:  # not weak-referenceable or not hashable: never remembered
        return {}


def _remember(function, key, record) -> None:
    with contextlib.suppress(TypeError):   # not weak-referenceable or not hashable
        _TRACES.setdefault(function, {})[key] = record


def _verified(function, exprs, states, time, x0, t0, t_end, samples: int = N_SAMPLES,
              first: np.ndarray | None = None, twice: bool = True) -> bool:
    """Whether ``function`` gives what ``exprs`` do at the initial point and ``samples`` more.

    ``first``: the function's value at the initial point, from the caller's
    own call there. With ``twice`` (a new trace) the function must give it
    again there (it is then called there once here); without (a remembered
    trace checked again: a changed number or a noise shows at the samples),
    ``first`` is its value there.
    """
    key = (x0.tobytes(), float(t0), None if t_end is None else float(t_end))
    points = _points(key[0], len(x0), *key[1:])[:1 + samples]
    try:
        traced = _expected(tuple(exprs), tuple(states), time, *key, 1 + samples)
        with np.errstate(all="ignore"):
            actual = [first] if first is not None and not twice else []
            once = bool(actual)
            actual += [np.asarray(function(xs.copy(), ts), dtype=float).reshape(-1)
                       for xs, ts in points[len(actual):]]
            # Twice at the same point: a function of (x, t) alone gives the same
            # numbers; noise or a counter does not.
            again = None if once else first if first is not None else np.asarray(
                function(points[0][0].copy(), points[0][1]), dtype=float).reshape(-1)
        size = len(exprs)
        if any(a.shape != (size,) for a in actual):
            return False
        rows = [a.tolist() for a in actual]
        if again is not None and again.tolist() != rows[0]:   # as np.array_equal: NaN is unequal
            return False
        return traced.shape == (len(rows), size) and _rows_agree(traced.tolist(), rows)
    except Exception:  # _Untraceable from _evaluate, or the function failing
        return False


# SymPy function -> the NumPy function with the same meaning, for the check.
_NUMPY = {
    sm.sin: np.sin, sm.cos: np.cos, sm.tan: np.tan, sm.asin: np.arcsin,
    sm.acos: np.arccos, sm.atan: np.arctan, sm.sinh: np.sinh, sm.cosh: np.cosh,
    sm.tanh: np.tanh, sm.asinh: np.arcsinh, sm.acosh: np.arccosh, sm.atanh: np.arctanh,
    sm.exp: np.exp, sm.Abs: np.abs, sm.sign: np.sign, sm.atan2: np.arctan2,
}


def _evaluate(expr: sm.Expr, columns: dict, memo: dict):
    """``expr`` in double precision at all sample points, walking its tree.

    Far cheaper than :func:`sympy.lambdify` (no printing, no ``exec``), which
    matters because the check runs at every ``integrate()``. A node it does
    not know makes the trace rejected, never accepted.
    """
    if expr in columns:
        return columns[expr]
    if expr in memo:
        return memo[expr]
    if expr.is_Number:
        value = float(expr)
    elif expr.is_Add:
        value = sum(_evaluate(a, columns, memo) for a in expr.args)
    elif expr.is_Mul:
        value = 1.0
        for a in expr.args:
            value = value * _evaluate(a, columns, memo)
    elif expr.is_Pow:
        base, exponent = (_evaluate(a, columns, memo) for a in expr.args)
        value = np.power(base, exponent)
    elif isinstance(expr, sm.log) and len(expr.args) == 1:
        value = np.log(_evaluate(expr.args[0], columns, memo))
    elif isinstance(expr, (sm.Max, sm.Min)):
        combine = np.maximum if isinstance(expr, sm.Max) else np.minimum
        args = [_evaluate(a, columns, memo) for a in expr.args]
        value = args[0]
        for a in args[1:]:
            value = combine(value, a)
    elif type(expr) in _NUMPY:
        value = _NUMPY[type(expr)](*(_evaluate(a, columns, memo) for a in expr.args))
    else:
        raise _Untraceable(f"cannot check {type(expr).__name__}")
    memo[expr] = value
    return value
