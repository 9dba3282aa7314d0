"""The equations of motion as C source: one pass of common subexpressions, then C99.

:func:`model_source` turns the flat list of plain expressions (kinematics,
mass matrix row-major, forcing; see
:meth:`multibody.codegen.engine.Engine.plain_expressions`) into::

    #define MB_NX ... MB_NK MB_SYMMETRIC
    static void mb_constants(const double *p, double *k)
    static void mb_eval(double t, const double *x, const double *p, const double *k,
                        const double *r, double *kin, double *M, double *f)

with the parts that depend only on the constants hoisted into
``mb_constants`` (:mod:`multibody.codegen.hoist`), computed once per run.
For the stiff methods, :func:`jacobian_source` adds ``int mb_eval_jac`` (see
``solve.c`` for how it becomes the Jacobian). The linear solve and the
integrators are static C files compiled in the same translation unit.

Examples
--------
>>> from multibody.models import mass_spring_damper
>>> from multibody.codegen.numpy_engine import NumpyEngine
>>> sys = mass_spring_damper()
>>> flat = NumpyEngine(sys.equations, {}).plain_expressions()
>>> src = model_source(sys.equations, flat)
>>> "static void mb_eval" in src
True
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import sympy as sm
from sympy.core.relational import Relational
from sympy.logic.boolalg import BooleanFunction

from ..dag import gc_paused
from ..equations import EquationsOfMotion
from .c_expression import ArrayCPrinter, _names
from .prepared import Prepared, evaluate_targets, is_symmetric, prepare
from .program_c import program_sources
from .trig_c import SCALAR_C, own_trig

__all__ = ["GENERATOR_VERSION", "Prepared", "prepare", "model_source", "jacobian_source",
           "forward_mode", "is_symmetric"]

#: Bump whenever the generated code changes meaning: it is part of the cache key.
GENERATOR_VERSION = "9"


#: Up to this many temporaries a function keeps them in local variables
#: (registers); beyond, in an array, split over functions of _CHUNK
#: statements each: GCC's register allocator is superlinear in the size of
#: one function (a 32-link pendulum as one function took 40-50 s to compile).
_LOCALS_LIMIT = 400
_CHUNK = 250


def common_subexpressions(exprs: list, prefix: str) -> tuple[list, list]:
    """``sm.cse(exprs, optimizations=None, order='none')`` without its ``opt_cse`` pass.

    The temporaries are real symbols ``prefix_0, prefix_1, ...``. SymPy's
    ``cse`` always runs ``opt_cse`` (common parts of sums and products,
    negations) before the tree pass; on these expressions that took more
    than the tree pass itself, and GCC shares what it would have found.
    """
    from sympy.simplify.cse_main import tree_cse

    symbols = sm.numbered_symbols(f"{prefix}_", real=True)
    return tree_cse([sm.sympify(e) for e in exprs], symbols, {}, "none", ())


def _function(name: str, params: str, args: str, targets: list[str], exprs: list[sm.Expr],
              printer: ArrayCPrinter, prefix: str, program: tuple | None = None) -> str:
    """C function ``name`` that assigns ``exprs`` to ``targets``, sharing work.

    The sharing is :func:`common_subexpressions`, or ``program``
    ``(replacements, reduced)`` if it is done already.
    """
    replacements, reduced = program if program is not None else \
        common_subexpressions(exprs, prefix)
    big = len(replacements) > _LOCALS_LIMIT
    statements = []
    for i, (symbol, expr) in enumerate(replacements):
        if big:
            printer._names[symbol] = f"{prefix}[{i}]"
            statements.append(f"    {prefix}[{i}] = {printer.doprint(expr)};")
        else:
            printer._names[symbol] = f"{prefix}{i}"
            statements.append(f"    const double {prefix}{i} = {printer.doprint(expr)};")
    for target, expr in zip(targets, reduced):
        statements.append(f"    {target} = {printer.doprint(expr)};")
    if not big:
        return "\n".join([f"static void {name}({params})", "{", *statements, "}", ""])
    return _chunked(name, params, args, statements, [(prefix, len(replacements))])


def _chunked(name: str, params: str, args: str, statements: list[str],
             arrays: list[tuple[str, int]], heap: bool = False, setup: Sequence[str] = ()) -> str:
    """``name`` calling helper functions of ``_CHUNK`` statements each.

    The ``arrays`` (name, size) hold the temporaries shared between helpers:
    on the stack, or with ``heap`` on the heap (for the Jacobian's tens of
    thousands of derivative temporaries). ``mb_eval``'s stay on the stack,
    a malloc per evaluation would cost more than a small model's whole
    evaluation; they are 8 bytes per CSE temporary (tens of kB for a
    32-link pendulum), well inside a default thread stack.
    """
    extra = "".join(f", double *{a}" for a, _ in arrays)
    passed = "".join(f", {a}" for a, _ in arrays)
    parts, calls = [], []
    for j in range(0, len(statements), _CHUNK):
        part = f"{name}_{j // _CHUNK}"
        parts += [f"MB_NOINLINE static void {part}({params}{extra})", "{",
                  *statements[j:j + _CHUNK], "}", ""]
        calls.append(f"    {part}({args}{passed});")
    if heap:
        total = sum(max(size, 1) for _, size in arrays)
        declare = [f"    double *mb_heap = malloc(sizeof(double) * {total});",
                   "    if (!mb_heap) return -1;"]
        offset = 0
        for a, size in arrays:
            declare.append(f"    double *{a} = mb_heap + {offset};")
            offset += max(size, 1)
        end, kind = ["    free(mb_heap);", "    return 0;"], "int"
    else:
        declare = [f"    double {a}[{max(size, 1)}];" for a, size in arrays]
        end, kind = [], "void"
    return "\n".join(parts + [f"static {kind} {name}({params})", "{", *declare, *setup, *calls,
                              *end, "}", ""])


_PRELUDE = """#include <math.h>
#if defined(__GNUC__)
#define MB_NOINLINE __attribute__((noinline))
#else
#define MB_NOINLINE
#endif
""" + SCALAR_C


def _head(eom: EquationsOfMotion, prep: Prepared) -> list[str]:
    """The size macros ``solve.c`` reads."""
    n_q, n_u = len(eom.coordinates), len(eom.speeds)
    return [
        f"/* Generated by multibody (generator version {GENERATOR_VERSION}). */",
        _PRELUDE,
        f"#define MB_NX {n_q + n_u}",
        f"#define MB_NQ {n_q}",
        f"#define MB_NU {n_u}",
        f"#define MB_NM {eom.mass_matrix.shape[0]}",
        f"#define MB_NP {len(eom.constants)}",
        f"#define MB_NR {len(eom.specifieds)}",
        f"#define MB_NK {len(prep.constants)}",
        f"#define MB_SYMMETRIC {int(prep.symmetric)}",
        f"#define MB_IDENTITY {int(prep.identity)}",
        "",
    ]


@gc_paused
def model_sources(equations: EquationsOfMotion, flat: list[sm.Expr], prepared: Prepared,
                  parts: int) -> tuple[str, list[str]]:
    """Like :func:`model_source`, with a big program's functions in ``parts`` files.

    Returns ``(main, part_sources)``; ``part_sources`` is empty unless the
    equations have a program big enough to split (see
    :mod:`multibody.codegen.program_c`).
    """
    if not (prepared.program or equations.program) or parts < 1:
        return model_source(equations, flat, prepared), []
    main, sources = program_sources(equations, prepared, parts=parts)
    return own_trig("\n".join(_head(equations, prepared)) + "\n" + main), sources


@gc_paused
def model_source(equations: EquationsOfMotion, flat: list[sm.Expr],
                 prepared: Prepared | None = None) -> str:
    """C source of the size macros, ``mb_constants`` and ``mb_eval`` (see the module doc).

    Parameters
    ----------
    equations : EquationsOfMotion
        For the sizes and the plain symbols.
    flat : list of sympy.Expr
        :meth:`Engine.plain_expressions`: kinematics, ``M`` row-major, ``f``.
    prepared : Prepared, optional
        :func:`prepare` ``(equations, flat)``, if already done.
    """
    eom = equations
    prep = prepared if prepared is not None else prepare(eom, flat)
    head = _head(eom, prep)
    if prep.program or eom.program:
        main, _ = program_sources(eom, prep)
        return own_trig("\n".join(head) + "\n" + main)
    targets, exprs = evaluate_targets(prep)
    constants = prep.constants
    if constants:
        constants_c = _function("mb_constants", "const double *p, double *k", "p, k",
                                [f"k[{i}]" for i in range(len(constants))],
                                list(constants.values()), ArrayCPrinter(_names(eom)), "e")
    else:
        constants_c = "static void mb_constants(const double *p, double *k) { (void)p; (void)k; }\n"
    names = _names(eom, {k: f"k[{i}]" for i, k in enumerate(constants)})
    eval_c = _function("mb_eval", "double t, const double *x, const double *p, const double *k, "
                       "const double *r, double *kin, double *M, double *f",
                       "t, x, p, k, r, kin, M, f", targets, exprs, ArrayCPrinter(names), "c",
                       evaluation_program(prep))
    return own_trig("\n".join(head) + "\n" + constants_c + "\n" + eval_c)


@gc_paused
def jacobian_source(equations: EquationsOfMotion, flat: list[sm.Expr],
                    prepared: Prepared | None = None) -> str:
    """C source of ``int mb_eval_jac``: ``d kin/dx`` and ``d(f - M w)/dx`` at fixed ``w``.

    ``w`` (``[u', lambda]``, solved by the caller) enters as numbers, so no
    symbolic inverse of ``M`` is ever formed; the caller solves ``M J_u =
    d(f - M w)/dx`` with the factor it already has.

    The derivatives are taken in forward mode over the straight-line program
    that CSE makes of ``[kin, f - M w]``: each temporary ``a_i = e_i(...)``
    gets the derivatives ``da_i/dx_m = sum_s de_i/ds * ds/dx_m`` for just the
    states it depends on, each ``de_i/ds`` of one small expression. Cost and
    code size are linear in the program (differentiating the whole
    expressions with SymPy took 85 s for a 32-link pendulum).
    """
    eom = equations
    prep = prepared if prepared is not None else prepare(eom, flat)
    n_q, n_m = len(eom.coordinates), eom.mass_matrix.shape[0]
    x = eom.plain_symbols["x"]
    n_x = len(x)
    w = sm.symbols(f"w_0:{n_m}", real=True)
    g = [prep.forcing[i] - sm.Add(*[prep.mass[i][j] * w[j] for j in range(n_m)])
         for i in range(n_m)]
    outputs = list(prep.kin) + g
    targets = ([("dk", i * n_x) for i in range(n_q)] + [("dg", i * n_x) for i in range(n_m)])
    program = residual_program(eom, prep, w)
    names = _names(eom, {wi: f"w[{i}]" for i, wi in enumerate(w)})
    names.update({k: f"k[{i}]" for i, k in enumerate(prep.constants)})
    statements, arrays = forward_mode(outputs, targets, x, ArrayCPrinter(names), program)
    params = ("double t, const double *x, const double *p, const double *k, const double *r, "
              "const double *w, double *dk, double *dg")
    setup = [f"    memset(dk, 0, sizeof(double) * {max(n_q * n_x, 1)});",
             f"    memset(dg, 0, sizeof(double) * {max(n_m * n_x, 1)});"]
    return "#include <stdlib.h>\n#include <string.h>\n" + _chunked(
        "mb_eval_jac", params, "t, x, p, k, r, w, dk, dg", statements, arrays, heap=True,
        setup=setup)


def evaluation_program(prep: Prepared) -> tuple[list, list]:
    """The common subexpressions of what ``mb_eval`` computes (:func:`evaluate_targets`).

    ``(replacements, reduced)`` of :func:`common_subexpressions`, made once
    per :class:`Prepared`: ``mb_eval`` prints it, and the Jacobians
    (:func:`residual_program`) differentiate it.
    """
    if prep.evaluation is None:
        prep.evaluation = common_subexpressions(evaluate_targets(prep)[1], "c")
    return prep.evaluation


def residual_program(equations: EquationsOfMotion, prep: Prepared, w) -> tuple:
    """``[kin, f - M w]`` as a straight-line program ``(assignments, outputs)``.

    For equations with a program (multibody's own forming) the program is
    the straight-line program already; for SymPy-formed ones it is the CSE
    of ``mb_eval`` (``evaluation_program()``, made once for both). ``M``
    and ``f`` become assignments too, so ``g = f - M w`` is cheap to
    differentiate.
    """
    n_m = equations.mass_matrix.shape[0]
    n_q = len(prep.kin)
    if prep.program or equations.program:
        replacements = list(prep.program)
        kin, values = list(prep.kin), None
    else:
        shared, reduced = evaluation_program(prep)
        replacements = list(shared)
        kin, values = reduced[:n_q], iter(reduced[n_q:])
    cell = {}
    for i in range(n_m):
        for j in range(i + 1 if prep.symmetric else n_m):
            symbol = sm.Symbol(f"mb_m{i}_{j}", real=True)
            replacements.append((symbol, prep.mass[i][j] if values is None else next(values)))
            cell[i, j] = symbol
            if prep.symmetric:          # only the lower triangle was made
                cell[j, i] = symbol
    forcing = []
    for i in range(n_m):
        symbol = sm.Symbol(f"mb_f{i}", real=True)
        replacements.append((symbol, prep.forcing[i] if values is None else next(values)))
        forcing.append(symbol)
    reduced = kin + [
        forcing[i] - sm.Add(*[cell[i, j] * w[j] for j in range(n_m) if prep.mass[i][j] != 0])
        for i in range(n_m)]
    return replacements, reduced


def _diff(expr: sm.Expr, symbol: sm.Symbol) -> sm.Expr:
    """``expr.diff(symbol)``, the same expression, with sums and products done here.

    SymPy's ``diff`` makes a ``Derivative`` (and looks through the whole
    expression) for every term and factor, also those without ``symbol``:
    most of a bicycle's linearization time. Here only the terms and factors
    that contain it are differentiated (by the rules SymPy's ``Add`` and
    ``Mul`` apply); anything else is SymPy's own ``diff``.
    """
    if expr.is_Atom:
        return sm.S.One if expr == symbol else sm.S.Zero
    if isinstance(expr, _CONDITION):
        return sm.S.Zero      # a condition (a contact's δ > 0) is piecewise constant
    if expr.is_Add:
        return sm.Add(*[_diff(a, symbol) for a in expr.args if symbol in a.free_symbols])
    if expr.is_Mul:
        args = list(expr.args)
        terms = []
        for i, factor in enumerate(args):
            if symbol in factor.free_symbols:
                d = _diff(factor, symbol)
                if d != 0:   # one flatten (SymPy's reduce of a*b made one per factor)
                    terms.append(sm.Mul(*args[:i], d, *args[i + 1:]))
        return sm.Add.fromiter(terms)
    if expr.is_Pow and symbol not in expr.exp.free_symbols:
        # Pow._eval_derivative with a constant exponent
        d = _diff(expr.base, symbol)
        return expr * (d * expr.exp / expr.base) if d != 0 else sm.S.Zero
    if isinstance(expr, _CHAIN) and len(expr.args) == 1:
        # Function._eval_derivative, one argument: f'(a) * a'
        d = _diff(expr.args[0], symbol)
        return expr.fdiff(1) * d if d != 0 else sm.S.Zero
    return expr.diff(symbol)


#: A condition (``x < 0``, ``a & b``; not a Symbol, which SymPy counts as a Boolean too):
#: piecewise constant, so its derivative is zero.
_CONDITION = (Relational, BooleanFunction)

#: Functions differentiated by the chain rule as SymPy's ``Function`` does it
#: (none of them has its own ``_eval_derivative``).
_CHAIN = (sm.sin, sm.cos, sm.tan, sm.exp, sm.log, sm.sinh, sm.cosh, sm.tanh, sm.asin,
          sm.acos, sm.atan)


#: C text that needs no parentheses as a factor: a name, an element, a number.
_ATOMIC = re.compile(r"[A-Za-z_][\w]*(\[\d+\])?|\d+(\.\d*)?(e[+-]?\d+)?")


class _Derivatives:
    """C text of ``d expr/d symbol`` for the small expressions of a straight-line program.

    Sums, products, constant powers and the elementary functions are
    differentiated as text by the rules SymPy applies (its ``Mul`` and
    ``Add`` flattening of every term was most of a Jacobian's generation);
    anything else goes through :func:`_diff` and is printed. Free symbols
    and printed subexpressions are kept per node.
    """

    def __init__(self, printer: ArrayCPrinter):
        self._printer = printer
        self._free: dict[int, frozenset] = {}
        self._text: dict[int, str] = {}
        self._keep: list = []       # visited nodes stay alive: their ids stay unique

    def free(self, expr) -> frozenset:
        key = id(expr)
        found = self._free.get(key)
        if found is None:
            if expr.is_Symbol:
                found = frozenset((expr,))
            elif expr.is_Atom:
                found = frozenset()
            elif expr.is_Add or expr.is_Mul or expr.is_Pow or isinstance(expr, _CHAIN):
                found = frozenset().union(*(self.free(a) for a in expr.args))
            else:
                found = frozenset(expr.free_symbols)
            self._free[key] = found
            self._keep.append(expr)
        return found

    def text(self, expr) -> str:
        key = id(expr)
        found = self._text.get(key)
        if found is None:
            found = self._text[key] = self._printer.doprint(expr)
            self._keep.append(expr)
        return found

    def factor(self, expr) -> str:
        """``expr`` printed as a factor of a product."""
        text = self.text(expr)
        return text if _ATOMIC.fullmatch(text) or isinstance(expr, _CHAIN) else f"({text})"

    def of(self, expr, symbol) -> str | None:
        """``d expr/d symbol`` as C, or None where it is structurally zero."""
        if symbol not in self.free(expr) or isinstance(expr, _CONDITION):
            return None     # a condition CSE made a temporary of has no derivative
        if expr.is_Symbol:
            return "1.0"          # it is the symbol (it depends on it)
        if expr.is_Add:
            parts = [d for d in (self.of(a, symbol) for a in expr.args) if d is not None]
            return " + ".join(parts) if parts else None
        if expr.is_Mul:
            terms = []
            args = expr.args
            for i, factor in enumerate(args):
                d = self.of(factor, symbol)
                if d is None:
                    continue
                others = [self.factor(a) for j, a in enumerate(args) if j != i]
                if d != "1.0" or not others:
                    others.append(d if _ATOMIC.fullmatch(d) else f"({d})")
                terms.append("*".join(others))
            return " + ".join(terms) if terms else None
        if expr.is_Pow and symbol not in self.free(expr.exp):
            base, exponent = expr.args
            d = self.of(base, symbol)
            if d is None:
                return None
            outer = (f"2.0*{self.factor(base)}" if exponent == 2 else
                     self.factor(sm.Mul(exponent, sm.Pow(base, exponent - 1))))
            return outer if d == "1.0" else f"{outer}*({d})"
        if isinstance(expr, _CHAIN) and len(expr.args) == 1:
            d = self.of(expr.args[0], symbol)
            if d is None:
                return None
            outer = self.factor(expr.fdiff(1))
            return outer if d == "1.0" else f"{outer}*({d})"
        d = _diff(expr, symbol)
        return None if d == 0 else self._printer.doprint(d)


def forward_mode(outputs: list[sm.Expr], targets: list[tuple[str, int]], variables: list,
                 printer: ArrayCPrinter, program: tuple | None = None
                 ) -> tuple[list[str], list[tuple[str, int]]]:
    """C statements for the derivatives of ``outputs`` with respect to ``variables``.

    Forward mode over the straight-line program CSE makes of ``outputs``: see
    :func:`jacobian_source`. The derivative of ``outputs[i]`` with respect to
    ``variables[m]`` is written to ``block[start + m]`` for ``(block, start) =
    targets[i]``; entries that are structurally zero are not written (the
    caller clears the blocks). ``program`` ``(assignments, outputs)`` is a
    straight-line program of ``outputs`` already made (multibody's own
    forming): then no CSE pass runs.

    Returns
    -------
    statements : list of str
    arrays : list of (str, int)
        The temporaries the statements use (``a``, ``da``, ``pa``) and their
        sizes, for :func:`_chunked`.
    """
    index = {v: j for j, v in enumerate(variables)}
    if program is not None:
        replacements, reduced = program
    else:
        replacements, reduced = common_subexpressions(outputs, "a")
    gradients: dict = {}        # temporary -> {variable index: C name of its derivative}
    counts = {"da": 0, "pa": 0}
    statements: list[str] = []

    derivatives = _Derivatives(printer)

    def partial(expr, symbol) -> str | None:
        text = derivatives.of(expr, symbol)
        if text is None:
            return None
        if _ATOMIC.fullmatch(text):
            return text
        slot = f"pa[{counts['pa']}]"  # stored once, used for every variable
        counts["pa"] += 1
        statements.append(f"    {slot} = {text};")
        return slot

    def chain(expr) -> dict:
        terms: dict[int, list[str]] = {}
        for symbol in sorted(derivatives.free(expr), key=sm.default_sort_key):
            if symbol in index:
                d = partial(expr, symbol)
                if d is not None:
                    terms.setdefault(index[symbol], []).append(d)
            elif gradients.get(symbol):
                d = partial(expr, symbol)
                if d is None:
                    continue
                for m, name in gradients[symbol].items():
                    terms.setdefault(m, []).append(name if d in ("1", "1.0") else
                                                   f"{d}*{name}")
        return terms

    for i, (symbol, expr) in enumerate(replacements):
        printer._names[symbol] = f"a[{i}]"
        statements.append(f"    a[{i}] = {printer.doprint(expr)};")
        gradient = {}
        for m, parts in sorted(chain(expr).items()):
            slot = f"da[{counts['da']}]"
            counts["da"] += 1
            statements.append(f"    {slot} = {' + '.join(parts)};")
            gradient[m] = slot
        gradients[symbol] = gradient
    for (block, start), expr in zip(targets, reduced):
        for m, parts in sorted(chain(expr).items()):
            statements.append(f"    {block}[{start + m}] = {' + '.join(parts)};")
    arrays = [("a", len(replacements)), ("da", counts["da"]), ("pa", counts["pa"])]
    return statements, arrays
