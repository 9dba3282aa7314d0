"""Compiled functions beside the equations of motion: linearization, constraints, outputs, events.

Three small families, each generated, compiled and cached like the
right-hand side (:mod:`multibody.codegen.c_engine`), each with a NumPy twin
(lambdify) for machines without a C compiler:

- :class:`LinearFunctions`: ``dx/dt`` with its exact Jacobians
  ``d(dx/dt)/dx`` and ``d(dx/dt)/dr`` at a point: forward mode over the
  CSE program of ``[q', f - M w]`` at the solved ``w = [u', lambda]``, then one
  solve per column with the factor of ``M`` (as
  :func:`~multibody.codegen.c_printer.jacobian_source` does for the stiff
  methods), so no symbolic inverse and no finite difference.
- :class:`ConstraintFunctions`: the residuals ``[f_c; f_v]`` of the
  configuration and velocity constraints and their Jacobian with respect to
  ``[x, r]``.
- :class:`TrajectoryFunctions`: outputs ``y(t, x, x', p, r)`` and event
  functions ``g(t, x, p, r)``, with the specified inputs given as expressions
  compiled in exactly as the engine has them, so they take the engine's own
  ``p`` and ``r``; their numbers are runtime parameters ``c``
  (:func:`multibody.inputs.parametrize`). The C loop of ``dopri.c`` calls the
  event function through a pointer.

Every function takes ``(t, x, xd, p, r, c, out)``: time, state, state
derivative, constants, inputs, the family's own parameters, result (those
it does not use are ignored).

Examples
--------
>>> import numpy as np
>>> from multibody.models import mass_spring_damper
>>> sys = mass_spring_damper(c=0.5, k=4.0)              # constants c, k, m
>>> lin = linear_functions(sys.equations, backend="numpy")
>>> xdot, jx, jr = lin.evaluate(0.0, np.array([1.0, 0.0]), np.array([0.5, 4.0, 1.0]),
...                             np.zeros(1))
>>> jx
array([[ 0. ,  1. ],
       [-4. , -0.5]])
"""

from __future__ import annotations

import ctypes
from importlib import resources

import numpy as np
import sympy as sm

from ..dag import gc_paused
from ..equations import EquationsOfMotion
from .c_expression import ArrayCPrinter, _names
from .c_printer import _PRELUDE, _chunked, _function, forward_mode, model_source, residual_program
from .fingerprint import cache_key, expression_digest, symbol_parts
from .prepared import prepare

__all__ = ["ConstraintFunctions", "LinearFunctions", "TrajectoryFunctions",
           "constraint_functions", "linear_functions", "trajectory_functions",
           "derivative_rule", "uses_compiler"]

_P = ctypes.c_void_p
_SIGNATURE = ("double t, const double *x, const double *xd, const double *p, "
              "const double *r, const double *c, double *out")
_ARGS = "t, x, xd, p, r, c, out"


def _static(name: str) -> str:
    return (resources.files("multibody") / "codegen" / name).read_text()


def uses_compiler(backend: str) -> bool:
    """Whether ``backend`` ('auto', 'c', 'numpy') means compiled C here.

    Raises
    ------
    CompilerNotFoundError
        For 'c' without a working compiler.
    """
    if backend == "numpy":
        return False
    from .compile import compiler_search, find_compiler

    if find_compiler() is not None:
        return True
    if backend == "c":
        from .c_engine import CompilerNotFoundError

        raise CompilerNotFoundError(f"no working C compiler: {compiler_search()}")
    return False


def _ptr(array: np.ndarray) -> int:
    return array.__array_interface__["data"][0]


def _f64(value, size: int | None = None) -> np.ndarray:
    array = np.ascontiguousarray(value, dtype=float)
    if size is not None and array.shape != (size,):
        raise ValueError(f"expected shape ({size},), not {array.shape}")
    return array


def derivative_rule(equations: EquationsOfMotion) -> dict:
    """``{time derivative: plain xd_i}``: the state derivatives an output may use.

    For Kane's method ``q'`` and ``u'``; for Lagrange's method (whose speeds
    are the ``q'``) the ``q''``. The ``xd_i`` are in the state order.
    """
    t = equations.time
    xd = _xd_symbols(len(equations.states))
    rule = {}
    for i, s in enumerate(equations.states):
        rule[s.diff(t)] = xd[i]
    return rule


def _xd_symbols(n: int) -> list:
    return list(sm.symbols(f"xd_0:{n}", real=True))


def _c_symbols(n: int) -> list:
    return list(sm.symbols(f"c_0:{n}", real=True))


def _c_names(equations: EquationsOfMotion, n_params: int) -> dict:
    names = _names(equations)
    names.update({s: f"xd[{i}]" for i, s in enumerate(_xd_symbols(len(equations.states)))})
    names.update({s: f"c[{i}]" for i, s in enumerate(_c_symbols(n_params))})
    return names


@gc_paused
def _vector_source(name: str, exprs: list, names: dict) -> str:
    """``void name(t, x, xd, p, r, c, out)`` computing ``out[i] = exprs[i]``."""
    targets = [f"out[{i}]" for i in range(len(exprs))]
    body = _function(f"{name}_impl", _SIGNATURE, _ARGS, targets, list(exprs),
                     ArrayCPrinter(dict(names)), "v")
    return body + f"\nvoid {name}({_SIGNATURE})\n{{\n    {name}_impl({_ARGS});\n}}\n"


@gc_paused
def _jacobian_source(name: str, exprs: list, variables: list, names: dict) -> str:
    """``int name(t, x, xd, p, r, c, out)``: d exprs/d variables, row-major, in ``out``."""
    n_v = len(variables)
    targets = [("out", i * n_v) for i in range(len(exprs))]
    statements, arrays = forward_mode(list(exprs), targets, variables, ArrayCPrinter(dict(names)))
    setup = [f"    memset(out, 0, sizeof(double) * {max(len(exprs) * n_v, 1)});"]
    return _chunked(name, _SIGNATURE, _ARGS, statements, arrays, heap=True, setup=setup)


def _key(kind: str, parts: list[str], compiler) -> str:
    # The package's source (these generators, solve.c, linear.c) is in cache_key.
    return cache_key(kind, parts, compiler)


def _build_library(kind: str, key_parts: list[str], parts, use) -> None:
    """The cached library of ``kind`` and ``key_parts``, built from the C ``parts()`` if needed.

    ``use(lib)`` is called with the library: the optimized one if cached,
    else a quick one at once and the optimized one later, from a background
    thread, when it is ready (:mod:`multibody.codegen.staged`).
    """
    from . import cache
    from .compile import find_compiler
    from .staged import StagedLibrary

    def build(folder, compiler, key):
        source = folder / "model.c"
        source.write_text("\n".join([*parts(), cache.key_source(key)]))
        compiler.build(source, folder / cache.LIBRARY)
        return 0

    # Every library (quick, optimized, swapped in later) is loaded by the cache's
    # checked loader (cache.load_library): never by a path that was not checked.
    compiler = find_compiler()
    assert compiler is not None, "the callers ask uses_compiler first"
    staged = StagedLibrary(lambda compiler: _key(kind, key_parts, compiler), compiler, build)
    use(staged.lib)
    staged.start(lambda path, lib: use(lib))


# -- linearization -----------------------------------------------------------------------


class LinearFunctions:
    """``dx/dt``, ``d(dx/dt)/dx`` and ``d(dx/dt)/dr`` at a point (C or NumPy).

    Built by :func:`linear_functions` from equations without input
    expressions: every specified input is an input of the linear model.
    """

    def __init__(self, equations: EquationsOfMotion):
        self.equations = equations
        self.n_x = len(equations.states)
        self.n_r = len(equations.specifieds)
        self.n_p = len(equations.constants)

    def evaluate(self, t: float, x, p, r) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """``(xdot, jx, jr)`` at ``(t, x, p, r)``, or None where ``M`` is singular."""
        raise NotImplementedError


class _CLinear(LinearFunctions):
    def __init__(self, equations: EquationsOfMotion):
        super().__init__(equations)
        eom = equations

        def parts():
            flat = eom.plain()   # the equations without input expressions (no lambdify)
            prep = prepare(eom, flat)
            return [model_source(eom, flat, prep), _jacobian_xr_source(eom, prep),
                    _static("solve.c"), _static("linear.c")]

        self._k: tuple = (None, None)    # (the p it was computed for, k)
        _build_library("linear", [expression_digest(eom.expressions()),
                                  expression_digest([x for pair in eom.program for x in pair]),
                                  *symbol_parts(eom)], parts, self._use)

    def _use(self, lib) -> None:
        lib.mb_nk.argtypes, lib.mb_nk.restype = [], ctypes.c_int
        lib.mb_constants_of.argtypes, lib.mb_constants_of.restype = [_P, _P], None
        lib.mb_linear_k.argtypes = [ctypes.c_double, _P, _P, _P, _P, _P, _P, _P]
        lib.mb_linear_k.restype = ctypes.c_int
        self._lib, self._k = lib, (None, None)   # its own constants k

    def evaluate(self, t, x, p, r):
        x, p, r = _f64(x, self.n_x), _f64(p, self.n_p), _f64(r, self.n_r)
        key = p.tobytes()
        if self._k[0] != key:
            k = np.empty(max(self._lib.mb_nk(), 1))
            self._lib.mb_constants_of(_ptr(p), _ptr(k))
            self._k = (key, k)
        k = self._k[1]
        xdot = np.empty(self.n_x)
        jx = np.empty((self.n_x, self.n_x))
        jr = np.empty((self.n_x, max(self.n_r, 1)))
        status = self._lib.mb_linear_k(float(t), _ptr(x), _ptr(p), _ptr(k), _ptr(r),
                                       _ptr(xdot), _ptr(jx), _ptr(jr))
        if status == -2:
            raise MemoryError("out of memory evaluating the Jacobian")
        if status != 0:
            return None
        return xdot, jx, jr[:, :self.n_r].copy()


@gc_paused
def _jacobian_xr_source(equations: EquationsOfMotion, prep) -> str:
    """``mb_eval_jac_xr``: d kin/d[x, r] and d(f - M w)/d[x, r] at fixed ``w``."""
    eom = equations
    n_q, n_m = len(eom.coordinates), eom.mass_matrix.shape[0]
    plain = eom.plain_symbols
    variables = list(plain["x"]) + list(plain["r"])
    n_z = len(variables)
    w = sm.symbols(f"w_0:{n_m}", real=True)
    g = [prep.forcing[i] - sm.Add(*[prep.mass[i][j] * w[j] for j in range(n_m)])
         for i in range(n_m)]
    targets = [("dk", i * n_z) for i in range(n_q)] + [("dg", i * n_z) for i in range(n_m)]
    names = _names(eom, {wi: f"w[{i}]" for i, wi in enumerate(w)})
    names.update({k: f"k[{i}]" for i, k in enumerate(prep.constants)})
    statements, arrays = forward_mode(list(prep.kin) + g, targets, variables, ArrayCPrinter(names),
                                      residual_program(eom, prep, w))
    params = ("double t, const double *x, const double *p, const double *k, const double *r, "
              "const double *w, double *dk, double *dg")
    setup = [f"    memset(dk, 0, sizeof(double) * {max(n_q * n_z, 1)});",
             f"    memset(dg, 0, sizeof(double) * {max(n_m * n_z, 1)});"]
    return "#include <stdlib.h>\n#include <string.h>\n" + _chunked(
        "mb_eval_jac_xr", params, "t, x, p, k, r, w, dk, dg", statements, arrays, heap=True,
        setup=setup)


class _NumpyLinear(LinearFunctions):
    """The same numbers from SymPy's derivatives, lambdified (slow to build for big models)."""

    def __init__(self, equations: EquationsOfMotion):
        super().__init__(equations)
        from .numpy_engine import NumpyEngine

        eom = equations
        plain = eom.plain_symbols
        engine = NumpyEngine(eom, {})
        flat, program = engine.plain_expressions(), engine.plain_program()
        n_q, n_m = len(eom.coordinates), eom.mass_matrix.shape[0]
        kin = flat[:n_q]
        mass = sm.Matrix(n_m, n_m, flat[n_q:n_q + n_m * n_m])
        forcing = flat[n_q + n_m * n_m:]
        w = sm.symbols(f"w_0:{n_m}", real=True)
        z = list(plain["x"]) + list(plain["r"])
        g = [forcing[i] - sm.Add(*[mass[i, j] * w[j] for j in range(n_m)]) for i in range(n_m)]
        assignments, jacobian = _program_jacobian(program, kin + g, z)
        args = (plain["t"], plain["x"], plain["p"], plain["r"])
        self._n_q, self._n_m = n_q, n_m
        # Equations with a program (multibody's own forming) keep it as the
        # functions' statements; expanding it would make giant expressions.
        self._eval = sm.lambdify(args, [kin, list(mass), forcing], modules="numpy",
                                 cse=(lambda exprs: (program, exprs)) if program else True)
        self._jac = sm.lambdify(args + (list(w),), [jacobian[:n_q], jacobian[n_q:]],
                                modules="numpy",
                                cse=(lambda exprs: (assignments, exprs)) if program else True)

    def evaluate(self, t, x, p, r):
        x, p, r = _f64(x, self.n_x), _f64(p, self.n_p), _f64(r, self.n_r)
        kin, mass, forcing = (np.asarray(a, dtype=float) for a in self._eval(t, x, p, r))
        n_q, n_m = self._n_q, self._n_m
        mass = mass.reshape(n_m, n_m)
        try:
            w = np.linalg.solve(mass, forcing.reshape(-1))
        except np.linalg.LinAlgError:
            return None
        dk, dg = (np.asarray(a, dtype=float) for a in self._jac(t, x, p, r, w))
        dk = dk.reshape(n_q, self.n_x + self.n_r)
        du = np.linalg.solve(mass, dg.reshape(n_m, self.n_x + self.n_r))
        n_u = self.n_x - n_q
        jz = np.vstack([dk, du[:n_u]])
        xdot = np.concatenate([kin.reshape(-1), w[:n_u]])
        return xdot, jz[:, :self.n_x].copy(), jz[:, self.n_x:].copy()


def _program_jacobian(program: list, outputs: list, variables: list) -> tuple[list, list]:
    """Forward mode in SymPy: the Jacobian of ``outputs`` over a straight-line ``program``.

    Each assignment ``z_i = e_i`` gets assignments for its nonzero
    derivatives ``dz_i/dv = sum_s de_i/ds * ds/dv``; the Jacobian's entries
    are in the variables and those new symbols, so its size stays linear in
    the program (the C twin is :func:`~multibody.codegen.c_printer.forward_mode`).

    Returns
    -------
    assignments : list of (sympy.Symbol, sympy.Expr)
        The program with the derivative assignments interleaved.
    jacobian : list of list of sympy.Expr
        ``d outputs[i] / d variables[m]``.
    """
    index = {v: m for m, v in enumerate(variables)}
    gradients: dict = {}
    assignments: list = []

    def chain(expr) -> dict:
        terms: dict = {}
        for symbol in expr.free_symbols:
            if symbol in index:
                terms[index[symbol]] = terms.get(index[symbol], 0) + expr.diff(symbol)
            elif gradients.get(symbol):
                d = expr.diff(symbol)
                for m, name in gradients[symbol].items():
                    terms[m] = terms.get(m, 0) + d * name
        return {m: term for m, term in terms.items() if term != 0}

    for symbol, expr in program:
        assignments.append((symbol, expr))
        gradient = {}
        for m, term in chain(expr).items():
            name = sm.Symbol(f"_mb_d{len(assignments)}", real=True)
            assignments.append((name, term))
            gradient[m] = name
        gradients[symbol] = gradient
    jacobian = []
    for expr in outputs:
        row = [sm.S.Zero] * len(variables)
        for m, term in chain(sm.sympify(expr)).items():
            row[m] = term
        jacobian.append(row)
    return assignments, jacobian


def linear_functions(equations: EquationsOfMotion, backend: str = "auto") -> LinearFunctions:
    """:class:`LinearFunctions` for ``equations``: compiled C, or NumPy.

    ``backend`` as for :class:`multibody.System`: 'c', 'numpy', or 'auto'
    (C when a compiler works).
    """
    if uses_compiler(backend):
        return _CLinear(equations)
    return _NumpyLinear(equations)


# -- constraints -------------------------------------------------------------------------


class ConstraintFunctions:
    """``[f_c; f_v]`` at ``(t, x, p, r)`` and its Jacobian ``d/d[x, r]`` (C or NumPy)."""

    def __init__(self, equations: EquationsOfMotion):
        self.equations = equations
        self.n_c = len(equations.constraint_expressions())
        self.n_x = len(equations.states)
        self.n_r = len(equations.specifieds)
        self.n_p = len(equations.constants)

    def _plain(self) -> list:
        return [self.equations.to_plain(e) for e in self.equations.constraint_expressions()]

    def _variables(self) -> list:
        plain = self.equations.plain_symbols
        return list(plain["x"]) + list(plain["r"])

    def values(self, t: float, x, p, r) -> np.ndarray:
        """The residuals, configuration constraints first."""
        raise NotImplementedError

    def jacobian(self, t: float, x, p, r) -> np.ndarray:
        """Shape ``(n_c, n_x + n_r)``: the derivatives with respect to ``[x, r]``."""
        raise NotImplementedError


class _CConstraints(ConstraintFunctions):
    def __init__(self, equations: EquationsOfMotion):
        super().__init__(equations)
        eom = equations
        names = _c_names(eom, 0)

        def parts():
            exprs = self._plain()
            return [_PRELUDE, "#include <stdlib.h>\n#include <string.h>\n",
                    _vector_source("mb_constraints", exprs, names),
                    _jacobian_source("mb_constraints_jac", exprs, self._variables(), names),
                    (f"int mb_constraints_jac_k({_SIGNATURE})\n{{\n"
                     f"    return mb_constraints_jac({_ARGS});\n}}\n")]

        self._empty = np.zeros(1)
        _build_library("constraints", [expression_digest(eom.constraint_expressions()),
                                       *symbol_parts(eom)], parts, self._use)

    def _use(self, lib) -> None:
        for name in ("mb_constraints", "mb_constraints_jac_k"):
            function = getattr(lib, name)
            function.argtypes = [ctypes.c_double] + [_P] * 6
        lib.mb_constraints.restype = None
        lib.mb_constraints_jac_k.restype = ctypes.c_int
        self._lib = lib

    def values(self, t, x, p, r):
        x, p, r = _f64(x, self.n_x), _f64(p, self.n_p), _f64(r, self.n_r)
        out = np.empty(max(self.n_c, 1))
        e = _ptr(self._empty)
        self._lib.mb_constraints(float(t), _ptr(x), e, _ptr(p), _ptr(r), e, _ptr(out))
        return out[:self.n_c].copy()

    def jacobian(self, t, x, p, r):
        x, p, r = _f64(x, self.n_x), _f64(p, self.n_p), _f64(r, self.n_r)
        out = np.empty((max(self.n_c, 1), self.n_x + self.n_r))
        e = _ptr(self._empty)
        if self._lib.mb_constraints_jac_k(float(t), _ptr(x), e, _ptr(p), _ptr(r), e,
                                          _ptr(out)) != 0:
            raise MemoryError("out of memory evaluating the constraint Jacobian")
        return out[:self.n_c].copy()


class _NumpyConstraints(ConstraintFunctions):
    def __init__(self, equations: EquationsOfMotion):
        super().__init__(equations)
        plain = equations.plain_symbols
        exprs = sm.Matrix(self._plain()) if self.n_c else sm.zeros(0, 1)
        args = (plain["t"], plain["x"], plain["p"], plain["r"])
        self._values = sm.lambdify(args, list(exprs), modules="numpy", cse=True)
        self._jac = sm.lambdify(args, exprs.jacobian(self._variables()), modules="numpy",
                                cse=True)

    def values(self, t, x, p, r):
        x, p, r = _f64(x, self.n_x), _f64(p, self.n_p), _f64(r, self.n_r)
        return np.asarray(self._values(t, x, p, r), dtype=float).reshape(self.n_c)

    def jacobian(self, t, x, p, r):
        x, p, r = _f64(x, self.n_x), _f64(p, self.n_p), _f64(r, self.n_r)
        if not self.n_c:
            return np.zeros((0, self.n_x + self.n_r))
        return np.asarray(self._jac(t, x, p, r), dtype=float).reshape(
            self.n_c, self.n_x + self.n_r)


def constraint_functions(equations: EquationsOfMotion,
                         backend: str = "auto") -> ConstraintFunctions:
    """:class:`ConstraintFunctions` for ``equations``: compiled C, or NumPy."""
    if uses_compiler(backend):
        return _CConstraints(equations)
    return _NumpyConstraints(equations)


# -- outputs and events along a run ------------------------------------------------------


class TrajectoryFunctions:
    """Outputs and event functions evaluated along a run (C or NumPy).

    Parameters
    ----------
    equations : EquationsOfMotion
        The engine's equations (with its extra constants): ``p`` is the engine's.
    expressions : dict
        The engine's input expressions ``{slot: expr}``, compiled in.
    outputs : list of sympy.Expr
        In the system's symbols; may use the state derivatives (``q'``, ``u'``).
    events : list of sympy.Expr
        In the system's symbols (no state derivatives).
    parameters : list of sympy.Symbol
        The parameter symbols in ``outputs`` and ``events`` (their numbers,
        see :func:`multibody.inputs.parametrize`), in the order of ``c``.
    """

    def __init__(self, equations: EquationsOfMotion, expressions: dict, outputs: list,
                 events: list, parameters: list):
        self.equations = equations
        self.n_outputs, self.n_events = len(outputs), len(events)
        self.n_x = len(equations.states)
        self.n_r = len(equations.specifieds)
        self.n_p = len(equations.constants)
        self.n_c = len(parameters)
        plain = equations.plain_symbols
        r = plain["r"]
        inputs = {r[slot]: equations.to_plain(expr) for slot, expr in expressions.items()}
        rule = dict(derivative_rule(equations))
        rule.update(zip(parameters, _c_symbols(len(parameters))))

        def plain_of(expr):
            # Derivatives and parameters first (xreplace is top-down, so a
            # speed's derivative is replaced whole), then the plain symbols,
            # then the input expressions in place of their r slots.
            out = equations.to_plain(sm.sympify(expr).xreplace(rule))
            return out.xreplace(inputs) if inputs else out

        self._outputs = [plain_of(e) for e in outputs]
        self._events = [plain_of(e) for e in events]

    def outputs(self, times, states, derivatives, p, inputs, c) -> np.ndarray:
        """Shape ``(len(times), n_outputs)``; ``inputs`` is ``(len(times), n_r)``."""
        raise NotImplementedError

    def events(self, t: float, x, p, r, c) -> np.ndarray:
        """The event functions' values at one point."""
        raise NotImplementedError

    #: Whether an output uses the state derivatives (set by the System).
    needs_derivatives: bool = False

    #: The address of ``int mb_event_fn(void *data, double t, const double *x,
    #: double *g)`` for the C loop, or None (NumPy).
    event_pointer: int | None = None


class _CTrajectory(TrajectoryFunctions):
    def __init__(self, equations, expressions, outputs, events, parameters):
        super().__init__(equations, expressions, outputs, events, parameters)
        eom = equations
        names = _c_names(eom, self.n_c)
        glue = f"""
/* The event function the C loop calls: data points to {{p, r, c}}. */
int mb_event_fn(void *data, double t, const double *x, double *g)
{{
    const double **d = (const double **)data;
    mb_event_values(t, x, x, d[0], d[1], d[2], g);
    return 0;
}}

/* The outputs at n points: rows of x, xd, r; r has MB_TR_NR entries a row. */
void mb_outputs_many(int n, const double *times, const double *x, const double *xd,
                     const double *p, const double *r, const double *c, double *out)
{{
    for (int i = 0; i < n; ++i)
        mb_outputs(times[i], x + (size_t)i * {self.n_x}, xd + (size_t)i * {self.n_x}, p,
                   r + (size_t)i * {max(self.n_r, 1)}, c,
                   out + (size_t)i * {max(self.n_outputs, 1)});
}}
"""

        def parts():
            return [_PRELUDE, "#include <stddef.h>\n",
                    _vector_source("mb_outputs", self._outputs, names),
                    _vector_source("mb_event_values", self._events, names), glue]

        _build_library("trajectory", [expression_digest(self._outputs + self._events),
                                      str(self.n_outputs), str(self.n_c), *symbol_parts(eom)],
                       parts, self._use)

    def _use(self, lib) -> None:
        lib.mb_outputs_many.argtypes = [ctypes.c_int] + [_P] * 7
        lib.mb_outputs_many.restype = None
        lib.mb_event_values.argtypes = [ctypes.c_double] + [_P] * 6
        lib.mb_event_values.restype = None
        # The pointer first: a run reads it, then calls into the library it belongs to.
        self.event_pointer = ctypes.cast(lib.mb_event_fn, ctypes.c_void_p).value
        self._lib = lib

    def outputs(self, times, states, derivatives, p, inputs, c):
        n = len(times)
        times = _f64(times)
        states = np.ascontiguousarray(states, dtype=float).reshape(n, self.n_x)
        derivatives = np.ascontiguousarray(derivatives, dtype=float).reshape(n, self.n_x)
        r = np.zeros((n, max(self.n_r, 1)))
        r[:, :self.n_r] = np.asarray(inputs, dtype=float).reshape(n, self.n_r)
        p, c = _f64(p, self.n_p), np.ascontiguousarray(np.append(c, 0.0), dtype=float)
        out = np.empty((n, max(self.n_outputs, 1)))
        self._lib.mb_outputs_many(n, _ptr(times), _ptr(states), _ptr(derivatives), _ptr(p),
                                  _ptr(r), _ptr(c), _ptr(out))
        return out[:, :self.n_outputs].copy()

    def events(self, t, x, p, r, c):
        x, p = _f64(x, self.n_x), _f64(p, self.n_p)
        r = np.ascontiguousarray(np.append(r, 0.0), dtype=float)
        c = np.ascontiguousarray(np.append(c, 0.0), dtype=float)
        out = np.empty(max(self.n_events, 1))
        self._lib.mb_event_values(float(t), _ptr(x), _ptr(x), _ptr(p), _ptr(r), _ptr(c),
                                  _ptr(out))
        return out[:self.n_events].copy()


class _NumpyTrajectory(TrajectoryFunctions):
    def __init__(self, equations, expressions, outputs, events, parameters):
        super().__init__(equations, expressions, outputs, events, parameters)
        plain = equations.plain_symbols
        args = (plain["t"], plain["x"], _xd_symbols(self.n_x), plain["p"], plain["r"],
                _c_symbols(self.n_c))
        self._out = sm.lambdify(args, self._outputs, modules="numpy", cse=True)
        self._ev = sm.lambdify(args, self._events, modules="numpy", cse=True)

    def outputs(self, times, states, derivatives, p, inputs, c):
        n = len(times)
        out = np.empty((n, self.n_outputs))
        for i in range(n):
            out[i] = np.asarray(self._out(times[i], states[i], derivatives[i], p, inputs[i], c),
                                dtype=float).reshape(self.n_outputs)
        return out

    def events(self, t, x, p, r, c):
        return np.asarray(self._ev(t, x, x, p, r, c), dtype=float).reshape(self.n_events)


def trajectory_functions(equations: EquationsOfMotion, expressions: dict, outputs: list,
                         events: list, parameters: list,
                         compiled: bool) -> TrajectoryFunctions:
    """:class:`TrajectoryFunctions`: compiled C if ``compiled``, else NumPy."""
    cls = _CTrajectory if compiled else _NumpyTrajectory
    return cls(equations, expressions, outputs, events, parameters)
