"""The Jacobians' derivatives printed as C text equal SymPy's own ``diff``.

``c_printer._Derivatives`` differentiates sums, products, powers and the
elementary functions as text (not as SymPy expressions); the text is
evaluated here as Python (the C it prints for these is valid Python too)
and compared with ``sympy.lambdify`` of ``expr.diff(symbol)``.
"""

import math

import numpy as np
import pytest
import sympy as sm

from multibody.codegen.c_printer import ArrayCPrinter, _Derivatives, common_subexpressions

x, y, z = sm.symbols("x_0:3", real=True)
NAMES = {x: "x[0]", y: "x[1]", z: "x[2]"}
ENV = {name: getattr(math, name) for name in
       ("sin", "cos", "tan", "exp", "log", "sinh", "cosh", "tanh", "asin", "acos", "atan",
        "sqrt", "fabs", "pow", "atan2")}

EXPRESSIONS = [
    x + 3 * y - z,
    -2 * x * y * z,
    x * y / z,
    sm.Rational(3, 2) * x**2 * y,
    1 / (x + y),
    (x + y) ** -2,
    sm.sqrt(x**2 + y**2),
    (x**2 + 1) ** sm.Rational(-3, 2),
    x**5 * sm.sin(y),
    sm.sin(x * y) * sm.cos(z) - sm.tan(x),
    sm.exp(-x * z) + sm.log(y**2 + 1),
    sm.sinh(x) * sm.cosh(y) + sm.tanh(z),
    sm.asin(x / 4) + sm.acos(y / 4) + sm.atan(x * z),
    sm.cos(sm.sin(x) * y) ** 3,
    sm.Abs(x) * y,                          # not a rule of its own: SymPy's diff
    sm.atan2(y, x),                         # two arguments: SymPy's diff
    x**y,                                   # exponent varies: SymPy's diff
    sm.Float(0.25) * x * sm.pi,
]


def _c_value(text: str, point: np.ndarray) -> float:
    return float(eval(text.replace("M_PI", repr(math.pi)), dict(ENV),
                      {"x": [float(v) for v in point]}))


@pytest.mark.parametrize("expr", EXPRESSIONS, ids=str)
def test_text_derivatives_equal_sympy(expr):
    rng = np.random.default_rng(3)
    derivatives = _Derivatives(ArrayCPrinter(dict(NAMES)))
    for symbol in (x, y, z):
        truth = expr.diff(symbol)
        text = derivatives.of(expr, symbol)
        if truth == 0:
            assert text is None
            continue
        exact = sm.lambdify((x, y, z), truth, modules="math")
        for _ in range(4):
            point = rng.uniform(0.2, 1.5, 3)
            want = exact(*point)
            assert _c_value(text, point) == pytest.approx(want, rel=1e-13, abs=1e-13), text


def test_common_subexpressions_keep_the_values():
    """The tree pass alone (no opt_cse): the same values, shared parts named once."""
    shared = sm.sin(x) * y + z
    exprs = [shared**2 + x, sm.cos(shared) * shared, x * y]
    replacements, reduced = common_subexpressions(exprs, "c")
    assert [s.name for s, _ in replacements] == [f"c_{i}" for i in range(len(replacements))]
    assert any(e == shared for _, e in replacements)
    back = list(reduced)
    for symbol, value in reversed(replacements):
        back = [e.subs(symbol, value) for e in back]
    assert [sm.simplify(a - b) for a, b in zip(back, exprs)] == [0, 0, 0]
