"""One expression as C99: the printers that the model's C sources are written with.

:class:`FastPrinter` prints the node types the equations are mostly made of
(sums, products, powers, numbers, symbols, elementary functions) directly;
:class:`ArrayCPrinter`, SymPy's C99 printer with the plain symbols named as array
elements (:func:`_names`), prints the rest and is what the sources use. A printer
prints expressions only: the statements and functions around them are
:mod:`multibody.codegen.c_printer`'s and :mod:`multibody.codegen.program_c`'s.

Examples
--------
>>> import sympy as sm
>>> x, y = sm.symbols("x y")
>>> ArrayCPrinter({x: "x[0]", y: "x[1]"}).doprint(sm.sin(x) * y**2 + 1)
'1.0 + (x[1]*x[1])*sin(x[0])'
"""

from __future__ import annotations

import sympy as sm
from sympy.printing.c import C99CodePrinter
from sympy.printing.precedence import precedence

from ..equations import EquationsOfMotion

__all__ = ["ArrayCPrinter", "FastPrinter"]


_FUNCTIONS = {sm.sin: "sin", sm.cos: "cos", sm.tan: "tan", sm.exp: "exp", sm.log: "log",
              sm.asin: "asin", sm.acos: "acos", sm.atan: "atan", sm.sinh: "sinh",
              sm.cosh: "cosh", sm.tanh: "tanh", sm.Abs: "fabs", sm.atan2: "atan2"}


class FastPrinter:
    """C for the few node types a program's small expressions are made of.

    SymPy's C99 printer costs about a millisecond per statement here (a
    second for a 32-link chain); this one prints ``Add``, ``Mul``, ``Pow``,
    numbers, symbols and the elementary functions directly, always with
    double literals and explicit parentheses, and hands anything else
    (``Piecewise``, ``sign``, ...) to the C99 printer (``fallback``, a
    function of the expression: default SymPy's own printing of
    :class:`ArrayCPrinter`).
    """

    def __init__(self, names: dict, fallback=None):
        self._names = names
        if fallback is None:
            fallback = ArrayCPrinter(names)._sympy_doprint
        self._fallback_print = fallback

    def doprint(self, expr) -> str:
        return self._print(expr)

    def _number(self, expr) -> str:
        if expr.is_Integer:
            return f"{int(expr)}.0"
        if expr.is_Rational:
            return f"({int(expr.p)}.0/{int(expr.q)}.0)"
        if expr.is_Float:
            return repr(float(expr))
        return self._fallback_print(expr)  # pi, E, ...

    def _wrapped(self, expr) -> str:
        text = self._print(expr)
        # (no comparison of nan or zoo: they raise)
        if expr.is_Symbol or (expr.is_Float and not expr.is_negative) or \
                (expr.is_Integer and expr >= 0) or isinstance(expr, tuple(_FUNCTIONS)):
            return text
        return f"({text})"

    def _print(self, expr) -> str:
        if expr.is_Symbol:
            name = self._names.get(expr)
            return name if name is not None else self._fallback_print(expr)
        if expr.is_Number:
            return self._number(expr)
        if expr.is_Add:
            out = []
            for i, term in enumerate(expr.args):
                coeff, rest = term.as_coeff_Mul()
                if coeff.is_Number and coeff < 0 and i > 0:
                    out.append(" - " + self._print(-term))
                else:
                    out.append((" + " if i else "") + self._print(term))
            return "".join(out)
        if expr.is_Mul:
            coeff, rest = expr.as_coeff_Mul()
            sign = ""
            if coeff.is_Number and coeff < 0:
                sign, coeff = "-", -coeff
            num, den = [], []
            factors = ([coeff] if coeff != 1 else []) + list(sm.Mul.make_args(rest))
            for f in factors:
                if f.is_Pow and f.exp.is_Integer and f.exp < 0:
                    den.append(self._wrapped(f.base) if f.exp == -1 else
                               self._wrapped(sm.Pow(f.base, -f.exp)))
                elif f.is_Rational and not f.is_Integer and f.p == 1:
                    den.append(f"{int(f.q)}.0")
                else:
                    num.append(self._wrapped(f))
            text = "*".join(num) if num else "1.0"
            if den:
                text += "/" + (den[0] if len(den) == 1 else "(" + "*".join(den) + ")")
            return f"{sign}{text}" if not sign else f"-({text})"
        if expr.is_Pow:
            base, e = expr.base, expr.exp
            if e == sm.S.Half:
                return f"sqrt({self._print(base)})"
            if e == -sm.S.Half:
                return f"(1.0/sqrt({self._print(base)}))"
            if e.is_Integer and 1 <= e <= 4:
                b = self._wrapped(base)
                return "*".join([b] * int(e))
            if e.is_Integer and -4 <= e <= -1:
                return f"(1.0/{self._wrapped(sm.Pow(base, -e))})"
            return f"pow({self._print(base)}, {self._print(e)})"
        name = _FUNCTIONS.get(expr.func)
        if name is not None:
            return f"{name}({', '.join(self._print(a) for a in expr.args)})"
        return self._fallback_print(expr)


class ArrayCPrinter(C99CodePrinter):
    """C99 printer that maps the plain symbols to array elements by a dict lookup.

    :meth:`doprint` prints the common node types (sums, products, powers,
    numbers, symbols, elementary functions) by
    :class:`FastPrinter`, ten times faster than
    SymPy's printer (which sorts every sum's and product's terms for
    display: most of a first result's printing), and hands it the rest.
    """

    def __init__(self, names: dict):
        super().__init__({"strict": True} if "strict" in C99CodePrinter._default_settings
                         else {})
        self._names = names
        self._fast = FastPrinter(names, fallback=self._sympy_doprint)

    def doprint(self, expr, assign_to=None):
        if assign_to is not None:
            return super().doprint(expr, assign_to)
        return self._fast.doprint(sm.sympify(expr))

    def _sympy_doprint(self, expr) -> str:
        return super().doprint(expr)

    def _print_Symbol(self, expr):
        name = self._names.get(expr)
        return name if name is not None else super()._print_Symbol(expr)

    def _print_Pow(self, expr):
        # (x*x), not pow(x, 2): GCC makes that of it from -O1 on, and glibc's pow
        # is not always correctly rounded, so the quick compilers (tcc, -O0) of
        # codegen/staged.py would otherwise differ from -O2 in the last digit.
        if expr.exp == 2:
            base = self.parenthesize(expr.base, precedence(expr))
            return f"({base}*{base})"
        return super()._print_Pow(expr)

    def _print_Mod(self, expr):
        # SymPy's Mod is Python's %, with the sign of the divisor; C's fmod has the
        # sign of the dividend (Mod(t, 2) at t = -1: 1, fmod: -1).
        a, b = (self._print(arg) for arg in expr.args)
        return f"fmod(fmod({a}, {b}) + {b}, {b})"

    def _print_DiracDelta(self, expr):
        # Only the Jacobian meets it, as the derivative of Heaviside or sign:
        # zero everywhere but at the jump, which is what the numbers can see
        # (finite differences of a step give 0 too, except across it).
        return "0.0"


def _names(equations: EquationsOfMotion, extra: dict | None = None) -> dict:
    plain = equations.plain_symbols
    names = {s: f"x[{i}]" for i, s in enumerate(plain["x"])}
    names.update({s: f"p[{i}]" for i, s in enumerate(plain["p"])})
    names.update({s: f"r[{i}]" for i, s in enumerate(plain["r"])})
    names[plain["t"]] = "t"
    if extra:
        names.update(extra)
    return names
