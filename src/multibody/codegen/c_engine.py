"""The compiled engine: generated C for the equations, integrators in C, via ctypes.

:class:`CEngine` generates C for the right-hand side (``c_printer``),
compiles it together with the static ``solve.c`` (the linear solve) and the
integrators (``integrators/loop.c``, ``dopri.c``: RK45 and DOP853,
``radau.c``: Radau IIA, ``driver.c``: ``mb_integrate``) into a shared library
(``compile``), keeps it in the on-disk cache (``cache``) and calls it in ABI
mode through :mod:`ctypes` (no C extension to build; and unlike cffi's ABI
mode it needs no C parser at import, which was most of a warm start's time).

The cache key is cheap to compute (a DAG hash of the equations and the input
expressions, the source of the whole package, which generates the C and holds
its static parts, and the compiler: :func:`~multibody.codegen.fingerprint.cache_key`),
so a warm start never runs CSE or the C printer. The key is compiled into the
library and checked after loading. The analytic
Jacobian, needed only by the stiff methods, is a second library (the same
code plus the Jacobian) generated and compiled the first time one of those
methods is used; a compile that takes over a second says so on stderr.

On a cache miss the first library comes from the quick compiler and the
optimized one follows from a background process (:mod:`.staged`); the
engine switches to it when it is ready (:meth:`CEngine.wait_optimized`).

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
from ..integrators.notices import StiffnessWarning, stiff_hint
from ..integrators.stats import IntegrationStats
from ..integrators.progress import CALL_INTERVAL, Progress
from ..integrators.tableaux import dop853_tables, radau5_tables
from . import cache
from .c_printer import jacobian_source, model_source, model_sources, prepare
from .compile import Compiler, compiler_search, find_compiler, parallel_parts
from .program_c import LOCALS_LIMIT, statement_count
from .staged import StagedLibrary
from .engine import Direct, Engine, input_filler
from .fingerprint import cache_key, expression_digest, package_digest, symbol_parts

__all__ = ["CEngine", "CompilerNotFoundError", "C_METHODS", "RunControl", "ModelBinary",
           "run_batch", "failure_message"]

# The C signatures (pointers passed as addresses: the fastest way through ctypes):
#   void mb_dims(int *dims);
#   int mb_nk(void);                                  /* how many constants k */
#   void mb_constants_of(const double *p, double *k);
#   int mb_rhs_k(double t, const double *x, const double *p, const double *k,
#                const double *r, double *xdot);
#   int mb_rhs_call(double t, mb_call *c);   /* mb_rhs_k over fixed buffers, k kept */
#   int mb_jac_k(...same as mb_rhs_k..., double *jac);  /* Jacobian library only */
#   int mb_integrate(mb_run *run);                      /* see integrators/loop.c */
#   int mb_integrate_batch(const mb_run *run, int n_runs, const double *x0s,
#                          const double *ps, int final_only, double *out,
#                          int *status, double *t_end, double *h, long *counts,
#                          int *n_out, double *x_ends);
#                                                       /* see integrators/batch.c */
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


class _Call(ctypes.Structure):
    """``mb_call`` in ``solve.c``: the buffers of :meth:`CEngine.direct`."""

    _fields_ = [("x", _P), ("p", _P), ("r", _P), ("p_seen", _P), ("k", _P), ("xdot", _P),
                ("fresh", ctypes.c_int)]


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
                ("n_out", ctypes.c_int), ("events", _P)]


_C_METHODS = {"RK45": 0, "DOP853": 1, "Radau": 2}
#: The methods whose whole loop runs in C.
C_METHODS = tuple(_C_METHODS)
#: Those a batch of runs (a sweep) can use: the explicit loops need no Jacobian library.
BATCH_METHODS = ("RK45", "DOP853")
_STIFF = ("LSODA", "BDF", "scipy-Radau")
_OK, _STOPPED, _STIFF_STATUS, _EVENT_STOP, _EVENT_FAILED = 0, 7, 8, 10, 11
_FAILURES = {
    1: "the step size became too small (step size underflow)",
    2: "more than {max_steps} steps were needed",
    3: "the state derivative is not finite (or the mass matrix is singular)",
    5: "out of memory",
    6: "unknown method",
    7: "the run was stopped",
    9: "this library has no analytic Jacobian",
    11: "an event function failed",
    12: "an event function's value is not a number (NaN)",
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
    lib.mb_rhs_call.argtypes, lib.mb_rhs_call.restype = [ctypes.c_double, _P], ctypes.c_int
    if hasattr(lib, "mb_jac_k"):
        lib.mb_jac_k.argtypes = [ctypes.c_double, _P, _P, _P, _P, _P]
        lib.mb_jac_k.restype = ctypes.c_int
    if hasattr(lib, "mb_integrate"):
        lib.mb_integrate.argtypes = [ctypes.POINTER(_Run)]
        lib.mb_integrate.restype = ctypes.c_int
        lib.mb_radau_available.argtypes, lib.mb_radau_available.restype = [], ctypes.c_int
    if hasattr(lib, "mb_integrate_batch"):
        lib.mb_integrate_batch.argtypes = [ctypes.POINTER(_Run), ctypes.c_int, _P, _P,
                                           ctypes.c_int, _P, _P, _P, _P, _P, _P, _P]
        lib.mb_integrate_batch.restype = ctypes.c_int
    return lib


def _load_cached(key: str, build) -> tuple[Path, ctypes.CDLL]:
    """The cached library of ``key`` (built by ``build`` if needed), loaded and checked.

    See :func:`~multibody.codegen.cache.load_library`: the file checked is
    the file loaded, it must carry its key,
    and one that does not load is moved aside and built again.
    """
    return cache.load_library(key, build, loader=_load)


def _generator_digest() -> str:
    """Digest of the whole package's source (read once per process), which makes the C.

    Part of the cache key, so an edit anywhere in it (forgotten
    GENERATOR_VERSION bump) never reuses an old library.
    """
    return package_digest()


#: The compiled integrators, in the order they are concatenated (see loop.c).
INTEGRATOR_FILES = ("loop.c", "dopri.c", "radau.c", "driver.c", "batch.c")


@lru_cache(maxsize=1)
def _static_sources() -> tuple[str, str]:
    """``solve.c``, and the integrators with their coefficient tables, as one text."""
    package = resources.files("multibody")
    integrators = [dop853_tables(), radau5_tables()]
    integrators += [(package / "integrators" / name).read_text() for name in INTEGRATOR_FILES]
    return (package / "codegen" / "solve.c").read_text(), "\n".join(integrators)


def _announced(build, what: str):
    """``build``, saying on stderr what is compiling if it takes over ANNOUNCE_AFTER seconds."""
    def announced_build(folder, *args):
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
            return build(folder, *args)
        finally:
            timer.cancel()
            if said.is_set():
                print(f"multibody: compiled {what} in {time.perf_counter() - start:.1f} s",
                      file=sys.stderr, flush=True)
    return announced_build


def _ptr(array: np.ndarray) -> int:
    """Address of a C-contiguous array's data (the caller keeps the array alive)."""
    return array.__array_interface__["data"][0]


def _run_settings(method: str, options, stiffness: int, control: RunControl | None,
                  h0: float = 0.0, steps_done: int = 0, analytic: bool = False) -> _Run:
    """An ``mb_run`` with the settings of a run (what to integrate is filled in after)."""
    max_step = options.max_step if np.isfinite(options.max_step) else 1e300
    return _Run(method=_C_METHODS[method], rtol=float(options.rtol), atol=float(options.atol),
                max_step=float(max_step), h0=float(h0),
                max_steps=min(max(options.step_limit - steps_done, 0), _LONG_MAX),
                stiffness=stiffness, analytic_jacobian=int(analytic),
                control=ctypes.pointer(control) if control is not None else None)


def failure_message(status: int, step_limit: int | None = None, h: float | None = None,
                    x=None, x0=None, names=()) -> str:
    """What a status code of ``mb_integrate`` (or of :func:`run_batch`) means.

    With the state ``x`` where the run stopped (and ``x0``, ``names``), a
    solution that runs away is said to (an overflow, not the step size's
    fault: :func:`~multibody.integrators.failures.describe_failure`).
    """
    from ..integrators.failures import describe_failure

    if status == -1:
        return "not run (the sweep was stopped)"
    message = _FAILURES.get(status, f"error code {status}").format(max_steps=step_limit)
    if status in (1, 2) and h is not None:
        message += f" (the step size was {h:.3g}"
        message += ("; pass max_steps= to allow more, or None)" if status == 2 else ")")
    if x is not None:
        kind = {1: "underflow", 3: "nonfinite"}.get(status, "")
        message = describe_failure(message, kind, x, x0, names)
    return message


#: Status of a run of a batch that was stiff under 'auto': integrate() would go on
#: with Radau from there, so the sweep integrates that run through integrate()'s path.
STIFF = 8


def run_batch(lib, dims: tuple[int, int, int], times, x0s, ps, r, options,
              final_only: bool = False, control: RunControl | None = None) -> dict:
    """A block of runs through ``lib``'s ``mb_integrate_batch`` (integrators/batch.c).

    Every run has the settings :meth:`CEngine.integrate` gives it (the same
    ``mb_run``, the same stiffness test), so a run that ends ``ok`` is exactly
    the run ``integrate()`` makes. A run that the stiffness test stopped under
    ``'auto'`` has the status :data:`STIFF`: the caller integrates it again
    through :meth:`CEngine.integrate` (which goes on with Radau).

    Parameters
    ----------
    lib : ctypes.CDLL
        A loaded model library.
    dims : tuple
        ``(n_states, n_constants, n_inputs)`` it was generated for.
    times : numpy.ndarray
        Output times, shared by every run.
    x0s, ps : numpy.ndarray
        Shapes ``(runs, n_states)`` and ``(runs, n_constants)``.
    r : numpy.ndarray
        The constant inputs, shared.
    options : IntegrationOptions
        Its method must be one of :data:`BATCH_METHODS`.
    final_only : bool
        Keep only each run's final state.
    control : RunControl, optional
        Its ``stop`` set (from another thread) ends the run in progress within
        a step and skips the ones not started (status -1).

    Returns
    -------
    dict
        ``states`` (``(runs, len(times), n)`` or ``(runs, n)``), ``status``
        (0 ok, -1 not run, :data:`STIFF`, else a code of
        :func:`failure_message`), ``t_stop`` (``(runs,)``: the time reached),
        ``h`` (the last step size), ``n_out`` (outputs written), ``x_end``
        (``(runs, n)``: the state at ``t_stop``, NaN for a run not made) and
        ``stats`` (``(runs, 4)``: steps, rejected, evaluations, stiff).
    """
    if options.method not in BATCH_METHODS:
        raise ValueError(f"a batch runs the methods {BATCH_METHODS}, not {options.method!r}")
    n_x, n_p, n_r = dims
    times = np.ascontiguousarray(times, dtype=float)
    x0s = np.ascontiguousarray(x0s, dtype=float).reshape(-1, n_x)
    ps = np.ascontiguousarray(ps, dtype=float).reshape(len(x0s), n_p)
    r = np.ascontiguousarray(r, dtype=float)
    if r.shape != (n_r,) or times.ndim != 1 or len(times) == 0:
        raise ValueError(f"r must have shape ({n_r},) and times be 1-D and non-empty")
    runs = len(x0s)
    out = np.empty((runs, n_x) if final_only else (runs, len(times), n_x))
    status = np.zeros(runs, dtype=np.intc)
    t_stop, h, n_out = np.zeros(runs), np.zeros(runs), np.zeros(runs, dtype=np.intc)
    x_end = np.full((runs, n_x), np.nan)
    counts = np.zeros((runs, 4), dtype=np.dtype(f"i{ctypes.sizeof(ctypes.c_long)}"))
    control = control if control is not None else RunControl()
    run = _run_settings(options.method, options, 1 if options.auto else 2, control)
    run.n_times, run.times, run.r = len(times), _ptr(times), _ptr(r)
    # All bound to names here: C reads them while the GIL is released.
    code = lib.mb_integrate_batch(ctypes.byref(run), runs, _ptr(x0s), _ptr(ps),
                                  int(final_only), _ptr(out), _ptr(status), _ptr(t_stop),
                                  _ptr(h), _ptr(counts), _ptr(n_out), _ptr(x_end))
    if code != 0:
        raise MemoryError("mb_integrate_batch: out of memory")
    return {"states": out, "status": status, "t_stop": t_stop, "h": h, "n_out": n_out,
            "x_end": x_end, "stats": counts}


class ModelBinary:
    """A compiled model by value: its cache key, library bytes and sizes.

    It pickles (a ``ctypes`` handle does not), so a sweep can send it to Dask
    workers; :meth:`library` puts it in the worker's own cache under its key
    (content-addressed: written once per worker) and loads it once per process.

    Examples
    --------
    >>> import pickle
    >>> from multibody.models import mass_spring_damper
    >>> engine = CEngine(mass_spring_damper().equations, {})
    >>> binary = pickle.loads(pickle.dumps(engine.binary()))
    >>> binary.library().mb_nk() >= 0
    True
    """

    def __init__(self, key: str, data: bytes, dims: tuple[int, int, int],
                 sources: dict | None = None):
        self.key, self.data, self.dims = key, data, tuple(dims)
        self.sources = dict(sources or {})    # file name -> C source, to rebuild elsewhere

    def library(self) -> ctypes.CDLL:
        """The library, loaded once per process (rebuilt from source if it cannot load here)."""
        if self.key not in _LOADED:
            def build(folder: Path) -> None:
                (folder / cache.LIBRARY).write_bytes(self.data)
            try:
                _LOADED[self.key] = _load_cached(self.key, build)[1]
            except OSError:
                # Another platform: compile the same source with this machine's compiler.
                compiler = find_compiler()
                if compiler is None or "model.c" not in self.sources:
                    raise
                key = cache_key("rebuilt", [self.key], compiler)

                def rebuild(folder: Path) -> None:
                    paths = []
                    for name, text in sorted(self.sources.items(),
                                             key=lambda item: item[0] != "model.c"):
                        # model.c carries the key the library is cached under.
                        (folder / name).write_text(cache.rekeyed(text, key) if name == "model.c"
                                                   else text)
                        paths.append(folder / name)
                    compiler.build_many(paths, folder / cache.LIBRARY)
                _LOADED[self.key] = _load_cached(key, rebuild)[1]
        return _LOADED[self.key]


#: Libraries loaded from a ModelBinary in this process, by key.
_LOADED: dict[str, ctypes.CDLL] = {}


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
        # The optimized library if cached, else a quick one now and the
        # optimized one from the background (swapped in by _use_optimized).
        # Each loaded and checked by the cache (cache.load_library: the entry
        # ours and private, the key compiled in), the swapped-in one too.
        self._key_parts: list[str] | None = None
        self._staged = StagedLibrary(self._fingerprint, compiler, self._build_rhs, loader=_load)
        self._key = self._staged.key
        self.library_path, self._lib = self._staged.path, self._staged.lib
        self._check_dims(self._lib)
        self._staged.start(self._use_optimized)
        self._jac_lib = None
        self._jac_staged: StagedLibrary | None = None
        self._k_cache: dict[int, tuple[bytes, np.ndarray, int]] = {}
        self._call_buffers = None
        self._call_addresses = ()
        self._call_lock = threading.Lock()

    # -- building -------------------------------------------------------------------

    def _fingerprint(self, compiler: Compiler | None = None,
                     flags: tuple[str, ...] | None = None) -> str:
        """Cache key of the library ``compiler`` (default ours) builds: no CSE, no printing.

        ``flags``: those the library is compiled with, if not the compiler's own.
        """
        compiler = self.compiler if compiler is None else compiler
        if self._key_parts is None:
            # Hashed once: the quick, optimized and Jacobian keys differ only by
            # compiler and flags. The static C (solve.c, the integrators) is in
            # the package's digest.
            eom = self.equations
            self._key_parts = [
                expression_digest(eom.expressions()),
                expression_digest([x for pair in eom.program for x in pair]),
                # the order of states, constants and inputs fixes x, p and r
                *symbol_parts(eom),
                *(f"{slot}:" + expression_digest([self.expressions[slot]])
                  for slot in sorted(self.expressions))]
        parts = self._key_parts
        return cache_key("model", parts, compiler, flags=flags, package=_generator_digest())

    def _plain(self) -> list:
        if self._flat is None:
            self._flat = self.plain_expressions()
        return self._flat

    def _prepare(self):
        if self._prepared is None:
            program = self.plain_program() if self.equations.program else None
            self._prepared = prepare(self.equations, self._plain(), program)
        return self._prepared

    def _write_and_build(self, folder: Path, parts: list[str], key: str,
                         extra: list[str] = (), size: int = 0,
                         compiler: Compiler | None = None) -> None:
        """Write ``model.c`` (and ``extra`` sources beside it) and build the library.

        ``model.c`` carries ``key`` (:func:`~multibody.codegen.cache.key_source`).
        ``size`` (generated statements) chooses the optimisation level and
        whether the sources compile in parallel (:meth:`Compiler.build_many`).
        """
        source = folder / "model.c"
        source.write_text("\n".join([*parts, cache.key_source(key)]))
        sources = [source]
        for i, text in enumerate(extra):
            path = folder / f"model_part{i}.c"
            path.write_text(text)
            sources.append(path)
        (compiler or self.compiler).build_many(sources, folder / cache.LIBRARY, size)

    def _build_rhs(self, folder: Path, compiler: Compiler | None = None,
                   key: str | None = None) -> int:
        """Build the model's library with ``compiler`` (default ours), carrying ``key``."""
        solve, integrators = _static_sources()
        prepared = self._prepare()
        size = statement_count(prepared) if self.equations.program else 0
        main, extra = model_sources(self.equations, self._plain(), prepared,
                                    parts=parallel_parts(size, LOCALS_LIMIT))
        self._write_and_build(folder, [main, solve, integrators], key or self._key, extra, size,
                              compiler)
        return size

    def _use_optimized(self, path: Path, lib) -> None:
        """Swap in the optimized library ``lib`` (from the background thread).

        ``lib`` was loaded and checked by :func:`cache.load_library` (the
        entry ours and private, its key compiled in): never loaded by ``path``.
        """
        self._check_dims(lib)
        # One assignment each: a call in progress keeps the library it started with.
        self._lib, self.library_path = lib, path

    @property
    def optimized(self) -> bool:
        """Whether the optimized library is in use (not the quick first one)."""
        return self._staged.optimized and self._lib is self._staged.lib

    def wait_optimized(self, timeout: float | None = None) -> bool:
        """Wait until the optimized library is in use; True if it is.

        A cache miss first gives a quick library (:mod:`multibody.codegen.staged`)
        and builds the optimized one in the background; this waits for it, and
        for the stiff methods' library if one was made (at
        most ``timeout`` seconds; without one it is certain: a build that
        failed in the background is made here, raising its compiler error).

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> engine = CEngine(mass_spring_damper().equations, {})
        >>> engine.wait_optimized(), engine.optimized
        (True, True)
        """
        done = self._staged.wait(timeout)
        if done and self._lib is not self._staged.lib:  # a fork, or built in wait
            self._use_optimized(self._staged.path, self._staged.lib)
        jacobian = self._jac_staged            # the stiff methods' library, if made
        if jacobian is not None:
            if not jacobian.wait(timeout):
                return False
            self._jac_lib = jacobian.lib        # a fork, or built in wait: the checked one
        return done and self.optimized

    def _build_jac(self, folder: Path, compiler: Compiler | None = None,
                   key: str | None = None) -> int:
        # The same library plus the Jacobian: Radau's loop calls it from C.
        solve, integrators = _static_sources()
        flat, prepared = self._plain(), self._prepare()
        size = statement_count(prepared) if self.equations.program else 0
        self._write_and_build(folder, [model_source(self.equations, flat, prepared),
                                       jacobian_source(self.equations, flat, prepared),
                                       "#define MB_WITH_JACOBIAN 1", solve, integrators],
                              key, size=size, compiler=compiler)
        return size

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
            def key_of(compiler):
                return hashlib.blake2b((self._fingerprint(compiler) + ":jacobian").encode(),
                                       digest_size=32).hexdigest()
            what = f"the Jacobian of the {self._n_x}-state model for the stiff solver"
            # Staged like the model's library, by a quick compiler with complex
            # numbers (Radau's): gcc -O0, not tcc. Every load is the cache's
            # checked one (cache.load_library), the swap-in's too.
            staged = StagedLibrary(key_of, self.compiler, _announced(self._build_jac, what),
                                   complex_numbers=True, loader=_load)
            self._jac_lib = staged.lib
            staged.start(lambda path, lib: setattr(self, "_jac_lib", lib))
            self._jac_staged = staged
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
        # One call at a time: the buffers are shared, and ctypes releases the GIL
        # while C runs (a PyDy-style rhs may be called from several threads).
        with self._call_lock:
            (_, pb, _, out, _), (xa, pa, ra, oa, _) = self._buffers(x, p, r)
            _, ka = self._constants(pb)
            if self._lib.mb_rhs_k(float(t), xa, pa, ka, ra, oa) != 0:
                out[self._n_q:] = np.nan  # singular M: reported as a non-finite derivative
            return out.copy()

    def direct(self) -> Direct:
        """See :meth:`Engine.direct`: here ``call(t)`` is one ctypes call into the library.

        It waits for the optimized library (:meth:`wait_optimized`) and binds it.

        The addresses are taken once, the constants' subexpressions are
        computed again only when the ``p`` buffer changed, and no sizes are
        checked: the buffers are the library's sizes.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()                     # constants c, k, m
        >>> d = CEngine(sys.equations, {}).direct()
        >>> d.x[:] = [1.0, 0.0]; d.p[:] = [0.0, 4.0, 1.0]
        >>> d.call(0.0)
        array([ 0., -4.])
        """
        # The addresses are bound once, so bind the optimized library's: a quick
        # one would stay in use (2-4x slower per call) after the switch.
        self.wait_optimized()
        eom = self.equations
        x, p, r = (np.zeros(self._n_x), np.zeros(len(eom.constants)),
                   np.zeros(len(eom.specifieds)))
        out, k = np.zeros(self._n_x), np.zeros(max(self._lib.mb_nk(), 1))
        seen = np.zeros(max(len(eom.constants), 1))
        # solve.c's mb_call: the buffers' addresses, and whether k is of p_seen
        context = _Call(*(_ptr(a) for a in (x, p, r, seen, k, out)), 0)
        address, rhs = ctypes.addressof(context), self._lib.mb_rhs_call

        def call(t):
            rhs(t, address)
            return out.copy()
        # the buffers and the struct stay alive with the closure (C holds their addresses)
        call.buffers = (x, p, r, out, k, seen, context)
        return Direct(x, p, r, call)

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
        with self._call_lock:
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

    def integrate(self, times, x0, p, inputs, options, control: RunControl | None = None,
                  events=None, stats: list | None = None):
        """See :meth:`Engine.integrate`; ``control`` (a :class:`RunControl`) lets
        another thread stop the run or watch it (compiled methods only);
        ``events`` (a :class:`multibody.events.EventRun`) are located along the
        way, in the compiled loop for the compiled methods; the run's
        :class:`~multibody.integrators.stats.IntegrationStats` is appended to
        ``stats`` (a list), also when it fails."""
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
                return self._integrate_c(times, x0, p, r, fill, options, control, events,
                                         stats)
            return self._integrate_scipy(times, x0, p, r, fill, options, events, stats)
        except IntegrationError as error:
            note = self._input_note(inputs, r) if inputs.callbacks else ""
            if not note:
                raise
            raise IntegrationError(error.message + note, error.time, error.times,
                                   error.states) from None

    def _integrate_c(self, times, x0, p, r, fill, options, control: RunControl | None = None,
                     events=None, report: list | None = None):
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
        written = 0          # outputs written, for the partial trajectory of a failure
        method = options.method
        # Explicit methods always run Hairer's stiffness test: 'auto' stops there
        # and goes on with Radau, an explicit choice gets one warning.
        stiffness = (1 if options.auto else 2) if method != "Radau" else 0
        # Zero crossings located in the loop; the events' own callbacks report
        # failures through the same list as the inputs'.
        event_struct = events.c_struct(p, r, raised) if events is not None and events.n \
            else None
        with _Interruptible(control, Progress(times[0], times[-1], options.progress,
                                              method)) as guard:
            run, status = self._run_c(method, times, x0, p, r, callback, options, stiffness,
                                      out, guard.control, events=event_struct)
            written = run.n_out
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
                                          steps_done=run.steps, events=event_struct)
                out[done:] = rest_out[1:]
                written = done + max(run.n_out - 1, 0)
                stats = self._stats(run, "Radau")
                for key in ("steps", "rejected", "evaluations"):
                    stats[key] += explicit[key]
                stats["largest_step"] = max(stats["largest_step"], explicit["largest_step"])
                stats["method"] = f"{method}, then Radau"
                stats["stiff_at"] = explicit["stiff_at"]
                stats["stiff_h_rho"] = explicit["stiff_h_rho"]
                stats["switched_at"] = float(t_switch)
                stats["wall"] += explicit["wall"]
            self.last_stats = stats
            if report is not None:
                report.append(_public_stats(stats))
        if guard.interrupted:  # even if the run ended before it saw the flag
            guard.deliver()  # KeyboardInterrupt (or the user's own SIGINT handler)
        if status in (_OK, _EVENT_STOP):
            if stiffness == 2 and stats.get("stiff_at") is not None:
                warnings.warn(
                    f"multibody: the problem looks stiff from t = {stats['stiff_at']:.6g} "
                    f"({method}'s steps are limited by stability: h times the largest "
                    f"eigenvalue reached {stats['stiff_h_rho']:.3g}; {stats['steps']} steps, "
                    f"{stats['evaluations']} evaluations). integrate(method='Radau') (or the "
                    "default 'auto', which switches by itself) is made for such problems.",
                    StiffnessWarning, stacklevel=4)
            # A terminal event: the outputs up to it.
            return out if status == _OK else out[:written].copy()
        # Nothing computed is lost: the outputs written go with the error.
        partial = (times[:written].copy(), out[:written].copy())
        if status in (4, _EVENT_FAILED) and raised:   # an input's or an event's own error
            if isinstance(raised[0], IntegrationError):
                raise raised[0].with_partial(*partial)
            raise raised[0]
        x_end = run._keep[2]                # the state at run.t_end
        message = failure_message(status, options.step_limit, run.h, x_end, x0,
                                  self._state_names())
        if status == 2 and stats.get("stiff_at") is not None:
            message += stiff_hint(method, stats["stiff_at"], stats["stiff_h_rho"])
        raise IntegrationError(message, float(run.t_end), *partial)

    def _run_c(self, method, times, x0, p, r, callback, options, stiffness, out, control,
               h0=0.0, steps_done=0, events=None):
        """One call of ``mb_integrate``; returns the filled ``_Run`` and the status."""
        analytic = method == "Radau" and not callback  # callbacks: differences (they see them)
        lib = self._jacobian_library() if analytic else self._lib
        if method == "Radau" and not lib.mb_radau_available():
            self.wait_optimized()   # the quick library (tcc) has no Radau: the optimized one has
            lib = self._lib
        x_end = np.empty(self._n_x)
        run = _run_settings(method, options, stiffness, control, h0, steps_done,
                            analytic=analytic)
        run.n_times, run.times, run.x0, run.p, run.r = len(times), _ptr(times), _ptr(x0), \
            _ptr(p), _ptr(r)
        run.inputs, run.out, run.x_end = callback, _ptr(out), _ptr(x_end)
        run.events = events                # the address of an mb_events, or None
        run._keep = (times, x0, x_end)  # alive while C may read them
        start = time.perf_counter()
        status = lib.mb_integrate(ctypes.byref(run))
        run._wall = time.perf_counter() - start      # the loop alone: no compile, no load
        return run, status

    def integrate_batch(self, times: np.ndarray, x0s: np.ndarray, ps: np.ndarray,
                        r: np.ndarray, options, final_only: bool = False,
                        control: RunControl | None = None) -> dict:
        """Integrate a block of runs in C (see :func:`run_batch`), with the GIL released."""
        eom = self.equations
        return run_batch(self._lib, (self._n_x, len(eom.constants), len(eom.specifieds)),
                         times, x0s, ps, r, options, final_only, control)

    def binary(self) -> "ModelBinary":
        """The compiled library by value, to load in another process (a Dask worker)."""
        eom = self.equations
        self.wait_optimized()   # workers get the optimized library, not the quick one
        # Read through the checked entry (rebuilt if the size cap removed it
        # while this process used it: the loaded library still works here).
        data, sources = cache.read_library(self._key, self._build_rhs)
        return ModelBinary(self._key, data,
                           (self._n_x, len(eom.constants), len(eom.specifieds)), sources)

    @staticmethod
    def _stats(run, method) -> dict:
        # "steps" here are attempted steps (what max_steps counts), as in mb_run.
        return {"method": method, "steps": int(run.steps), "rejected": int(run.rejected),
                "evaluations": int(run.nfev), "jacobians": int(run.njev),
                "factorizations": int(run.nlu), "largest_step": float(run.h_max),
                "stiff_at": float(run.stiff_t) if run.stiff else None,
                "stiff_h_rho": float(run.stiff_hrho) if run.stiff else None,
                "wall": getattr(run, "_wall", 0.0), "switched_at": None}

    def _integrate_scipy(self, times, x0, p, r, fill, options, events=None, report=None):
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
        if events is not None:
            events.bind(p, r, fill)
        return integrate_scipy(rhs, times, x0, options, jacobian=jacobian,
                               events=events if events is not None and events.n else None,
                               names=self._state_names(), stats=report)


def _public_stats(stats: dict) -> IntegrationStats:
    """``sys.results.stats`` from the counters of the compiled loop(s) (attempted steps)."""
    switched = stats.get("switched_at")
    methods = (stats["method"].split(",")[0], "Radau") if switched is not None \
        else (stats["method"],)
    return IntegrationStats(
        methods=methods, engine="C", steps=stats["steps"] - stats["rejected"],
        rejected=stats["rejected"], evaluations=stats["evaluations"],
        jacobians=stats["jacobians"], factorizations=stats["factorizations"],
        wall_time=stats["wall"], switched_at=switched, stiff_at=stats["stiff_at"],
        largest_step=stats["largest_step"])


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
