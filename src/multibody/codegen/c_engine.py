"""The compiled engine: generated C for the equations, integrators in C, via ctypes.

:class:`CEngine` generates C for the right-hand side (``c_printer``),
compiles it together with the static ``solve.c`` (the linear solve) and
``integrators/dopri.c`` (RK45 and DOP853 loops) into a shared library
(``compile``), keeps it in the on-disk cache (``cache``) and calls it in ABI
mode through :mod:`ctypes` (no C extension to build; and unlike cffi's ABI
mode it needs no C parser at import, which was most of a warm start's time).

The cache key is cheap to compute (a DAG hash of the equations, the input
expressions, the generator version and the source text of the Python that
generates the C, the static C sources and the compiler), so a warm start never runs CSE or the C printer. The analytic
Jacobian, needed only by the stiff methods, is a second library generated
and compiled the first time one of those methods is used.

Examples
--------
>>> import numpy as np
>>> from multibody.models import mass_spring_damper
>>> sys = mass_spring_damper()
>>> engine = CEngine(sys.equations, {})
>>> engine.rhs(0.0, np.array([1.0, 0.0]), np.array([0.0, 1.0, 1.0]), np.zeros(1))
array([ 0., -1.])
"""

from __future__ import annotations

import ctypes
import hashlib
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np
import sympy as sm

from ..equations import EquationsOfMotion
from ..errors import IntegrationError
from ..inputs import InputPlan
from ..integrators import integrate_scipy
from ..integrators.tableaux import dop853_tables
from . import cache
from .c_printer import GENERATOR_VERSION, jacobian_source, model_source, prepare
from .compile import Compiler, compiler_search, find_compiler
from .engine import Engine, input_filler
from .fingerprint import expression_digest

__all__ = ["CEngine", "CompilerNotFoundError", "MAX_STEPS"]

#: A run taking more steps than this fails with IntegrationError.
MAX_STEPS = 50_000_000

# The C signatures (pointers passed as addresses: the fastest way through ctypes):
#   void mb_dims(int *dims);
#   int mb_nk(void);                                  /* how many constants k */
#   void mb_constants_of(const double *p, double *k);
#   int mb_rhs_k(double t, const double *x, const double *p, const double *k,
#                const double *r, double *xdot);
#   int mb_jac_k(...same as mb_rhs_k..., double *jac);  /* Jacobian library only */
#   int mb_integrate(int method, int n_times, const double *times, const double *x0,
#                    const double *p, double *r, int (*inputs)(double, const double *, double *),
#                    double rtol, double atol, double max_step, long max_steps,
#                    double *out, double *t_stop, long *stats);
#   (t_stop[2]: the last time reached and the largest accepted step)
_P = ctypes.c_void_p
_INPUT_FN = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_double, ctypes.c_void_p, ctypes.c_void_p)
_LONG = np.dtype(f"i{ctypes.sizeof(ctypes.c_long)}")
_C_METHODS = {"RK45": 0, "DOP853": 1}
_EVENT_STOP = 7  # MB_EVENT_STOP: a terminal event ended the run (not an error)
_STIFF = ("LSODA", "BDF", "Radau")
_FAILURES = {
    1: "the step size became too small (step size underflow)",
    2: "more than {max_steps} steps were needed",
    3: "the state derivative is not finite (or the mass matrix is singular)",
    5: "out of memory",
    6: "unknown method",
}


class CompilerNotFoundError(RuntimeError):
    """There is no working C compiler (or C was disabled with MULTIBODY_DISABLE_C)."""


def _load(path: Path) -> ctypes.CDLL:
    lib = ctypes.CDLL(str(path))
    lib.mb_dims.argtypes, lib.mb_dims.restype = [_P], None
    lib.mb_nk.argtypes, lib.mb_nk.restype = [], ctypes.c_int
    lib.mb_constants_of.argtypes, lib.mb_constants_of.restype = [_P, _P], None
    lib.mb_rhs_k.argtypes = [ctypes.c_double, _P, _P, _P, _P, _P]
    lib.mb_rhs_k.restype = ctypes.c_int
    if hasattr(lib, "mb_jac_k"):
        lib.mb_jac_k.argtypes = [ctypes.c_double, _P, _P, _P, _P, _P]
        lib.mb_jac_k.restype = ctypes.c_int
    if hasattr(lib, "mb_integrate"):
        lib.mb_integrate.argtypes = [ctypes.c_int, ctypes.c_int, _P, _P, _P, _P, _INPUT_FN,
                                     ctypes.c_double, ctypes.c_double, ctypes.c_double,
                                     ctypes.c_long, _P, _P, _P]
        lib.mb_integrate.restype = ctypes.c_int
    if hasattr(lib, "mb_integrate_events"):
        lib.mb_integrate_events.argtypes = lib.mb_integrate.argtypes + [_P]
        lib.mb_integrate_events.restype = ctypes.c_int
    return lib


def _load_cached(key: str, build) -> tuple[Path, ctypes.CDLL]:
    """The cached library of ``key`` (built by ``build`` if needed), loaded.

    Retried once if loading fails: a checked entry can still be replaced by
    another process (a corrupt one being rebuilt) between the check and the
    load; the second look finds the new entry.
    """
    path = cache.load_or_build(key, build)
    try:
        return path, _load(path)
    except OSError:
        path = cache.load_or_build(key, build)
        return path, _load(path)


#: The Python that generates and builds the C: part of the cache key, so an
#: edit to it (forgotten GENERATOR_VERSION bump) never reuses an old library.
GENERATOR_FILES = ("c_printer.py", "hoist.py", "c_engine.py", "compile.py")


@lru_cache(maxsize=1)
def _generator_digest() -> str:
    """Digest of the source text of :data:`GENERATOR_FILES` (read once per process)."""
    folder = resources.files("multibody") / "codegen"
    h = hashlib.blake2b(digest_size=32)
    for name in GENERATOR_FILES:
        h.update(name.encode() + b"\0" + (folder / name).read_bytes() + b"\0")
    return h.hexdigest()


@lru_cache(maxsize=1)
def _static_sources() -> tuple[str, str]:
    package = resources.files("multibody")
    return ((package / "codegen" / "solve.c").read_text(),
            (package / "integrators" / "dopri.c").read_text())


def _ptr(array: np.ndarray) -> int:
    """Address of a C-contiguous array's data (the caller keeps the array alive)."""
    return array.__array_interface__["data"][0]


class CEngine(Engine):
    """Equations compiled to C, integrated by C loops (RK45, DOP853) or SciPy.

    Parameters
    ----------
    equations : EquationsOfMotion
    expressions : dict
        ``{slot: sympy.Expr}`` input expressions compiled in.
    compiler : Compiler, optional
        Default :func:`~multibody.codegen.compile.find_compiler`.

    Raises
    ------
    CompilerNotFoundError
        If there is no compiler.
    CompilerError
        If the compiler rejects the code (its stderr is in the message).
    """

    def __init__(self, equations: EquationsOfMotion, expressions: dict[int, sm.Expr],
                 compiler: Compiler | None = None):
        super().__init__(equations, expressions)
        compiler = compiler if compiler is not None else find_compiler()
        if compiler is None:
            raise CompilerNotFoundError(f"no working C compiler: {compiler_search()}")
        self.compiler = compiler
        self._n_q = len(equations.coordinates)
        self._n_x = len(equations.states)
        self._flat: list | None = None
        self._prepared = None
        self._key = self._fingerprint()
        self.library_path, self._lib = _load_cached(self._key, self._build_rhs)
        self._check_dims(self._lib)
        self._jac_lib = None
        self._k_cache: dict[int, tuple[bytes, np.ndarray, int]] = {}
        self._call_buffers = None
        self._call_addresses = ()

    # -- building -------------------------------------------------------------------

    def _fingerprint(self) -> str:
        """Cache key from things cheap to compute: no CSE, no printing."""
        eom = self.equations
        h = hashlib.blake2b(digest_size=32)
        for part in (GENERATOR_VERSION, _generator_digest(), sm.__version__,
                     self.compiler.identity(),
                     *_static_sources(),
                     dop853_tables(), expression_digest(eom.expressions()),
                     # the order of states, constants and inputs fixes x, p and r
                     "|".join(sm.srepr(s) for s in eom.states),
                     "|".join(sm.srepr(s) for s in eom.constants),
                     "|".join(sm.srepr(s) for s in eom.specifieds),
                     sm.srepr(eom.time), repr(eom.mass_matrix.shape)):
            h.update(part.encode())
            h.update(b"\0")
        for slot in sorted(self.expressions):
            h.update(f"{slot}:".encode() + expression_digest([self.expressions[slot]]).encode())
        return h.hexdigest()

    def _plain(self) -> list:
        if self._flat is None:
            self._flat = self.plain_expressions()
        return self._flat

    def _prepare(self):
        if self._prepared is None:
            self._prepared = prepare(self.equations, self._plain())
        return self._prepared

    def _write_and_build(self, folder: Path, parts: list[str]) -> None:
        source = folder / "model.c"
        source.write_text("\n".join(parts))
        self.compiler.build(source, folder / cache.LIBRARY)

    def _build_rhs(self, folder: Path) -> None:
        solve, dopri = _static_sources()
        self._write_and_build(folder, [
            model_source(self.equations, self._plain(), self._prepare()), solve,
            dop853_tables(), dopri])

    def _build_jac(self, folder: Path) -> None:
        solve, _ = _static_sources()
        flat, prepared = self._plain(), self._prepare()
        self._write_and_build(folder, [model_source(self.equations, flat, prepared),
                                       jacobian_source(self.equations, flat, prepared),
                                       "#define MB_WITH_JACOBIAN 1", solve])

    def _check_dims(self, lib) -> None:
        # Both libraries compute the same constants k (same generated mb_constants).
        dims = np.zeros(6, dtype=np.intc)
        lib.mb_dims(_ptr(dims))
        eom = self.equations
        want = [self._n_x, self._n_q, len(eom.speeds), eom.mass_matrix.shape[0],
                len(eom.constants), len(eom.specifieds)]
        if list(dims) != want:
            raise RuntimeError(f"{self.library_path} has sizes {list(dims)}, expected {want}")

    def _jacobian_library(self):
        if self._jac_lib is None:
            key = hashlib.blake2b((self._key + ":jacobian").encode(), digest_size=32).hexdigest()
            _, self._jac_lib = _load_cached(key, self._build_jac)
        return self._jac_lib

    # -- evaluating -----------------------------------------------------------------

    def _constants(self, p: np.ndarray, lib=None) -> tuple[np.ndarray, int]:
        """``lib``'s hoisted constant subexpressions for ``p``, and their address.

        Kept for the last ``p``; each library gets its own, computed by its own
        ``mb_constants``.
        """
        lib = self._lib if lib is None else lib
        cached = self._k_cache.get(id(lib))
        key = p.tobytes()  # cheaper than np.array_equal for these short vectors
        if cached is not None and cached[0] == key:
            return cached[1], cached[2]
        k = np.empty(max(lib.mb_nk(), 1))
        # Bound to a name: the address of a temporary would dangle once the
        # temporary is collected, before C reads it.
        p_contiguous = np.ascontiguousarray(p, dtype=float)
        lib.mb_constants_of(_ptr(p_contiguous), _ptr(k))
        self._k_cache[id(lib)] = (key, k, _ptr(k))
        return k, _ptr(k)

    def _check_sizes(self, x, p, r) -> None:
        """ValueError unless ``x``, ``p``, ``r`` have the sizes C will read.

        C trusts the sizes it was generated for: a short vector would be read
        past its end (and NumPy would broadcast a length-1 one silently).
        """
        eom = self.equations
        for name, value, size in (("x", x, self._n_x), ("p", p, len(eom.constants)),
                                  ("r", r, len(eom.specifieds))):
            if np.shape(value) != (size,):
                raise ValueError(f"{name} must have shape ({size},), not {np.shape(value)}")

    def _buffers(self, x, p, r):
        """Copy the arguments into arrays whose addresses are known.

        Looking up a NumPy array's address costs about a microsecond, more than
        the copy of these short vectors, so calls from Python go through a
        fixed set of buffers (one engine is not meant for concurrent threads).
        """
        self._check_sizes(x, p, r)
        b = self._call_buffers
        if b is None:
            eom = self.equations
            b = (np.empty(self._n_x), np.empty(len(eom.constants)), np.empty(len(eom.specifieds)),
                 np.empty(self._n_x), np.empty((self._n_x, self._n_x)))
            self._call_buffers = b
            self._call_addresses = tuple(_ptr(a) for a in b)
        b[0][:] = x
        b[1][:] = p
        b[2][:] = r
        return b, self._call_addresses

    def rhs(self, t, x, p, r):
        (_, pb, _, out, _), (xa, pa, ra, oa, _) = self._buffers(x, p, r)
        _, ka = self._constants(pb)
        if self._lib.mb_rhs_k(float(t), xa, pa, ka, ra, oa) != 0:
            out[self._n_q:] = np.nan  # singular M: reported as a non-finite derivative
        return out.copy()

    def jacobian(self, t: float, x: np.ndarray, p: np.ndarray, r: np.ndarray) -> np.ndarray:
        """``d(dx/dt)/dx`` at ``(t, x)``, shape ``(n_x, n_x)``; compiled on first use.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper(c=0.5, k=4.0)       # constants c, k, m
        >>> engine = CEngine(sys.equations, {})
        >>> engine.jacobian(0.0, np.array([1.0, 0.0]), np.array([0.5, 4.0, 1.0]),
        ...                 np.zeros(1))
        array([[ 0. ,  1. ],
               [-4. , -0.5]])
        """
        lib = self._jacobian_library()
        (_, pb, _, _, out), (xa, pa, ra, _, ja) = self._buffers(x, p, r)
        _, ka = self._constants(pb, lib)
        if lib.mb_jac_k(float(t), xa, pa, ka, ra, ja) != 0:
            out[:] = np.nan
        return out.copy()

    # -- integrating ----------------------------------------------------------------

    @staticmethod
    def _input_note(inputs: InputPlan, r: np.ndarray) -> str:
        """After a failure: which callback's last values were not finite, if any."""
        for callback in inputs.callbacks:
            values = r[list(callback.slots)]
            if not np.all(np.isfinite(values)):
                return (f"; the specified input function for {', '.join(callback.names)} "
                        f"returned {values.tolist()}")
        return ""

    def integrate(self, times, x0, p, inputs, options, events=None):
        times = np.ascontiguousarray(times, dtype=float)
        x0 = np.ascontiguousarray(x0, dtype=float)
        p = np.ascontiguousarray(p, dtype=float)
        r = np.array(inputs.constant, dtype=float)  # our copy: callbacks write into it
        self._check_sizes(x0, p, r)
        if times.ndim != 1 or len(times) == 0:
            raise ValueError(f"times must be a non-empty 1-d array, not shape {times.shape}")
        # No finite check in fill: the C loop reports the non-finite
        # derivative, and _input_note names the input.
        fill = input_filler(inputs, r, check_finite=False) if inputs.callbacks else None
        try:
            if options.method in _C_METHODS:
                return self._integrate_c(times, x0, p, r, fill, options, events)
            return self._integrate_scipy(times, x0, p, r, fill, options, events)
        except IntegrationError as error:
            note = self._input_note(inputs, r) if inputs.callbacks else ""
            if not note:
                raise
            raise IntegrationError(error.message + note, error.time, error.times,
                                   error.states) from None

    def _integrate_c(self, times, x0, p, r, fill, options, events=None):
        n_x = self._n_x
        out = np.empty((len(times), n_x))
        t_stop = np.zeros(2)  # last time reached, largest accepted step
        stats = np.zeros(3, dtype=_LONG)
        raised: list[BaseException] = []
        callback = _INPUT_FN()  # NULL: no Python in the loop
        if fill is not None:
            state_type = ctypes.c_double * n_x

            def c_inputs(t, x_address, _r_address):
                # r is the array handed to C, so writing it is enough. Every
                # exception is caught here (ctypes would print and drop it)
                # and re-raised once C has returned.
                try:
                    x = np.frombuffer(state_type.from_address(x_address), dtype=float).copy()
                    fill(t, x)
                    return 0
                except BaseException as error:  # noqa: BLE001 - re-raised below
                    raised.append(error)
                    return 1
            callback = _INPUT_FN(c_inputs)
        max_step = options.max_step if np.isfinite(options.max_step) else 1e300
        arguments = (_C_METHODS[options.method], len(times), _ptr(times), _ptr(x0), _ptr(p),
                     _ptr(r), callback, float(options.rtol), float(options.atol),
                     float(max_step), MAX_STEPS, _ptr(out), _ptr(t_stop), _ptr(stats))
        if events is not None and events.n:
            # Zero crossings located in the loop (dopri.c); the events' own
            # callbacks report failures through the same list.
            status = self._lib.mb_integrate_events(*arguments, events.c_struct(p, r, raised))
        else:
            status = self._lib.mb_integrate(*arguments)
        self.last_stats = {"steps": int(stats[0]), "rejected": int(stats[1]),
                           "evaluations": int(stats[2]), "largest_step": float(t_stop[1])}
        if status == 0:
            return out
        # Every output time the last accepted step passed was written.
        done = int(np.searchsorted(times, t_stop[0], side="right"))
        if status == _EVENT_STOP:
            return out[:done].copy()  # a terminal event: the outputs up to it
        partial = (times[:done].copy(), out[:done].copy())
        if status == 4 and raised:
            if isinstance(raised[0], IntegrationError):
                raise raised[0].with_partial(*partial)
            raise raised[0]
        message = _FAILURES.get(status, f"error code {status}").format(max_steps=MAX_STEPS)
        raise IntegrationError(message, float(t_stop[0]), *partial)

    def _integrate_scipy(self, times, x0, p, r, fill, options, events=None):
        lib = self._lib
        n_x, n_q = self._n_x, self._n_q
        k_alive, k_ptr = self._constants(p)  # k_alive: kept referenced during the run
        p_ptr, r_ptr = _ptr(p), _ptr(r)

        # Fixed buffers: an address lookup costs more than copying x.
        x_buffer, out, jac_out = np.empty(n_x), np.empty(n_x), np.empty((n_x, n_x))
        x_ptr, out_ptr, jac_ptr = _ptr(x_buffer), _ptr(out), _ptr(jac_out)

        def rhs(t, x):
            x_buffer[:] = x
            if fill is not None:
                fill(t, x_buffer.copy())
            if lib.mb_rhs_k(t, x_ptr, p_ptr, k_ptr, r_ptr, out_ptr) != 0:
                out[n_q:] = np.nan
            return out.copy()

        jacobian = None
        # The compiled Jacobian holds the inputs fixed; a callback may depend on
        # the state (feedback), and then that Jacobian is wrong (Newton stalls,
        # steps collapse: 100 times the work for F = -c u). With callbacks, SciPy
        # takes finite differences of rhs, which see the callbacks.
        if options.method in _STIFF and fill is None:
            jac_lib = self._jacobian_library()
            jac_k_alive, jac_k_ptr = self._constants(p, jac_lib)

            def jacobian(t, x):
                x_buffer[:] = x
                if jac_lib.mb_jac_k(t, x_ptr, p_ptr, jac_k_ptr, r_ptr, jac_ptr) != 0:
                    jac_out[:] = np.nan
                return jac_out.copy()
        if events is not None:
            events.bind(p, r, fill)
        return integrate_scipy(rhs, times, x0, options, jacobian=jacobian,
                               events=events if events is not None and events.n else None)
