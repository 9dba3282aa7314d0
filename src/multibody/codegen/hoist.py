"""Pull the parts that depend only on the constants out of the right-hand side.

Kane's equations come out as long expanded sums such as ``c*m1 + c*m2 + ...
+ c*m32``: for a 32-link pendulum most of the multiplications are by
constants. :func:`hoist_constants` rewrites each sum, grouping its terms by
their varying factor (``c*(m1 + ... + m32)``), and replaces every maximal
subexpression free of the states, inputs and time by a new symbol ``k_i``.
The ``k_i`` are computed once per integration instead of once per
evaluation, and the grouped sums cost one multiplication instead of 32.

Only numeric expressions (:class:`sympy.Expr`) are hoisted: the pairs and
conditions of a ``Piecewise`` (``ExprCondPair``, relations such as ``a > 0``,
``True``) are not numbers, and ``Piecewise`` rejects a symbol in their place,
so the pass recurses into them instead.

Each distinct node of the expression DAG is visited once (memoized by
identity), so the pass is linear in the size of the DAG.

Examples
--------
>>> import sympy as sm
>>> x, m1, m2 = sm.symbols('x m1 m2')
>>> exprs, constants = hoist_constants([x*m1 + x*m2 + m1*m2], {x})
>>> exprs, constants
([k_0 + k_1*x], {k_0: m1*m2, k_1: m1 + m2})
"""

from __future__ import annotations

import sys
from collections.abc import Iterable

import sympy as sm
from sympy.functions.elementary.piecewise import ExprCondPair
from sympy.logic.boolalg import Boolean

__all__ = ["hoist_constants"]


def _hoistable(expr) -> bool:
    """Whether ``expr`` may be replaced by a real symbol: a number-valued expression.

    Booleans and relations are not ``Expr`` in SymPy, but be explicit: a
    condition or an ``ExprCondPair`` replaced by a symbol makes ``Piecewise``
    raise TypeError.
    """
    return (isinstance(expr, sm.Expr)
            and not isinstance(expr, (Boolean, sm.core.relational.Relational, ExprCondPair)))


def _part(cls, args: list):
    """``cls(*args)`` for ``args`` taken from one canonical ``Add`` or ``Mul``, in order.

    They are sorted and combined already, so the node is made as it is,
    without SymPy's flatten (most of the hoisting's time). A number times a
    sum is the exception: ``Mul`` distributes it (``2*(x + y)`` is
    ``2*x + 2*y``), so that goes through ``cls`` itself.
    """
    if not args:
        return cls.identity
    if len(args) == 1:
        return args[0]
    if cls is sm.Mul and len(args) == 2 and any(a.is_Number for a in args) \
            and any(a.is_Add for a in args):
        return cls(*args)
    return cls._from_args(args)


def _times(constant, moving):
    """``constant * moving``: a constant factor put first in a varying product.

    Nothing of ``moving`` (varying) can combine with it, so the product is
    made as it is unless a number is involved (SymPy multiplies numbers,
    and distributes one over a sum).
    """
    if constant is sm.S.One:
        return moving
    if constant.is_Number or moving.is_Number or moving.is_Add or \
            (moving.is_Mul and moving.args[0].is_Number):
        return constant * moving
    return sm.Mul._from_args((constant, *moving.args) if moving.is_Mul else (constant, moving))


class _Hoister:
    def __init__(self, variables: set, prefix: str):
        self.variables = variables
        self.prefix = prefix
        self._varying: dict[int, bool] = {}
        self._rewritten: dict[int, sm.Basic] = {}
        self._keep: list = []   # keeps visited nodes alive so id()s stay unique
        self._parts: dict = {}
        self.constants: dict[sm.Basic, sm.Symbol] = {}

    def varying(self, expr) -> bool:
        key = id(expr)
        found = self._varying.get(key)
        if found is None:
            if expr.is_Atom:
                found = expr in self.variables
            else:
                found = any(self.varying(a) for a in expr.args)
            self._varying[key] = found
            self._keep.append(expr)
        return found

    def constant(self, expr) -> sm.Basic:
        """A symbol standing for the constant ``expr`` (numbers and symbols stay)."""
        if expr.is_Atom:
            return expr
        symbol = self.constants.get(expr)
        if symbol is None:
            symbol = sm.Symbol(f"{self.prefix}{len(self.constants)}", real=True)
            self.constants[expr] = symbol
        return symbol

    def _split(self, term):
        """``term = coefficient * varying part`` with a constant coefficient."""
        if term.is_Mul:
            fixed = [a for a in term.args if not self.varying(a)]
            if fixed:
                moving = [a for a in term.args if self.varying(a)]
                return _part(sm.Mul, fixed), _part(sm.Mul, moving)
        return sm.Integer(1), term

    def _rewrite_part(self, moving):
        """:meth:`rewrite` of a varying part made by :meth:`_split` (a new node each
        time, so kept by value: the same part recurs in many sums)."""
        done = self._parts.get(moving)
        if done is None:
            done = self._parts[moving] = self.rewrite(moving)
        return done

    def rewrite(self, expr):
        key = id(expr)
        done = self._rewritten.get(key)
        if done is not None:
            return done
        if expr.is_Atom:
            result = expr
        elif not self.varying(expr) and _hoistable(expr):
            result = self.constant(expr)
        elif not _hoistable(expr):
            # A condition or an (expression, condition) pair: keep the node,
            # hoist the numbers inside it.
            result = expr.func(*[self.rewrite(a) for a in expr.args])
        elif expr.is_Add:
            fixed: list = []
            groups: dict = {}
            for term in expr.args:
                if not self.varying(term):
                    fixed.append(term)
                else:
                    coefficient, moving = self._split(term)
                    groups.setdefault(moving, []).append(coefficient)
            terms = [self.constant(_part(sm.Add, fixed))] if fixed else []
            for moving, coefficients in groups.items():
                terms.append(_times(self.constant(sm.Add(*coefficients)),
                                    self._rewrite_part(moving)))
            result = sm.Add(*terms)
        elif expr.is_Mul:
            fixed = [a for a in expr.args if not self.varying(a)]
            moving = [self.rewrite(a) for a in expr.args if self.varying(a)]
            result = sm.Mul(self.constant(_part(sm.Mul, fixed)) if fixed else 1, *moving)
        else:
            result = expr.func(*[self.rewrite(a) for a in expr.args])
        self._rewritten[key] = result
        self._keep.append(expr)
        return result


def hoist_constants(expressions: Iterable[sm.Expr], variables: set,
                    prefix: str = "k_") -> tuple[list[sm.Expr], dict[sm.Symbol, sm.Expr]]:
    """Rewrite ``expressions`` with their constant parts named.

    Parameters
    ----------
    expressions : iterable of sympy.Expr
    variables : set of sympy.Symbol
        What varies during an integration (states, inputs, time); every
        other symbol is a constant.
    prefix : str
        Names of the new symbols: ``k_0, k_1, ...``.

    Returns
    -------
    rewritten : list of sympy.Expr
        Equal to ``expressions`` once each ``k_i`` is replaced by its value.
    constants : dict
        ``{k_i: constant expression}`` in order of creation.
    """
    hoister = _Hoister(set(variables), prefix)
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 20000))
    try:
        rewritten = [hoister.rewrite(sm.sympify(e)) for e in expressions]
    finally:
        sys.setrecursionlimit(limit)
    return rewritten, {symbol: expr for expr, symbol in hoister.constants.items()}
