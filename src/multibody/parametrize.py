"""An expression's numbers as run-time parameters: new numbers reuse the compiled code.

:func:`parametrize` is what lets ``5 sin(2 t)`` and ``6 sin(3 t)`` be one compiled
function: the inputs (:mod:`multibody.inputs`), their tracer
(:mod:`multibody.tracing`) and the events (:mod:`multibody.events`) take their
numbers out with it.
"""

from __future__ import annotations

import sympy as sm
from sympy.core.function import AppliedUndef

__all__ = ["parametrize"]


#: The dummy index of the parameter symbols :func:`parametrize` makes: fixed, so
#: the same input gives the same compiled code in every process.
_PARAMETER_INDEX = 73_019_417


def parametrize(expr: sm.Expr, prefix: str) -> tuple[sm.Expr, dict]:
    """``expr`` with its numbers replaced by parameter symbols, and their values.

    The compiled code then takes the numbers at run time, like the
    constants: ``5 sin(2 t)`` and ``6 sin(3 t)`` are one compiled function,
    so a sweep over an amplitude written into an input never recompiles.
    Numbers that shape the expression stay: 0, 1 and -1, and rational
    exponents (``x**2``, ``sqrt(x)``).

    Parameters
    ----------
    expr : sympy.Expr
    prefix : str
        Names the parameters (``{prefix}_0``, ...: SymPy Dummy symbols, printed
        with a leading underscore, never equal to a user's symbol), one per slot.

    Returns
    -------
    template : sympy.Expr
    values : dict
        ``{parameter symbol: float}``.

    Examples
    --------
    >>> import sympy as sm
    >>> t = sm.Symbol('t')
    >>> template, values = parametrize(5 * sm.sin(2 * t) + t**2, 'r0')
    >>> template
    _r0_0*sin(_r0_1*t) + t**2
    >>> sorted(values.values())
    [2.0, 5.0]
    """
    values: dict = {}

    def number(value) -> sm.Symbol:
        symbol = sm.Dummy(f"{prefix}_{len(values)}", real=True, dummy_index=_PARAMETER_INDEX)
        values[symbol] = float(value)
        return symbol

    def walk(node):
        if node.is_Number:
            if node in (sm.S.Zero, sm.S.One, sm.S.NegativeOne) or not node.is_finite:
                return node
            return number(node)
        if not node.args or isinstance(node, (AppliedUndef, sm.Derivative)):
            return node
        if node.is_Pow and node.exp.is_Rational:
            return node.func(walk(node.base), node.exp)
        args = tuple(walk(a) for a in node.args)
        return node.func(*args) if args != node.args else node

    return walk(sm.sympify(expr)), values
