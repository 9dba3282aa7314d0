"""A straight-line program of small SymPy assignments, built one value at a time.

The recursive formulation never writes the mass matrix or the forcing as one
expression: every intermediate value (a rotation matrix entry, a component of
a partial velocity, a composite mass, a running force sum) is *emitted* as an
assignment ``z_i = expr`` whose right-hand side refers only to earlier
``z_j``, the states, constants, inputs and time. The program is what
:class:`~multibody.equations.EquationsOfMotion` carries as ``program`` and
what the code printers print statement by statement.

Emitting is hash-consed: the same expression emitted twice gives the same
symbol, which is all the common-subexpression elimination the recursion
needs (it never builds the repeated trees that ``sympy.cse`` has to find).

Examples
--------
>>> import sympy as sm
>>> x, y = sm.symbols('x y')
>>> prog = Program('z_')
>>> a = prog.emit(sm.sin(x) * y)
>>> b = prog.emit(sm.sin(x) * y)
>>> a == b, prog.assignments
(True, [(z_0, y*sin(x))])
>>> prog.emit(2 * x)                   # cheap: stays inline
2*x
"""

from __future__ import annotations

import sympy as sm

__all__ = ["Program", "add3", "cross3", "dot3", "matvec3", "mul", "scale3", "total", "ZERO3"]

ZERO3 = (sm.Integer(0),) * 3


def _cheap(expr: sm.Expr) -> bool:
    """An atom, or a number times an atom: not worth a statement of its own."""
    if expr.is_Atom:
        return True
    if expr.is_Mul and len(expr.args) == 2:
        a, b = expr.args
        return a.is_Number and b.is_Atom
    return False


class Program:
    """Ordered assignments ``[(symbol, expr), ...]`` with hash-consing.

    Parameters
    ----------
    prefix : str
        Names of the intermediates: ``prefix0, prefix1, ...`` (real symbols;
        the names are deterministic, so the program hashes the same in every
        process).
    """

    def __init__(self, prefix: str):
        self.prefix = prefix
        self.assignments: list[tuple[sm.Symbol, sm.Expr]] = []
        self._memo: dict[sm.Expr, sm.Symbol] = {}

    def emit(self, expr) -> sm.Expr:
        """A symbol whose value is ``expr`` (or ``expr`` itself when it is cheap)."""
        expr = sm.sympify(expr)
        if _cheap(expr):
            return expr
        symbol = self._memo.get(expr)
        if symbol is None:
            symbol = sm.Symbol(f"{self.prefix}{len(self.assignments)}", real=True)
            self.assignments.append((symbol, expr))
            self._memo[expr] = symbol
        return symbol

    def emit3(self, vector) -> tuple:
        """:meth:`emit` of each of three components."""
        return tuple(self.emit(c) for c in vector)

    def __len__(self) -> int:
        return len(self.assignments)


# -- 3-vectors as tuples of expressions (no emission: callers decide) -------------------
# Zeros and ones are skipped before SymPy sees them (SymPy's zero and one are
# singletons): building a product or a sum is most of the forming's time, and
# a chain's vectors are mostly zeros (planar links, diagonal inertias).

_Z, _1 = sm.S.Zero, sm.S.One


def mul(a, b) -> sm.Expr:
    """``a * b``, with no SymPy product where one is 0 or 1."""
    if a is _Z or b is _Z:
        return _Z
    if a is _1:
        return b
    if b is _1:
        return a
    return a * b


def total(terms) -> sm.Expr:
    """The sum of ``terms``, built once (no SymPy sum of zeros or of one term)."""
    live = [x for x in terms if x is not _Z]
    if not live:
        return _Z
    return live[0] if len(live) == 1 else sm.Add(*live)


def add3(a, b) -> tuple:
    return (total((a[0], b[0])), total((a[1], b[1])), total((a[2], b[2])))


def scale3(s, a) -> tuple:
    return (mul(s, a[0]), mul(s, a[1]), mul(s, a[2]))


def dot3(a, b) -> sm.Expr:
    return total((mul(a[0], b[0]), mul(a[1], b[1]), mul(a[2], b[2])))


def cross3(a, b) -> tuple:
    return (total((mul(a[1], b[2]), -mul(a[2], b[1]))),
            total((mul(a[2], b[0]), -mul(a[0], b[2]))),
            total((mul(a[0], b[1]), -mul(a[1], b[0]))))


def matvec3(m, v) -> tuple:
    """``m @ v`` for a 3x3 ``m`` given as three rows."""
    return tuple(total((mul(m[i][0], v[0]), mul(m[i][1], v[1]), mul(m[i][2], v[2])))
                 for i in range(3))
