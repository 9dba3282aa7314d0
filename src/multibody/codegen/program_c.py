"""C for equations that come with a straight-line program (multibody's own forming).

:func:`multibody.codegen.prepared.prepare` splits the program of
``EquationsOfMotion.program`` into what depends on the constants only
(computed once per run by ``mb_constants``, into ``k``) and what varies
(computed by ``mb_eval``, into ``z``). Here both become C, one statement per
assignment, without any global common-subexpression pass (the program has
its sharing already):

- a small model is one function with local variables, as SymPy-formed models are;
- a big one is split into functions of ``CHUNK`` statements (GCC's time is
  superlinear in the size of one function) spread over ``parts`` source
  files that compile in parallel; ``main`` calls them in order.

Examples
--------
>>> from multibody.models import n_link_pendulum_on_cart
>>> sys = n_link_pendulum_on_cart(2)
>>> from multibody.codegen.numpy_engine import NumpyEngine
>>> engine = NumpyEngine(sys.equations, {})
>>> from multibody.codegen.prepared import prepare
>>> prep = prepare(sys.equations, engine.plain_expressions(), engine.plain_program())
>>> main, parts = program_sources(sys.equations, prep)
>>> 'static void mb_eval' in main, parts
(True, [])
"""

from __future__ import annotations

from .c_expression import FastPrinter, _names
from .prepared import evaluate_targets
from .trig_c import SCALAR_C

__all__ = ["CHUNK", "LOCALS_LIMIT", "FastPrinter", "program_sources", "statement_count"]

#: Statements per generated function when the program is split.
CHUNK = 400
#: Up to this many statements in all, one function with local variables.
LOCALS_LIMIT = 600

_EVAL_PARAMS = ("double t, const double *x, const double *p, const double *k, "
                "const double *r, double *z, double *kin, double *M, double *f")
_EVAL_ARGS = "t, x, p, k, r, z, kin, M, f"
_CONST_PARAMS = "const double *p, double *k"
_CONST_ARGS = "p, k"


def statement_count(prep) -> int:
    """How many C statements ``mb_constants`` and ``mb_eval`` will have."""
    n_m = len(prep.mass)
    cells = 0 if prep.identity else n_m * (n_m + 1) // 2 if prep.symmetric else n_m * n_m
    return len(prep.constants) + len(prep.program) + len(prep.kin) + cells + len(prep.forcing)


def _split(statements: list[str], kind: str) -> list[tuple[str, list[str]]]:
    return [(f"mb_{kind}_part{j // CHUNK}", statements[j:j + CHUNK])
            for j in range(0, len(statements), CHUNK)]


def program_sources(equations, prep, parts: int = 0, printer_class=None) -> tuple[str, list]:
    """``(main, part_sources)``: C of ``mb_constants`` and ``mb_eval`` for ``prep``.

    With ``parts=0`` (or a small program), ``main`` defines both (static, as
    ``solve.c`` expects) and ``part_sources`` is empty. Otherwise ``main``
    only declares them (hidden visibility) and the ``parts`` part sources
    define them and the chunk functions: each compiles on its own, in
    parallel with ``main`` (which holds the solver and the integrators).
    """
    names = _names(equations)
    for i, symbol in enumerate(prep.constants):
        names[symbol] = f"k[{i}]"
    total = statement_count(prep)
    small = total <= LOCALS_LIMIT
    for i, (symbol, _) in enumerate(prep.program):
        names[symbol] = f"z{i}" if small else f"z[{i}]"
    printer = (printer_class or FastPrinter)(names)
    doprint = printer.doprint

    from ..progress import progress_bar

    targets = list(zip(*evaluate_targets(prep)))
    if prep.identity:       # solve.c reads no M (MB_IDENTITY)
        targets = [(target, e) for target, e in targets if not target.startswith("M[")]
    with progress_bar(total, "generating C", unit="stmt") as bar:
        constant_lines = []
        for i, e in enumerate(prep.constants.values()):
            constant_lines.append(f"    k[{i}] = {doprint(e)};")
        bar.update(len(constant_lines))
        eval_lines = []
        for i, (_, e) in enumerate(prep.program):
            eval_lines.append(f"    const double z{i} = {doprint(e)};" if small else
                              f"    z[{i}] = {doprint(e)};")
            if i % 500 == 499:
                bar.update(500)
        bar.update(len(prep.program) % 500)
        for j, (target, e) in enumerate(targets):
            eval_lines.append(f"    {target} = {doprint(e)};")
            if j % 500 == 499:
                bar.update(500)
        bar.update(len(targets) % 500)

    head = ["#include <math.h>",
            "#if defined(__GNUC__)",
            "#define MB_NOINLINE __attribute__((noinline))",
            "#define MB_HIDDEN __attribute__((visibility(\"hidden\")))",
            "#else",
            "#define MB_NOINLINE",
            "#define MB_HIDDEN",
            "#endif", SCALAR_C]
    if small:
        body = ["static void mb_constants(const double *p, double *k)", "{",
                "    (void)p; (void)k;", *constant_lines, "}", "",
                ("static void mb_eval(double t, const double *x, const double *p, "
                 "const double *k, const double *r, double *kin, double *M, double *f)"), "{",
                "    (void)t; (void)x; (void)p; (void)k; (void)r;", *eval_lines, "}", ""]
        return "\n".join(head + body), []

    functions = ([("const", name, lines) for name, lines in _split(constant_lines, "const")]
                 + [("eval", name, lines) for name, lines in _split(eval_lines, "eval")])
    split = parts > 0
    linkage = "MB_HIDDEN" if split else "static MB_NOINLINE"

    def define(kind, name, lines):
        params = _CONST_PARAMS if kind == "const" else _EVAL_PARAMS
        unused = "    (void)p;" if kind == "const" else \
            "    (void)t; (void)x; (void)p; (void)k; (void)r; (void)z;"
        return [f"{linkage} void {name}({params})", "{", unused, *lines, "}", ""]

    prototypes = [f"{linkage} void {name}({_CONST_PARAMS if kind == 'const' else _EVAL_PARAMS});"
                  for kind, name, _ in functions]
    const_calls = [f"    {name}({_CONST_ARGS});" for kind, name, _ in functions if kind == "const"]
    eval_calls = [f"    {name}({_EVAL_ARGS});" for kind, name, _ in functions if kind == "eval"]
    n_z = max(len(prep.program), 1)
    entry = "MB_HIDDEN" if split else "static"
    eval_signature = (f"{entry} void mb_eval(double t, const double *x, const double *p, "
                      "const double *k, const double *r, double *kin, double *M, double *f)")
    const_signature = f"{entry} void mb_constants(const double *p, double *k)"
    callers = [const_signature, "{", "    (void)p; (void)k;", *const_calls, "}", "",
               "/* z: the program's varying intermediates, 8 bytes each, on the stack. */",
               eval_signature, "{", f"    double z[{n_z}];", *eval_calls, "}", ""]
    if not split:
        definitions = [line for kind, name, lines in functions
                       for line in define(kind, name, lines)]
        return "\n".join(head + prototypes + [""] + definitions + callers), []
    # Split: main declares mb_constants and mb_eval (solve.c calls them); the
    # parts define them and the chunk functions, balanced by statements.
    spread: list[list] = [[] for _ in range(parts)]
    sizes = [0] * parts
    for function in sorted(functions, key=lambda f: -len(f[2])):
        j = sizes.index(min(sizes))
        spread[j].append(function)
        sizes[j] += len(function[2])
    sources = []
    for j, group in enumerate(spread):
        lines = list(head)
        if j == 0:
            lines += prototypes + [""] + callers
        for kind, name, body in group:
            lines += define(kind, name, body)
        sources.append("\n".join(lines))
    main = head + [const_signature + ";", eval_signature + ";", ""]
    return "\n".join(main), sources
