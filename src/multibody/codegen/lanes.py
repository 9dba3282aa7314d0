"""``mb_eval_v``: the generated ``mb_eval`` over several runs at once (SIMD lanes), as C.

A sweep's batch loop (``integrators/batch.c``) steps ``MB_L`` runs in
lock-step, each with its own step size, and evaluates their right-hand sides
together. :func:`lanes_source` rewrites the generated ``mb_eval`` for that:
every temporary, state, constant and time becomes a GCC vector of ``MB_L``
doubles (``mb_vd``; the inputs ``r`` stay shared scalars), so the
arithmetic is the same IEEE operations in the same order, lane by lane, and
a lane's numbers are bit for bit those of the scalar ``mb_eval``. Its sine
and cosine (``mb_sin``, ``mb_cos`` and ``mb_sincos``: the generated code's
own, :mod:`multibody.codegen.trig_c`) become their vector form, four lanes
per instruction; calls of the C library (``pow``, ``exp``, ...) are made
lane by lane, the very functions the scalar code calls.

Only the plain form is rewritten (one function of ``const double``
statements and assignments of arithmetic, numbers and library calls, at
most ``MAX_STATEMENTS`` (150) of them); anything else (a big model, chunked
or not, a user's C function, a comparison) gives ``""``, and the batch
loop runs one run at a time.

Examples
--------
>>> from multibody.codegen.trig_c import EVAL_SIGNATURE, own_trig
>>> src = own_trig(EVAL_SIGNATURE + '''
... {
...     const double c0 = cos(x[1]);
...     kin[0] = x[2];
...     M[0] = p[0];
...     f[0] = p[1]*sin(x[1]) + c0*r[0] + exp(x[2]);
... }
... ''')
>>> "mb_v_own_sincos(x[1], &mb_s0, &mb_c0);" in lanes_source(src)
True
>>> lanes_source(src.replace("exp(x[2])", "myfunction(x[2])"))
''
"""

from __future__ import annotations

import re

from .trig_c import LANES_C, SINCOS, STATEMENT, UNUSED, eval_lines

__all__ = ["lanes_source"]

#: C library functions of one or two doubles the rewrite calls lane by lane (not
#: sin and cos: own_trig made every one of them the generated code's own, below).
_UNARY = ("tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "asinh",
          "acosh", "atanh", "exp", "expm1", "log", "log1p", "log10", "log2", "sqrt", "cbrt",
          "fabs", "floor", "ceil", "erf", "erfc", "tgamma", "lgamma")
_BINARY = ("pow", "atan2", "hypot", "fmod", "copysign", "fmin", "fmax")
#: The generated code's own (codegen/trig_c.py), in vector form.
_OWN = ("mb_sin", "mb_cos")

_TOKEN = re.compile(r"\s*(?:(\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?)|"
                    r"([A-Za-z_]\w*)(\s*\()?|([-+*/(),\[\]]))")

#: Lane counts the batch loop is compiled for (doubles per vector).
LANES = 4

#: The largest ``mb_eval`` (statements) rewritten: the vector form and the
#: lane loop make the sweeps' batch library (``CEngine.batch_library``,
#: built by the first sweep) take about 1.3-1.6x the optimizing compiler's
#: time of the model's own, which for the small models sweeps are made of
#: is a second or two once, and cached; bigger models go one run at a time.
MAX_STATEMENTS = 150


def _checked(expression: str, defined: set[str]) -> bool:
    """Whether ``expression`` holds only what the rewrite knows (see the module doc)."""
    position = 0
    while position < len(expression):
        match = _TOKEN.match(expression, position)
        if match is None or match.end() == position:
            return expression[position:].strip() == ""
        position = match.end()
        name, call = match.group(2), match.group(3)
        if name is None:
            continue
        if call:
            if name not in _UNARY and name not in _BINARY and name not in _OWN:
                return False
        elif name not in ("t", "x", "p", "k", "r") and name not in defined:
            return False
    return True


def _functions() -> str:
    """The library calls lane by lane, named for one variant (``MB_LANE``)."""
    unary = "\n".join(
        f"static inline mb_vd MB_LANE(mb_v_{name}_)(mb_vd a) {{ mb_vd v; "
        f"for (int l = 0; l < MB_L; ++l) v[l] = {name}(a[l]); return v; }}" for name in _UNARY)
    binary = "\n".join(
        f"static inline mb_vd MB_LANE(mb_v_{name}_)(mb_vd a, mb_vd b) {{ mb_vd v; "
        f"for (int l = 0; l < MB_L; ++l) v[l] = {name}(a[l], b[l]); return v; }}"
        for name in _BINARY)
    return f"""{LANES_C}
{unary}
{binary}
"""


def _prelude() -> str:
    macros = "\n".join(f"#define mb_v_{name}(a) MB_LANE(mb_v_{name}_)(MB_V(a))"
                        for name in _UNARY)
    macros += "\n" + "\n".join(f"#define mb_v_{name}(a, b) MB_LANE(mb_v_{name}_)(MB_V(a), MB_V(b))"
                                for name in _BINARY)
    return f"""
/* mb_eval over MB_L runs at once (codegen/lanes.py): lane l of every vector is run l.
 * MB_LANE(name) is name_avx2 on x86-64 GCC (compiled under target("avx2"),
 * no FMA: the same operations, four lanes per instruction), else
 * name_generic; integrators/lanes.c is compiled the same way. */
#if defined(__GNUC__) && !defined(__TINYC__) && !defined(__FAST_MATH__)
#define MB_EVAL_V 1
#define MB_L {LANES}
#if defined(__x86_64__) && !defined(__clang__)
#define MB_LANES_AVX2 1      /* x86-64: the AVX2 variant only (CPUs without: one run at a time) */
#else
#define MB_LANES_GENERIC 1
#endif
typedef double mb_vd __attribute__((vector_size(sizeof(double) * MB_L)));
/* A scalar or a vector, as a vector (x * 1 is x exactly, and folded away). */
#define MB_V(e) ((e) * (mb_vd){{{", ".join(["1.0"] * LANES)}}})
#define mb_v_own_sincos(a, s, c) MB_LANE(mb_v_own_sincos)(MB_V(a), s, c)
#define mb_v_mb_sin(a) MB_LANE(mb_v_own_sin)(MB_V(a))
#define mb_v_mb_cos(a) MB_LANE(mb_v_own_cos)(MB_V(a))
{macros}
"""


def _variant(functions: str) -> str:
    """``functions`` as name_avx2 under target("avx2") on x86-64, else as name_generic."""
    return "\n".join([
        "#ifdef MB_LANES_GENERIC", "#define MB_LANE(name) name##_generic", functions,
        "#undef MB_LANE", "#endif", "#ifdef MB_LANES_AVX2", "#pragma GCC push_options",
        '#pragma GCC target("avx2")',
        "#define MB_LANE(name) name##_avx2", functions, "#undef MB_LANE",
        "#pragma GCC pop_options", "#endif", ""])


def _vector(expression: str) -> str:
    """``expression`` over the lanes: every call ``f(`` made ``mb_v_f(`` (macros above)."""
    return re.sub(r"\b([a-z]\w*)\(", lambda m: f"mb_v_{m.group(1)}(", expression)


def lanes_source(model: str) -> str:
    """C of ``mb_eval_v`` (and its helpers) for the model source ``model``, or ``""``.

    Parameters
    ----------
    model : str
        The generated model source holding ``mb_eval`` (its plain form).

    Returns
    -------
    str
        Code that defines ``MB_EVAL_V`` and ``static void mb_eval_v_avx2(mb_vd t,
        const mb_vd *x, const mb_vd *p, const mb_vd *k, const double *r,
        mb_vd *kin, mb_vd *M, mb_vd *f)`` on x86-64 (``MB_LANES_AVX2``), else
        ``mb_eval_v_generic`` (``MB_LANES_GENERIC``), under ``#if`` GCC-style
        vectors; or ``""`` if ``mb_eval`` is not in the form the rewrite knows.
    """
    found = eval_lines(model)
    if found is None:
        return ""
    defined: set[str] = set()
    statements = []
    pairs = 0                           # own_trig's sincos lines: not in the budget
    for line in found[2]:
        if UNUSED.fullmatch(line):
            continue
        pair = SINCOS.fullmatch(line)
        if pair is not None:            # own_trig's: the same sincos over the lanes
            s, c, argument = pair.groups()
            if not _checked(argument, defined):
                return ""
            statements.append(f"    mb_vd {s}, {c}; mb_v_own_sincos({_vector(argument)}, "
                              f"&{s}, &{c});")
            defined.update((s, c))
            pairs += 1
            continue
        match = STATEMENT.fullmatch(line)
        if match is None or not _checked(match.group(3), defined):
            return ""
        name, target, expression = match.groups()
        if name:
            statements.append(f"    const mb_vd {name} = MB_V({_vector(expression)});")
            defined.add(name)
        else:
            statements.append(f"    {target} = MB_V({_vector(expression)});")
    if len(statements) - pairs > MAX_STATEMENTS:
        return ""
    signature = ("static void MB_LANE(mb_eval_v)(mb_vd t, const mb_vd *x, const mb_vd *p, "
                 "const mb_vd *k, const double *r, mb_vd *kin, mb_vd *M, mb_vd *f)")
    unused = "    (void)t; (void)x; (void)p; (void)k; (void)r; (void)kin; (void)M; (void)f;"
    function = "\n".join([signature, "{", unused, *statements, "}"])
    return "\n".join([_prelude(), _variant(_functions() + "\n" + function), "#endif", ""])
