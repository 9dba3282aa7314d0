"""The compiled engine: generated C for the equations, integrators in C, via ctypes.

:class:`CEngine` generates C for the right-hand side (``c_printer``),
compiles it together with the static ``solve.c`` (the linear solve) and the
integrators (``integrators/loop.c``, ``dopri.c``: RK45 and DOP853,
``radau.c``: Radau IIA, ``driver.c``: ``mb_integrate``) into a shared library
(``compile``), keeps it in the on-disk cache (``cache``) and calls it in ABI
mode through :mod:`ctypes` (no C extension to build; and unlike cffi's ABI
mode it needs no C parser at import, which was most of a warm start's time).

The cache key is cheap to compute (a DAG hash of the equations, the input
expressions, the generator version and the source text of the Python that
generates the C, the static C sources and the compiler), so a warm start never runs CSE or the C printer. The analytic
Jacobian, needed only by the stiff methods, is a second library (the same
code plus the Jacobian) generated and compiled the first time one of those
methods is used; a compile that takes over a second says so on stderr.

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
import signal
import sys
import threading
import time
import warnings
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np
import sympy as sm

from ..equations import EquationsOfMotion
from ..errors import IntegrationError
from ..inputs import InputPlan
from ..integrators import integrate_scipy
from ..integrators.notices import StiffnessWarning
from ..integrators.progress import CALL_INTERVAL, Progress
from ..integrators.tableaux import dop853_tables, radau5_tables
from . import cache
from .c_printer import GENERATOR_VERSION, jacobian_source, model_source, prepare
from .compile import Compiler, find_compiler
from .engine import Engine, input_filler
from .fingerprint import expression_digest

__all__ = ["CEngine", "CompilerNotFoundError", "RunControl"]

# The C signatures (pointers passed as addresses: the fastest way through ctypes):
#   void mb_dims(int *dims);
#   int mb_nk(void);                                  /* how many constants k */
#   void mb_constants_of(const double *p, double *k);
#   int mb_rhs_k(double t, const double *x, const double *p, const double *k,
#                const double *r, double *xdot);
#   int mb_jac_k(...same as mb_rhs_k..., double *jac);  /* Jacobian library only */
#   int mb_integrate(mb_run *run);                      /* see integrators/loop.c */
_P = ctypes.c_void_p
_INPUT_FN = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_double, ctypes.c_void_p, ctypes.c_void_p)
_PROGRESS_FN = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_double, ctypes.c_long)
_LONG_MAX = 2 ** (8 * ctypes.sizeof(ctypes.c_long) - 1) - 1


class RunControl(ctypes.Structure):
    """``mb_control`` of ``integrators/loop.c``: a run's stop flag and progress.

    Setting ``stop = 1`` from any thread ends a run within a step (it then
    raises :class:`~multibody.errors.IntegrationError`, or KeyboardInterrupt
    if the stop came from Ctrl-C); ``t`` and ``steps`` show how far it is.
    Runs started from worker threads (with the GIL released) can share one
    or have one each.
    """

    _fields_ = [("stop", ctypes.c_int), ("reserved", ctypes.c_int),
                ("interval", ctypes.c_double), ("progress", _PROGRESS_FN),
                ("t", ctypes.c_double), ("steps", ctypes.c_long)]


class _Run(ctypes.Structure):
    """``mb_run`` of ``integrators/loop.c``, field for field."""

    _fields_ = [("method", ctypes.c_int), ("n_times", ctypes.c_int),
                ("times", _P), ("x0", _P), ("p", _P), ("r", _P), ("inputs", _INPUT_FN),
                ("rtol", ctypes.c_double), ("atol", ctypes.c_double),
                ("max_step", ctypes.c_double), ("h0", ctypes.c_double),
                ("max_steps", ctypes.c_long), ("stiffness", ctypes.c_int),
                ("analytic_jacobian", ctypes.c_int), ("control", ctypes.POINTER(RunControl)),
                ("out", _P), ("x_end", _P),
                ("t_end", ctypes.c_double), ("h", ctypes.c_double), ("h_max", ctypes.c_double),
                ("stiff_t", ctypes.c_double), ("stiff_hrho", ctypes.c_double),
                ("steps", ctypes.c_long), ("rejected", ctypes.c_long), ("nfev", ctypes.c_long),
                ("njev", ctypes.c_long), ("nlu", ctypes.c_long), ("stiff", ctypes.c_int),
                ("n_out", ctypes.c_int)]


_C_METHODS = {"RK45": 0, "DOP853": 1, "Radau": 2}
_STIFF = ("LSODA", "BDF", "scipy-Radau")
_OK, _STOPPED, _STIFF_STATUS = 0, 7, 8
_FAILURES = {
    1: "the step size became too small (step size underflow)",
    2: "more than {max_steps} steps were needed",
    3: "the state derivative is not finite (or the mass matrix is singular)",
    5: "out of memory",
    6: "unknown method",
    7: "the run was stopped",
    9: "this library has no analytic Jacobian",
}
#: A compile that takes longer than this (seconds) is announced on stderr.
ANNOUNCE_AFTER = 1.0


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
        lib.mb_integrate.argtypes = [ctypes.POINTER(_Run)]
        lib.mb_integrate.restype = ctypes.c_int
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


#: The compiled integrators, in the order they are concatenated (see loop.c).
INTEGRATOR_FILES = ("loop.c", "dopri.c", "radau.c", "driver.c")


@lru_cache(maxsize=1)
def _static_sources() -> tuple[str, str]:
    """``solve.c``, and the integrators with their coefficient tables, as one text."""
    package = resources.files("multibody")
    integrators = [dop853_tables(), radau5_tables()]
    integrators += [(package / "integrators" / name).read_text() for name in INTEGRATOR_FILES]
    return (package / "codegen" / "solve.c").read_text(), "\n".join(integrators)


def _announced(build, what: str):
    """``build``, saying on stderr what is compiling if it takes over ANNOUNCE_AFTER seconds."""
    def announced_build(folder):
        start = time.perf_counter()
        said = threading.Event()

        def announce():
            said.set()
            print(f"multibody: compiling {what} (once: it is cached) ...", file=sys.stderr,
                  flush=True)
        timer = threading.Timer(ANNOUNCE_AFTER, announce)
        timer.daemon = True
        timer.start()
        try:
            build(folder)
        finally:
            timer.cancel()
            if said.is_set():
                print(f"multibody: compiled {what} in {time.perf_counter() - start:.1f} s",
                      file=sys.stderr, flush=True)
    return announced_build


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
            raise CompilerNotFoundError(
                "no working C compiler (tried $MULTIBODY_CC, $CC, cc), or "
                "MULTIBODY_DISABLE_C is set")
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
                     *_static_sources(), expression_digest(eom.expressions()),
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
        solve, integrators = _static_sources()
        self._write_and_build(folder, [
            model_source(self.equations, self._plain(), self._prepare()), solve, integrators])

    def _build_jac(self, folder: Path) -> None:
        # The same library plus the Jacobian: Radau's loop calls it from C.
        solve, integrators = _static_sources()
        flat, prepared = self._plain(), self._prepare()
        self._write_and_build(folder, [model_source(self.equations, flat, prepared),
                                       jacobian_source(self.equations, flat, prepared),
                                       "#define MB_WITH_JACOBIAN 1", solve, integrators])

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
            what = f"the Jacobian of the {self._n_x}-state model for the stiff solver"
            _, self._jac_lib = _load_cached(key, _announced(self._build_jac, what))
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

    def integrate(self, times, x0, p, inputs, options, control: RunControl | None = None):
        """See :meth:`Engine.integrate`; ``control`` (a :class:`RunControl`) lets
        another thread stop the run or watch it (compiled methods only)."""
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
                return self._integrate_c(times, x0, p, r, fill, options, control)
            return self._integrate_scipy(times, x0, p, r, fill, options)
        except IntegrationError as error:
            note = self._input_note(inputs, r) if inputs.callbacks else ""
            if not note:
                raise
            message = str(error).split(": ", 1)[-1]
            raise IntegrationError(message + note, error.time) from None

    def _integrate_c(self, times, x0, p, r, fill, options, control: RunControl | None = None):
        """The compiled loops; 'auto' goes on with Radau where the stiffness test fires."""
        n_x = self._n_x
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
        out = np.empty((len(times), n_x))
        method = options.method
        # Explicit methods always run Hairer's stiffness test: 'auto' stops there
        # and goes on with Radau, an explicit choice gets one warning.
        stiffness = (1 if options.auto else 2) if method != "Radau" else 0
        with _Interruptible(control, Progress(times[0], times[-1], options.progress,
                                              method)) as guard:
            run, status = self._run_c(method, times, x0, p, r, callback, options, stiffness,
                                      out, guard.control)
            stats = self._stats(run, method)
            if status == _STIFF_STATUS:
                # Stiff from t_end on: Radau from the state there, on the outputs left.
                done, t_switch = run.n_out, run.t_end
                rest = np.concatenate(([t_switch], times[done:]))
                x_switch = np.frombuffer((ctypes.c_double * n_x).from_address(run.x_end),
                                         dtype=float).copy()
                rest_out = np.empty((len(rest), n_x))
                explicit = stats
                run, status = self._run_c("Radau", rest, x_switch, p, r, callback, options, 0,
                                          rest_out, guard.control, h0=run.h,
                                          steps_done=run.steps)
                out[done:] = rest_out[1:]
                stats = self._stats(run, "Radau")
                for key in ("steps", "rejected", "evaluations"):
                    stats[key] += explicit[key]
                stats["largest_step"] = max(stats["largest_step"], explicit["largest_step"])
                stats["method"] = f"{method}, then Radau"
                stats["stiff_at"] = explicit["stiff_at"]
                stats["stiff_h_rho"] = explicit["stiff_h_rho"]
            self.last_stats = stats
        if guard.interrupted:  # even if the run ended before it saw the flag
            guard.deliver()  # KeyboardInterrupt (or the user's own SIGINT handler)
        if status == _OK:
            if stiffness == 2 and stats.get("stiff_at") is not None:
                warnings.warn(
                    f"multibody: the problem looks stiff from t = {stats['stiff_at']:.6g} "
                    f"({method}'s steps are limited by stability: h times the largest "
                    f"eigenvalue reached {stats['stiff_h_rho']:.3g}; {stats['steps']} steps, "
                    f"{stats['evaluations']} evaluations). integrate(method='Radau') (or the "
                    "default 'auto', which switches by itself) is made for such problems.",
                    StiffnessWarning, stacklevel=4)
            return out
        if status == 4 and raised:
            raise raised[0]
        message = _FAILURES.get(status, f"error code {status}").format(
            max_steps=options.step_limit)
        if status in (1, 2):
            message += f" (the step size was {run.h:.3g}"
            message += ("; pass max_steps= to allow more, or None)" if status == 2 else ")")
        raise IntegrationError(message, float(run.t_end))

    def _run_c(self, method, times, x0, p, r, callback, options, stiffness, out, control,
               h0=0.0, steps_done=0):
        """One call of ``mb_integrate``; returns the filled ``_Run`` and the status."""
        analytic = method == "Radau" and not callback  # callbacks: differences (they see them)
        lib = self._jacobian_library() if analytic else self._lib
        x_end = np.empty(self._n_x)
        max_step = options.max_step if np.isfinite(options.max_step) else 1e300
        run = _Run(method=_C_METHODS[method], n_times=len(times), times=_ptr(times),
                   x0=_ptr(x0), p=_ptr(p), r=_ptr(r), inputs=callback,
                   rtol=float(options.rtol), atol=float(options.atol),
                   max_step=float(max_step), h0=float(h0),
                   max_steps=min(max(options.step_limit - steps_done, 0), _LONG_MAX),
                   stiffness=stiffness,
                   analytic_jacobian=int(analytic), control=ctypes.pointer(control),
                   out=_ptr(out), x_end=_ptr(x_end))
        run._keep = (times, x0, x_end)  # alive while C may read them
        status = lib.mb_integrate(ctypes.byref(run))
        return run, status

    @staticmethod
    def _stats(run, method) -> dict:
        return {"method": method, "steps": int(run.steps), "rejected": int(run.rejected),
                "evaluations": int(run.nfev), "jacobians": int(run.njev),
                "factorizations": int(run.nlu), "largest_step": float(run.h_max),
                "stiff_at": float(run.stiff_t) if run.stiff else None,
                "stiff_h_rho": float(run.stiff_hrho) if run.stiff else None}

    def _integrate_scipy(self, times, x0, p, r, fill, options):
        self.last_stats = {"method": f"{options.method} (SciPy)"}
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
        return integrate_scipy(rhs, times, x0, options, jacobian=jacobian)


class _Interruptible:
    """A run's :class:`RunControl`, with Ctrl-C and progress wired to it.

    The loop calls back every ``CALL_INTERVAL`` seconds (for the progress
    bar); on the main thread a SIGINT handler is installed for the run that
    sets the stop flag, so Ctrl-C (which Python only acts on when the main
    thread runs Python code, as in that callback) stops the loop within a
    step of the next call back. Afterwards the previous handler is back, and
    KeyboardInterrupt is raised (or the previous handler called, if it was
    another Python function).
    """

    def __init__(self, control: RunControl | None, progress: Progress):
        self.control = control if control is not None else RunControl()
        self.progress = progress
        self.interrupted = False
        self._previous = None

    def _on_progress(self, t, steps):
        try:
            self.progress.update(t)
        except BaseException:  # noqa: BLE001 - a failing bar must not kill the run
            pass
        return 0

    def _on_sigint(self, signum, frame):
        self.interrupted = True
        self.control.stop = 1

    def __enter__(self):
        self._callback = _PROGRESS_FN(self._on_progress)
        self.control.progress = self._callback
        self.control.interval = CALL_INTERVAL
        if threading.current_thread() is threading.main_thread():
            previous = signal.getsignal(signal.SIGINT)
            if callable(previous):  # not SIG_IGN / SIG_DFL / None: leave those alone
                self._previous = previous
                signal.signal(signal.SIGINT, self._on_sigint)
        return self

    def __exit__(self, kind, value, traceback):
        self.progress.close()
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
        return False

    def deliver(self):
        """After the run: hand the Ctrl-C to the handler it was meant for."""
        handler = self._previous or signal.default_int_handler
        handler(signal.SIGINT, None)  # Python's default raises KeyboardInterrupt
