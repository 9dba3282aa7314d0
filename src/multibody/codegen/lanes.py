"""``mb_eval_v``: the generated ``mb_eval`` over several runs at once (SIMD lanes), as C.

A sweep's batch loop (``integrators/batch.c``) steps ``MB_L`` runs in
lock-step, each with its own step size, and evaluates their right-hand sides
together. :func:`lanes_source` rewrites the generated ``mb_eval`` for that:
every temporary, state, constant and time becomes a GCC vector of ``MB_L``
doubles (``mb_vd``; the inputs ``r`` stay shared scalars), so the
arithmetic is the same IEEE operations in the same order, lane by lane, and
a lane's numbers are bit for bit those of the scalar ``mb_eval``. The
generated code's own sine and cosine (``mb_sin``, ``mb_cos``:
:mod:`multibody.codegen.trig_c`) become their vector form, four lanes per
instruction, one ``mb_v_own_sincos`` for a sine and a cosine of one
argument; calls of the C library (``pow``, ``exp``, ...) are made lane by
lane, the very functions the scalar code calls (a ``sin`` and ``cos`` of
one argument as one ``sincos`` per lane, as the compiler does for the
scalar code).

Only the plain form is rewritten (one function of ``const double``
statements and assignments of arithmetic, numbers and library calls, at
most ``MAX_STATEMENTS`` (150) of them); anything else (a big model, chunked
or not, a user's C function, a comparison) gives ``""``, and the batch
loop runs one run at a time.

Examples
--------
>>> src = '''static void mb_eval(double t, const double *x, const double *p, \\
... const double *k, const double *r, double *kin, double *M, double *f)
... {
...     const double c0 = mb_cos(x[1]);
...     kin[0] = x[2];
...     M[0] = p[0];
...     f[0] = p[1]*mb_sin(x[1]) + c0*r[0] + exp(x[2]);
... }
... '''
>>> "mb_v_own_sincos(x[1], &mb_s0, &mb_c0);" in lanes_source(src)
True
>>> lanes_source(src.replace("mb_cos(x[1])", "myfunction(x[1])"))
''
"""

from __future__ import annotations

import re

from .trig_c import LANES_C

__all__ = ["lanes_source"]

_SIGNATURE = ("static void mb_eval(double t, const double *x, const double *p, "
              "const double *k, const double *r, double *kin, double *M, double *f)")

#: C library functions of one or two doubles the rewrite calls lane by lane.
_UNARY = ("sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "asinh",
          "acosh", "atanh", "exp", "expm1", "log", "log1p", "log10", "log2", "sqrt", "cbrt",
          "fabs", "floor", "ceil", "erf", "erfc", "tgamma", "lgamma")
_BINARY = ("pow", "atan2", "hypot", "fmod", "copysign", "fmin", "fmax")
#: The generated code's own (codegen/trig_c.py), in vector form.
_OWN = ("mb_sin", "mb_cos")

_STATEMENT = re.compile(r"    (?:const double ([a-z]\d+)|((?:kin|M|f)\[\d+\])) = (.+);")
_UNUSED = re.compile(r"    (?:\(void\)\w+; ?)+")
_TOKEN = re.compile(r"\s*(?:(\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?)|"
                    r"([A-Za-z_]\w*)(\s*\()?|([-+*/(),\[\]]))")
_PAIR = re.compile(r"\b((?:mb_)?(?:sin|cos))\((t|[a-z]\d+|[xpk]\[\d+\])\)")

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
/* sin and cos of one argument: one sincos per lane (what GCC makes of the scalar pair). */
static inline void MB_LANE(mb_v_sincos)(mb_vd a, mb_vd *s, mb_vd *c)
{{
    for (int l = 0; l < MB_L; ++l) {{ const double x = a[l]; (*s)[l] = sin(x); (*c)[l] = cos(x); }}
}}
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
#if defined(__GNUC__) && !defined(__TINYC__)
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
#define mb_v_sincos MB_LANE(mb_v_sincos)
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
    start = model.find(_SIGNATURE + "\n{\n")
    if start < 0:
        return ""
    body_start = start + len(_SIGNATURE) + 3
    end = model.find("\n}\n", body_start - 1)
    if end < 0:
        return ""
    lines = [line for line in model[body_start:end].split("\n") if line.strip()]
    defined: set[str] = set()
    parsed = []
    for line in lines:
        if _UNUSED.fullmatch(line):
            continue
        match = _STATEMENT.fullmatch(line)
        if match is None or not _checked(match.group(3), defined):
            return ""
        name = match.group(1)
        parsed.append((name, match.group(2), match.group(3)))
        if name:
            defined.add(name)
    if len(parsed) > MAX_STATEMENTS:
        return ""
    # sin and cos of the same simple argument: one sincos, placed where the
    # argument is known (at the top for t, x, p and k; after a temporary's line);
    # the generated code's own (mb_sin, mb_cos) and the C library's apart.
    text = "\n".join(expression for _, _, expression in parsed)
    found: dict[tuple[bool, str], set[str]] = {}
    for function, argument in _PAIR.findall(text):
        found.setdefault((function.startswith("mb_"), argument), set()).add(function[-3:])
    pairs = {key: i for i, key in
             enumerate(key for key, functions in found.items() if len(functions) == 2)}

    def paired(key: tuple[bool, str]) -> str:
        i, (own, argument) = pairs[key], key
        sincos = "mb_v_own_sincos" if own else "mb_v_sincos"
        return f"    mb_vd mb_s{i}, mb_c{i}; {sincos}({argument}, &mb_s{i}, &mb_c{i});"

    def rewrite(expression: str) -> str:
        def pair(match: re.Match) -> str:
            function, argument = match.groups()
            i = pairs.get((function.startswith("mb_"), argument))
            return match.group(0) if i is None else f"mb_{function[-3]}{i}"
        expression = _PAIR.sub(pair, expression)
        return re.sub(r"\b([a-z]\w*)\(", lambda m: f"mb_v_{m.group(1)}(", expression)

    statements = [paired(key) for key in pairs if key[1] not in defined]
    for name, target, expression in parsed:
        value = f"MB_V({rewrite(expression)})"
        if name:
            statements.append(f"    const mb_vd {name} = {value};")
            statements += [paired(key) for key in pairs if key[1] == name]
        else:
            statements.append(f"    {target} = {value};")
    signature = ("static void MB_LANE(mb_eval_v)(mb_vd t, const mb_vd *x, const mb_vd *p, "
                 "const mb_vd *k, const double *r, mb_vd *kin, mb_vd *M, mb_vd *f)")
    unused = "    (void)t; (void)x; (void)p; (void)k; (void)r; (void)kin; (void)M; (void)f;"
    function = "\n".join([signature, "{", unused, *statements, "}"])
    return "\n".join([_prelude(), _variant(_functions() + "\n" + function), "#endif", ""])
