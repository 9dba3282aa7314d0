"""``ODEFunction``: generated code called with PyDy's argument forms, ``rhs(x, t, r, p)``.

What PyDy's ``generate_ode_function`` returns, made here from multibody's
engines (the compiled C one, or NumPy for ``'lambdify'``) by
:func:`make_ode_function`, which both :func:`multibody.pydy_api.ode_function`
(from a System) and
:func:`multibody.codegen.ode_function_generators.generate_ode_function` (from
the matrices) call. The argument forms, as in PyDy: ``p`` an array or a dict
``{constant: value}``; ``r`` an array, a function ``r(x, t)`` returning one, or
a dict in any of the forms of :mod:`multibody.inputs`.
"""

from __future__ import annotations

import operator
import shutil
import threading
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np
import sympy as sm

from ..atomic import atomic_path
from ..equations import symbol_name
from ..errors import InputError
from ..keys import resolve_key
from . import build_engine

__all__ = ["GENERATORS", "ODEFunction", "SYMPY_METHODS", "check_linear_solver",
           "from_symbols_values", "is_symbols_values", "make_ode_function"]


#: PyDy's generator names and the multibody backend each becomes.
GENERATORS = {"lambdify": "numpy", "numpy": "numpy", "cython": "c", "c": "c",
              "auto": "auto"}
_ARG_TYPES = {"constants": (None, "array", "dictionary"),
              "specifieds": (None, "array", "function", "dictionary")}


def from_symbols_values(specifieds: Mapping) -> Mapping:
    """PyDy's older form ``{'symbols': [...], 'values': ...}`` as ``{(symbols...): values}``.

    Anything else is returned as it is.

    Examples
    --------
    >>> import sympy.physics.mechanics as me
    >>> F, T = me.dynamicsymbols('F T')
    >>> from_symbols_values({'symbols': [F, T], 'values': [1.0, 2.0]})
    {(F(t), T(t)): [1.0, 2.0]}
    """
    if is_symbols_values(specifieds):
        return {tuple(specifieds["symbols"]): specifieds["values"]}
    return specifieds


def is_symbols_values(specifieds: Mapping) -> bool:
    """Whether ``specifieds`` is PyDy's older form (InputError if its 'symbols' is no list)."""
    if not (isinstance(specifieds, Mapping) and set(specifieds) == {"symbols", "values"}):
        return False
    symbols = specifieds["symbols"]
    if isinstance(symbols, (str, sm.Basic)) or not hasattr(symbols, "__iter__"):
        raise InputError("specifieds['symbols'] must be a list of the specified symbols")
    return True


class ODEFunction:
    """``rhs(x, t, r, p)`` (or ``rhs(x, t, p)``) with PyDy's argument forms.

    Made by :func:`ode_function`; the docstring of :meth:`__call__` lists the
    order of the states, inputs and constants.
    """

    def __init__(self, engine, states: tuple, constants: tuple, specifieds: tuple, time,
                 constants_arg_type=None, specifieds_arg_type=None, time_first=False,
                 contiguous_only=False, options: dict | None = None):
        self.engine = engine
        #: The keyword arguments it was made with (to make it again for changed inputs).
        self.options = dict(options or {})
        self._contiguous_only = contiguous_only
        self.states = tuple(states)
        self.constants = tuple(constants)
        self.specifieds = tuple(specifieds)
        self.constants_arg_type = constants_arg_type
        self.specifieds_arg_type = specifieds_arg_type
        self.time_first = time_first
        self._time = time
        index = {c: i for i, c in enumerate(self.constants)}
        # The engine reads only the constants of the equations, in its own order.
        self._engine_constants = [index[c] for c in engine.equations.constants]
        self._slots = {s: i for i, s in enumerate(self.specifieds)}
        # ... and the inputs in its own order (PyDy's order may differ: 'symbols')
        self._engine_inputs = [self._slots[s] for s in engine.equations.specifieds]
        self._expressions: dict = {}

        # The hot path (the function is what odeint calls): the engine's own
        # buffers, written in place, and one call into the compiled code.
        self._direct = engine.direct()
        self._lock = threading.Lock()   # the buffers are shared; C runs without the GIL
        self._names = {c: symbol_name(c) for c in self.constants}
        self._fast = self._fast_path()

    def __call__(self, *args) -> np.ndarray:
        try:
            return self._fast(args)
        except _Slow:
            return self._call(*args)

    def _fast_path(self) -> Callable:
        """``fast(args)``: the common forms, with no more work than copying them in.

        x an array or sequence of floats; p an array, or a dict keyed by the
        constants' symbols; r an array or a function ``r(x, t)``. Anything
        else, and any error, raises _Slow: the general path takes it (or says
        what is wrong).
        """
        d, acquire, release = self._direct, self._lock.acquire, self._lock.release
        x_buffer, p_buffer, r_buffer, call = d.x, d.p, d.r, d.call
        n_args, n_x, n_p, n_r = (4 if self.specifieds else 3, len(self.states),
                                 len(self.constants), len(self.specifieds))
        # (index arrays: indexing with a list converts it at every call, 1 µs)
        p_index = (None if self._engine_constants == list(range(n_p))
                   else np.array(self._engine_constants, dtype=np.intp))
        r_index = (None if self._engine_inputs == list(range(n_r))
                   else np.array(self._engine_inputs, dtype=np.intp))
        p_dict = _DictReader(self.engine.equations.constants)
        p_kind, r_kind = self.constants_arg_type, self.specifieds_arg_type
        time_first, contiguous_only = self.time_first, self._contiguous_only
        as_inputs = self._as_inputs

        def fast(args):
            if len(args) != n_args:
                raise _Slow
            x, t = (args[1], args[0]) if time_first else (args[0], args[1])
            p = args[-1]
            try:
                if len(x) != n_x or (contiguous_only and isinstance(x, np.ndarray)
                                     and not x.flags.c_contiguous):
                    raise _Slow
                if type(p) is np.ndarray:       # (checks by type first: ABCs are slow)
                    if p.shape != (n_p,):
                        raise _Slow
                    if p_index is not None:
                        p = p[p_index]
                elif p_kind == "dictionary" or (p_kind is None and isinstance(p, dict)):
                    p = p_dict(p)               # in the engine's order
                elif isinstance(p, Mapping) or len(p) != n_p:
                    raise _Slow
                elif p_index is not None:
                    p = np.asarray(p, dtype=float)[p_index]
                r = None
                if n_args == 4:
                    r = args[2]
                    if type(r) is np.ndarray:
                        if r.shape != (n_r,):
                            raise _Slow
                    elif r_kind != "array" and callable(r) and not isinstance(r, Mapping):
                        r = r(x, t)
                        if type(r) is not np.ndarray or r.shape != (n_r,):
                            r = as_inputs(r)       # called once: never again on the slow path
                    elif r_kind == "dictionary" or isinstance(r, Mapping) or len(r) != n_r:
                        raise _Slow
                    if r_index is not None:
                        r = np.asarray(r, dtype=float)[r_index]
                t = float(t)
                acquire()
                try:
                    x_buffer[...] = x
                    p_buffer[...] = p
                    if r is not None:
                        r_buffer[...] = r
                    return call(t)
                finally:
                    release()
            except _BadInputs:
                raise
            except (KeyError, TypeError, ValueError):
                raise _Slow from None
        return fast

    def _as_inputs(self, r) -> np.ndarray:
        """``r`` as the array of every input (one value for all of them, if one)."""
        try:
            values = np.asarray(r, dtype=float).reshape(-1)
        except (TypeError, ValueError) as error:
            raise _BadInputs(f"the specifieds must be numbers, not {r!r}") from error
        if values.size == 1 and len(self.specifieds) > 1:
            values = np.full(len(self.specifieds), values[0])
        if values.shape != (len(self.specifieds),):
            raise _BadInputs(f"the specifieds must have {len(self.specifieds)} values "
                             f"({', '.join(map(str, self.specifieds))}), not {values.size}")
        return values

    def _call(self, *args) -> np.ndarray:
        expected = 4 if self.specifieds else 3
        if len(args) != expected:
            names = "x, t, r, p" if self.specifieds else "x, t, p"
            if self.time_first:
                names = names.replace("x, t", "t, x")
            raise TypeError(f"rhs takes ({names}): {expected} arguments, not {len(args)}")
        x, t = (args[1], args[0]) if self.time_first else (args[0], args[1])
        if self._contiguous_only and isinstance(x, np.ndarray) and not x.flags.c_contiguous:
            # force_c_contiguous=False promised C-contiguous states, as PyDy's Cython requires
            raise ValueError("x is not C-contiguous; generate the function with "
                             "force_c_contiguous=True (the default) to take any layout")
        x = np.asarray(x, dtype=float)
        if x.shape != (len(self.states),):
            raise ValueError(f"x must have shape ({len(self.states)},), not {x.shape}")
        t = float(t)
        p = self._constant_values(args[-1])
        r = self._input_values(x, t, args[2], p) if self.specifieds else np.zeros(0)
        d = self._direct
        with self._lock:
            d.x[...] = x
            d.p[...] = p[self._engine_constants]
            d.r[...] = r[self._engine_inputs]
            return d.call(t)

    def _constant_values(self, p) -> np.ndarray:
        if self.constants_arg_type == "dictionary" or (
                self.constants_arg_type is None and isinstance(p, Mapping)):
            values = np.empty(len(self.constants))
            for i, c in enumerate(self.constants):
                value = p.get(c) if isinstance(p, Mapping) else None
                if value is None and isinstance(p, Mapping):
                    value = p.get(self._names[c])
                if value is None:
                    raise ValueError(f"the constants given to rhs have no value for {c}")
                values[i] = value
            return values
        values = np.asarray(p, dtype=float).reshape(-1)
        if values.shape != (len(self.constants),):
            raise ValueError(f"the constants array must have {len(self.constants)} values "
                             f"({', '.join(map(str, self.constants))}), not {values.size}")
        return values

    def _input_values(self, x, t, r, p) -> np.ndarray:
        kind = self.specifieds_arg_type
        if kind == "dictionary" or (kind is None and isinstance(r, Mapping)):
            return self._from_dict(x, t, r, p)
        if kind == "function" or (kind is None and callable(r)):
            r = r(x, t)
        return self._as_inputs(r)

    def _from_dict(self, x, t, r: Mapping, p) -> np.ndarray:
        values = np.zeros(len(self.specifieds))
        for key, value in from_symbols_values(r).items():
            group = key if isinstance(key, tuple) else (key,)
            slots = [self._slots[resolve_key(s, self.specifieds, "specifieds")] for s in group]
            if isinstance(value, sm.Basic) or (
                    isinstance(value, (list, tuple)) and any(isinstance(v, sm.Basic)
                                                             for v in value)):
                value = self._expression(value)(x, t, *p)
            elif callable(value):
                value = value(x, t)
            value = np.asarray(value, dtype=float).reshape(-1)
            if value.size == 1 and len(slots) > 1:
                value = np.full(len(slots), value[0])
            if value.size != len(slots):
                raise ValueError(f"the specifieds give {value.size} value(s) for "
                                 f"{', '.join(map(str, group))}")
            values[slots] = value
        return values

    def _expression(self, value) -> Callable:
        key = sm.srepr(value)
        if key not in self._expressions:
            x = sm.symbols(f"x_0:{len(self.states)}")
            t = sm.Dummy("t")
            rule = dict(zip(self.states, x))
            rule[self._time] = t
            values = value if isinstance(value, (list, tuple)) else [value]
            function = sm.lambdify((x, t, *self.constants),
                                   [sm.sympify(v).xreplace(rule) for v in values], "numpy")
            self._expressions[key] = lambda xs, ts, *ps: function(xs, ts, *ps)
        return self._expressions[key]


class _Slow(Exception):
    """The arguments are not in a form the fast path takes: the general one does."""


class _BadInputs(ValueError):
    """The specified inputs given (or returned by ``r(x, t)``) are not what r must be."""


class _DictReader:
    """``reader(mapping)``: the values of ``keys`` in order, KeyError if one is missing.

    A dict's keys are sympy symbols, whose hash is computed in Python: looking
    19 of them up costs more than the whole compiled rhs. A caller (odeint)
    passes the same dict, or dicts with the same keys in the same order, call
    after call; so where the keys are those of the last dict (compared by
    identity first: no hashing), the values are read by position.
    """

    def __init__(self, keys):
        self.keys = tuple(keys)
        # The keys of the last dict (kept alive) and how to read its values:
        # one tuple, replaced whole, so threads never mix two dicts' readers.
        self._last: tuple = ((), _by_position(()))

    def __call__(self, mapping) -> tuple:
        seen, last = tuple(mapping), self._last
        if seen != last[0]:
            position = {key: i for i, key in enumerate(seen)}
            last = (seen, _by_position([position[key] for key in self.keys]))  # or KeyError
            self._last = last
        return last[1](list(mapping.values()))


def _by_position(positions) -> Callable:
    """``f(sequence)``: a tuple of the items at ``positions``."""
    if not positions:
        return lambda values: ()
    if len(positions) == 1:
        i = positions[0]
        return lambda values: (values[i],)
    return operator.itemgetter(*positions)


#: sympy's ``Matrix.solve`` methods, which PyDy's ``'sympy:<method>'`` names.
SYMPY_METHODS = ("LU", "GJ", "GE", "CH", "QR", "LDL", "PINV", "CRAMER", "ADJ", "BLOCK")


def check_linear_solver(linear_sys_solver) -> str:
    """PyDy's ``linear_sys_solver`` checked: which one it is (ValueError if PyDy has no such).

    PyDy solves ``M u' = f`` with ``numpy.linalg.solve`` ('numpy'),
    ``scipy.linalg.solve`` ('scipy'), or, with its Cython generator, in
    closed form from sympy's ``Matrix.solve`` printed into the C ('sympy',
    'sympy:<method>', e.g. 'sympy:CRAMER', default method 'LU'). multibody
    takes each name and always solves numerically: Cholesky (symmetric
    positive definite M) or LU with partial pivoting in the compiled code,
    LAPACK through NumPy with 'lambdify'. For a regular M the results agree
    to rounding; where a symbolic solve would divide by zero (a pivot that
    is zero at some state) pivoting does not. A function ``solve(A, b)`` is
    not taken: the solve runs inside the compiled code.

    Examples
    --------
    >>> check_linear_solver('sympy:CRAMER')
    'sympy:CRAMER'
    >>> check_linear_solver('sympy')
    'sympy:LU'
    """
    if callable(linear_sys_solver):
        raise NotImplementedError(
            "linear_sys_solver as a function: multibody solves M u' = f inside the compiled "
            "code (Cholesky or LU with pivoting); pass 'numpy', 'scipy' or 'sympy:<method>'")
    if linear_sys_solver in ("numpy", "scipy"):
        return linear_sys_solver
    if isinstance(linear_sys_solver, str) and linear_sys_solver.startswith("sympy"):
        method = linear_sys_solver.partition(":")[2] or "LU"
        if linear_sys_solver[5:6] not in ("", ":") or method not in SYMPY_METHODS:
            raise ValueError(f"{linear_sys_solver} is not a valid solver: 'sympy:<method>' "
                             f"takes a method of sympy's Matrix.solve ({', '.join(SYMPY_METHODS)})")
        return f"sympy:{method}"
    raise ValueError(f"{linear_sys_solver!r} is not a valid solver: 'numpy', 'scipy', 'sympy' "
                     "or 'sympy:<method>' (e.g. 'sympy:CRAMER')")


def make_ode_function(equations, constants: tuple, specifieds: tuple, generator: str,
                      constants_arg_type=None, specifieds_arg_type=None, time_first=False,
                      tmp_dir=None, prefix: str = "multibody_codegen", linear_sys_solver="numpy",
                      force_c_contiguous=None, options: dict | None = None) -> ODEFunction:
    """:class:`ODEFunction` for ``equations``, ``r`` and ``p`` in the orders given.

    What :func:`ode_function` and
    :func:`multibody.codegen.ode_function_generators.generate_ode_function`
    share; ``constants`` must hold every constant of ``equations`` (more
    are allowed: PyDy's ``p`` may have them), ``specifieds`` every
    specified input.
    """
    if generator not in GENERATORS:
        raise NotImplementedError(
            f"{generator} is not a valid generator: multibody has {', '.join(GENERATORS)}")
    check_linear_solver(linear_sys_solver)
    for kind, value in (("constants", constants_arg_type), ("specifieds", specifieds_arg_type)):
        if value not in _ARG_TYPES[kind]:
            raise ValueError(f"{kind}_arg_type must be one of {_ARG_TYPES[kind]}, not {value!r}")
    engine = build_engine(equations, {}, GENERATORS[generator])
    library = getattr(engine, "library_path", None)     # the compiled engine's only
    if tmp_dir is not None and library is not None:
        folder = Path(tmp_dir)
        folder.mkdir(parents=True, exist_ok=True)
        source = library.parent / "model.c"
        if source.exists():
            with atomic_path(folder / f"{prefix}_model.c") as temporary:
                shutil.copyfile(source, temporary)
        with atomic_path(folder / f"{prefix}_model.so") as temporary:
            shutil.copyfile(library, temporary)
    function = ODEFunction(engine, equations.states, tuple(constants), tuple(specifieds),
                           equations.time, constants_arg_type, specifieds_arg_type, time_first,
                           contiguous_only=(force_c_contiguous is False
                                            and GENERATORS[generator] == "c"), options=options)
    function.__doc__ = _docstring(function)
    return function


def _docstring(function: ODEFunction) -> str:
    args = "t, x" if function.time_first else "x, t"
    signature = f"rhs({args}, r, p)" if function.specifieds else f"rhs({args}, p)"
    lines = [f"{signature}: the time derivative of the states.", "",
             "x : the states, in this order: " + ", ".join(map(str, function.states))]
    if function.specifieds:
        lines.append("r : the specified inputs (array, r(x, t) or dict), in this order: "
                     + ", ".join(map(str, function.specifieds)))
    lines.append("p : the constants (array or dict), in this order: "
                 + ", ".join(map(str, function.constants)))
    return "\n".join(lines)
