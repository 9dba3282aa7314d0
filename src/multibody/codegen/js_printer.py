"""The equations of motion as JavaScript, for the viewer page that re-simulates in the browser.

The same preparation as the C code (:func:`multibody.codegen.prepared.prepare`:
the constant parts hoisted into ``k``, then one :func:`sympy.cse` pass per
function with the same arguments as :mod:`~multibody.codegen.c_printer`)
printed as JavaScript functions::

    constants(p, k)                           // once per run
    evaluate(t, x, p, k, r, kin, M, f)        // q', M (lower triangle if symmetric), f

and, for any list of expressions (the scene's transforms), :func:`js_function`.
The linear solve (Cholesky, else LU with partial pivoting, as ``solve.c``) and
the Dormand-Prince 5(4) integrator with its dense output (as method 0 of
``integrators/dopri.c``) are the static ``dopri.js`` (:func:`runtime_source`);
the inputs given as tables of time, ``tables.js`` (:func:`tables_source`). A
live page adds DOP853 (``dop853.js``) and its runs on the main thread or in a
Web Worker (``simulate.js``): :func:`multibody.viz.live.runtime_source`.

Everything is plain ES2017 with no imports, meant to be inlined in a
``<script>`` element: generated code loaded through ``eval`` runs several
times slower (see the research note on the browser).

``Math.sin`` and friends are not libm: they may differ from C in the last
bit, so the browser's trajectory agrees with the C one to the integration
tolerance over short spans, not bit for bit (chaotic motions drift apart).

Examples
--------
>>> import sympy as sm
>>> x, y = sm.symbols('x y', real=True)
>>> print(js_function('g', 'x, out', ['out[0]', 'out[1]'], [sm.sin(x)**2 + y**3, sm.sin(x) * y],
...                   {x: 'x[0]', y: 'x[1]'}, 'c'))
function g(x, out) {
  const c0 = Math.sin(x[0]);
  out[0] = c0*c0 + x[1]*x[1]*x[1];
  out[1] = c0*x[1];
}
<BLANKLINE>
"""

from __future__ import annotations

from functools import lru_cache
from importlib import resources

import sympy as sm
from sympy.printing.jscode import JavascriptCodePrinter

from ..equations import EquationsOfMotion
from .prepared import Prepared, evaluate_targets, prepare

__all__ = ["JSPrintError", "hybrid_source", "js_function", "model_source", "runtime_source",
           "tables_source"]

#: Bump when the generated JavaScript changes meaning.
JS_GENERATOR_VERSION = "3"


class JSPrintError(ValueError):
    """An expression uses something JavaScript's ``Math`` cannot compute (named in the message)."""


class ArrayCPrinter(JavascriptCodePrinter):
    """JavaScript printer: plain symbols to array elements; small integer powers as products."""

    def __init__(self, names: dict):
        super().__init__({"strict": True})
        self._names = names

    def _print_Symbol(self, expr):
        name = self._names.get(expr)
        if name is None:
            # Never print a bare name: it would be a ReferenceError in the page.
            raise JSPrintError(f"the expression uses the symbol {expr}, which has no value "
                               "in the generated JavaScript")
        return name

    def _print_Pow(self, expr):
        base, exp = expr.args
        # x*x for a variable (a CSE temporary, x[i], p[j]); a function or a sum would
        # then be computed twice, so those stay Math.pow.
        if exp.is_Integer and 2 <= abs(int(exp)) <= 4 and base.is_Symbol:
            b = self._print(base)
            product = "*".join([b] * abs(int(exp)))
            return product if exp > 0 else f"1/({product})"
        return super()._print_Pow(expr)

    def _print_Mul(self, expr):
        self._products = getattr(self, "_products", 0) + 1
        try:
            return super()._print_Mul(expr)
        finally:
            self._products -= 1

    def parenthesize(self, item, level, strict=False):
        # x**2 prints as x*x (_print_Pow): a product, so as a factor (a denominator above
        # all) it needs the parentheses a power would not: b/(a*a), not b/a*a, which is b.
        if (getattr(self, "_products", 0) and isinstance(item, sm.Pow)
                and item.exp.is_Integer and 2 <= int(item.exp) <= 4 and item.base.is_Symbol):
            return f"({self._print(item)})"
        return super().parenthesize(item, level, strict)

    def _print_Heaviside(self, expr):
        x = self._print(expr.args[0])
        half = self._print(expr.args[1]) if len(expr.args) > 1 else "0.5"
        return f"(({x}) > 0 ? 1 : (({x}) < 0 ? 0 : {half}))"

    def _print_DiracDelta(self, expr):
        return "0.0"

    def _print_not_supported(self, expr):
        name = getattr(getattr(expr, "func", None), "__name__", type(expr).__name__)
        raise JSPrintError(f"{name} (in {expr}) has no JavaScript equivalent, so the page "
                           "cannot compute it")

    def _print_Piecewise(self, expr):
        # One line, so that statements stay one per line.
        return " ".join(super()._print_Piecewise(expr).split())


def _printer(names: dict) -> ArrayCPrinter:
    return ArrayCPrinter(dict(names))


#: Up to this many temporaries a function keeps them in local constants;
#: beyond, in one Float64Array, in helper functions of _CHUNK statements each
#: (V8 does not optimise very large functions).
_LOCALS_LIMIT = 400
_CHUNK = 250


def js_function(name: str, params: str, targets: list[str], exprs: list, names: dict,
                prefix: str) -> str:
    """JavaScript function ``name(params)`` assigning ``exprs`` to ``targets``, sharing work.

    The temporaries come from :func:`sympy.cse` with the arguments the C
    printer uses (``optimizations=None, order='none'``).

    Parameters
    ----------
    name, params : str
        The function's name and parameter list (``'t, x, p, out'``).
    targets : list of str
        Where each value goes (``'out[3]'``).
    exprs : list of sympy.Expr
        In the symbols of ``names``.
    names : dict
        ``{symbol: JavaScript text}`` for every symbol the expressions use.
    prefix : str
        Name of the temporaries.

    Raises
    ------
    JSPrintError
        For a symbol without a name or a function JavaScript cannot compute.
    """
    replacements, reduced = sm.cse([sm.sympify(e) for e in exprs],
                                   symbols=sm.numbered_symbols(f"{prefix}_", real=True),
                                   optimizations=None, order="none")
    return _sequential(name, params, replacements, targets, reduced, names, prefix)


def plain_names(equations: EquationsOfMotion) -> dict:
    """``{plain symbol: JavaScript text}``: ``x[i]``, ``p[j]``, ``r[k]`` and ``t``."""
    plain = equations.plain_symbols
    names = {s: f"x[{i}]" for i, s in enumerate(plain["x"])}
    names.update({s: f"p[{i}]" for i, s in enumerate(plain["p"])})
    names.update({s: f"r[{i}]" for i, s in enumerate(plain["r"])})
    names[plain["t"]] = "t"
    return names


def model_source(equations: EquationsOfMotion, flat: list[sm.Expr],
                 prepared: Prepared | None = None) -> str:
    """JavaScript of the model: the sizes, ``constants(p, k)`` and ``evaluate(...)``.

    It is the body of a function (see :func:`runtime_source`), ending with
    ``const model = {...}``.

    Parameters
    ----------
    equations : EquationsOfMotion
    flat : list of sympy.Expr
        :meth:`multibody.codegen.engine.Engine.plain_expressions`: the
        kinematics, ``M`` row-major, ``f``, inputs given as expressions
        substituted.
    prepared : Prepared, optional
        :func:`~multibody.codegen.prepared.prepare` ``(equations, flat)``.

    Raises
    ------
    JSPrintError
        If the equations use a function that JavaScript cannot compute.

    Examples
    --------
    >>> from multibody.models import mass_spring_damper
    >>> from multibody.codegen.numpy_engine import NumpyEngine
    >>> sys = mass_spring_damper()
    >>> source = model_source(sys.equations, NumpyEngine(sys.equations, {}).plain_expressions())
    >>> 'function evaluate(t, x, p, k, r, kin, M, f)' in source
    True
    """
    eom = equations
    prep = prepared if prepared is not None else prepare(eom, flat)
    if prep.program or (eom.program and prep.constants):
        return _program_source(eom, prep)
    n_q, n_u, n_m = len(eom.coordinates), len(eom.speeds), eom.mass_matrix.shape[0]
    targets, exprs = evaluate_targets(prep)
    names = plain_names(eom)
    if prep.constants:
        constants_js = js_function("constants", "p, k",
                                   [f"k[{i}]" for i in range(len(prep.constants))],
                                   list(prep.constants.values()), names, "e")
    else:
        constants_js = "function constants(p, k) {}\n"
    names.update({k: f"k[{i}]" for i, k in enumerate(prep.constants)})
    evaluate_js = js_function("evaluate", "t, x, p, k, r, kin, M, f", targets, exprs, names, "c")
    sizes = (f"const model = {{NX: {n_q + n_u}, NQ: {n_q}, NU: {n_u}, NM: {n_m}, "
             f"NP: {len(eom.constants)}, NR: {len(eom.specifieds)}, NK: {len(prep.constants)}, "
             f"SYMMETRIC: {'true' if prep.symmetric else 'false'}, constants, evaluate}};")
    return (f"// Generated by multibody (JavaScript generator version {JS_GENERATOR_VERSION}).\n"
            + constants_js + "\n" + evaluate_js + "\n" + sizes + "\n")


def _sequential(name: str, params: str, assignments: list, targets: list[str], exprs: list,
                names: dict, prefix: str) -> str:
    """``name(params)``: the ``assignments`` one after another, then ``targets = exprs``.

    For equations that come with a straight-line program (multibody's own
    forming): the program has its sharing already, so there is no CSE pass,
    and each assignment may use the ones before it. Beyond ``_LOCALS_LIMIT``
    the values live in one Float64Array and the statements in helper
    functions of ``_CHUNK`` each. :func:`js_function` makes its assignments
    by CSE and writes them through this.
    """
    printer = _printer(names)
    big = len(assignments) > _LOCALS_LIMIT
    statements = []
    for i, (symbol, expr) in enumerate(assignments):
        text = printer.doprint(expr)
        if big:
            printer._names[symbol] = f"{prefix}[{i}]"
            statements.append(f"  {prefix}[{i}] = {text};")
        else:
            printer._names[symbol] = f"{prefix}{i}"
            statements.append(f"  const {prefix}{i} = {text};")
    statements += [f"  {target} = {printer.doprint(expr)};"
                   for target, expr in zip(targets, exprs)]
    if not big:
        return "\n".join([f"function {name}({params}) {{", *statements, "}", ""])
    parts, calls = [], []
    for j in range(0, len(statements), _CHUNK):
        part = f"{name}_{j // _CHUNK}"
        parts += [f"function {part}({params}, {prefix}) {{", *statements[j:j + _CHUNK], "}", ""]
        calls.append(f"  {part}({params}, {prefix});")
    store = f"{name}_{prefix}"
    return "\n".join(parts + [f"const {store} = new Float64Array({len(assignments)});",
                              f"function {name}({params}) {{", f"  const {prefix} = {store};",
                              *calls, "}", ""])


def _program_source(eom: EquationsOfMotion, prep: Prepared) -> str:
    """:func:`model_source` for equations with a program (:mod:`multibody.formulation`).

    ``prep.constants`` are the program's constant assignments in order (a
    later one may use an earlier one): ``constants(p, k)`` computes them one
    after another into ``k``; ``evaluate`` runs the varying part of the
    program, then the kinematics, ``M`` and ``f`` in its values.
    """
    n_q, n_u, n_m = len(eom.coordinates), len(eom.speeds), eom.mass_matrix.shape[0]
    names = plain_names(eom)
    printer = _printer(names)
    lines = ["function constants(p, k) {"]
    for i, (symbol, expr) in enumerate(prep.constants.items()):
        lines.append(f"  k[{i}] = {printer.doprint(expr)};")
        names[symbol] = printer._names[symbol] = f"k[{i}]"   # later ones may use it
    constants_js = "\n".join(lines + ["}", ""])
    targets, exprs = evaluate_targets(prep)
    evaluate_js = _sequential("evaluate", "t, x, p, k, r, kin, M, f", list(prep.program),
                              targets, exprs, names, "z")
    sizes = (f"const model = {{NX: {n_q + n_u}, NQ: {n_q}, NU: {n_u}, NM: {n_m}, "
             f"NP: {len(eom.constants)}, NR: {len(eom.specifieds)}, NK: {len(prep.constants)}, "
             f"SYMMETRIC: {'true' if prep.symmetric else 'false'}, constants, evaluate}};")
    return (f"// Generated by multibody (JavaScript generator version {JS_GENERATOR_VERSION}).\n"
            + constants_js + "\n" + evaluate_js + "\n" + sizes + "\n")


@lru_cache(maxsize=1)
def runtime_source() -> str:
    """The static JavaScript: the linear solve and the Dormand-Prince 5(4) integrator.

    It defines ``multibodyRuntime = {makeRhs, Dopri5, ...}`` (see the file
    ``codegen/dopri.js``).
    """
    return resources.files("multibody").joinpath("codegen", "dopri.js").read_text("utf-8")


@lru_cache(maxsize=1)
def tables_source() -> str:
    """The static JavaScript of the inputs given as tables of time, for the live pages
    that have them: ``multibodyTables = {makeTable, playing}`` (``codegen/tables.js``)."""
    return resources.files("multibody").joinpath("codegen", "tables.js").read_text("utf-8")


@lru_cache(maxsize=1)
def hybrid_source() -> str:
    """The static JavaScript of the live pages whose motion jumps (events with resets,
    impacts): ``multibodyHybrid = {HybridRun, SegmentedTrajectory}`` (``codegen/hybrid.js``)."""
    return resources.files("multibody").joinpath("codegen", "hybrid.js").read_text("utf-8")
