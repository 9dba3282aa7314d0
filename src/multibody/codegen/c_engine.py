"""The compiled model: generated C for the equations, built, cached and loaded via ctypes.

:class:`CEngine` generates C for the right-hand side (``c_printer``),
compiles it together with the static ``solve.c`` (the linear solve) and the
runtime handed in by the integrators (:mod:`.runtime`: their loops
``integrators/loop.c``, ``dopri.c``, ``radau.c``, ``driver.c``, ``batch.c``,
which :mod:`multibody.integrators` drives) into a shared library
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
The sweeps' batch library (the same code plus ``mb_eval`` over four runs at
once, :mod:`.lanes`, which ``integrators/lanes.c`` steps) is likewise a
library of its own, built the first time a sweep runs
(:meth:`CEngine.batch_library`): the vector code roughly doubles the
optimizing compiler's time, which ``integrate()`` never pays.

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
import sys
import threading
import time
from collections.abc import Callable, Sequence
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sm

from ..equations import EquationsOfMotion
from . import cache
from .c_printer import jacobian_source, model_source, model_sources, prepare
from .compile import Compiler, compiler_search, find_compiler, parallel_parts
from .engine import Direct, Engine
from .fingerprint import cache_key, expression_digest, package_digest, symbol_parts
from .lanes import lanes_source
from .program_c import LOCALS_LIMIT, statement_count
from .runtime import current_runtime
from .staged import StagedLibrary

__all__ = ["CEngine", "CompilerNotFoundError", "ModelBinary"]

# The C signatures (pointers passed as addresses: the fastest way through ctypes):
#   void mb_dims(int *dims);
#   int mb_nk(void);                                  /* how many constants k */
#   void mb_constants_of(const double *p, double *k);
#   int mb_rhs_k(double t, const double *x, const double *p, const double *k,
#                const double *r, double *xdot);
#   int mb_rhs_call(double t, mb_call *c);   /* mb_rhs_k over fixed buffers, k kept */
#   int mb_jac_k(...same as mb_rhs_k..., double *jac);  /* Jacobian library only */
# and the runtime's (the loops: mb_integrate, ...), declared by its bind().
_P = ctypes.c_void_p


class _Call(ctypes.Structure):
    """``mb_call`` in ``solve.c``: the buffers of :meth:`CEngine.direct`."""

    _fields_ = [("x", _P), ("p", _P), ("r", _P), ("p_seen", _P), ("k", _P), ("xdot", _P),
                ("fresh", ctypes.c_int)]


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
    runtime = current_runtime()
    if runtime is not None:
        runtime.bind(lib)
    return lib


#: Compiled into the batch library of a model the lanes cannot take
#: (:func:`~multibody.codegen.lanes.lanes_source` gives ""): it marks, cached,
#: that the model's own library runs its sweeps (one run at a time), so a
#: warm start neither prints the model again nor compiles it twice.
_NO_LANES = "int mb_no_lanes(void) { return 1; }"


def _load_batch(path: Path) -> ctypes.CDLL:
    """A batch library: the model with its lanes (bound as a model), or the no-lanes mark."""
    lib = ctypes.CDLL(str(path))
    return lib if hasattr(lib, "mb_no_lanes") else _load(path)


def _load_cached(key: str, build: Callable[[Path], None]) -> tuple[Path, Any]:
    """The cached library of ``key`` (built by ``build`` if needed), loaded and checked.

    See :func:`~multibody.codegen.cache.load_library`: the file checked is
    the file loaded, it must carry its key,
    and one that does not load is moved aside and built again.
    """
    found = cache.load_library(key, build, loader=_load)
    assert found is not None  # never None with a build
    return found


def _generator_digest() -> str:
    """Digest of the whole package's source (read once per process), which makes the C.

    Part of the cache key, so an edit anywhere in it (forgotten
    GENERATOR_VERSION bump) never reuses an old library.
    """
    return package_digest()


@lru_cache(maxsize=1)
def _solve_source() -> str:
    """``solve.c``: the linear solve, compiled into every model library."""
    return (resources.files("multibody") / "codegen" / "solve.c").read_text()


def _static_sources() -> tuple[str, str]:
    """``solve.c``, and the runtime's C (the integrators' loops, handed in), if any."""
    runtime = current_runtime()
    return _solve_source(), runtime.source() if runtime is not None else ""


def _runtime_part() -> str:
    """The key's part that names the runtime compiled in."""
    runtime = current_runtime()
    return "runtime:" + (runtime.name if runtime is not None else "")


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
        # The model's library, or its batch library (CEngine.binary(batch=True)):
        # both are a whole model library, loaded and bound alike.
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
    """Equations compiled to C, with the integrators' loops compiled in.

    It evaluates (:meth:`rhs`, :meth:`jacobian`, :meth:`direct`) and holds the
    loaded library (:attr:`library`, ``jacobian_library()``, :attr:`dims`,
    :meth:`binary`); :func:`multibody.integrators.run.run` runs it.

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

    #: What the last run did (its method, steps, ...), written by the runner.
    last_stats: dict
    _lib: Any               # the loaded libraries (ctypes.CDLL)
    _jac_lib: Any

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
        # No quick library for the articulated-body program (M = 1): the model
        # is big, its O(n) code compiles optimized in seconds and quick code
        # runs ~5x slower through a first run that is long (benchmarks/articulated.py).
        explicit = bool(equations.program) and equations.mass_matrix.is_Identity
        self._staged = StagedLibrary(self._fingerprint, compiler, self._build_rhs, loader=_load,
                                     quick=not explicit)
        self._key = self._staged.key
        self.library_path, self._lib = self._staged.path, self._staged.lib
        self._check_dims(self._lib)
        self._staged.start(self._use_optimized)
        self._jac_lib = None
        self._jac_staged: StagedLibrary | None = None
        self._batch: tuple[str, Any] | None = None   # (key, library) of batch_library()
        self._batch_lock = threading.Lock()
        self._k_cache: dict[int, tuple[bytes, np.ndarray, int]] = {}
        self._call_buffers: tuple[np.ndarray, ...] | None = None
        self._call_addresses: tuple[int, ...] = ()
        self._call_lock = threading.Lock()

    @property
    def library(self) -> ctypes.CDLL:
        """The loaded model library in use (the quick one until the optimized is swapped in)."""
        return self._lib

    @property
    def dims(self) -> tuple[int, int, int]:
        """``(n_states, n_constants, n_inputs)``: the sizes of ``x``, ``p`` and ``r``."""
        eom = self.equations
        return self._n_x, len(eom.constants), len(eom.specifieds)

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
        parts = [*self._key_parts, _runtime_part()]   # with the loops or without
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
                         extra: Sequence[str] = (), size: int = 0,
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
        self._write_and_build(folder, [main, solve, integrators], key or self._key, extra,
                              size, compiler)
        return size

    def _build_batch(self, folder: Path, key: str) -> None:
        """The model's library plus its vector form (:mod:`.lanes`), for a sweep's batch loop.

        A model the lanes cannot take (too big, chunked, a user's C
        function; or no loops compiled in) gets the ``mb_no_lanes`` mark.
        """
        solve, integrators = _static_sources()
        prepared = self._prepare()
        size = statement_count(prepared) if self.equations.program else 0
        main, extra = model_sources(self.equations, self._plain(), prepared,
                                    parts=parallel_parts(size, LOCALS_LIMIT))
        lanes = lanes_source(main) if integrators and not extra else ""
        if not lanes:
            (folder / "model.c").write_text("\n".join([_NO_LANES, cache.key_source(key)]))
            self.compiler.build_many([folder / "model.c"], folder / cache.LIBRARY, 0)
            return
        self._write_and_build(folder, [main, lanes, solve, integrators], key, size=size)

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

    def _build_jac(self, folder: Path, compiler: Compiler | None, key: str) -> int:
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

    def jacobian_library(self):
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

    def _batch_key(self) -> str:
        # The model's key (equations, package source: lanes.py and lanes.c
        # among it, runtime, compiler and flags), made the batch library's.
        return hashlib.blake2b((self._fingerprint() + ":lanes").encode(),
                               digest_size=32).hexdigest()

    def batch_library(self) -> ctypes.CDLL:
        """The library a sweep's blocks run through (``mb_integrate_batch``); built on first use.

        The model's library plus ``mb_eval`` over four runs at once
        (:mod:`.lanes`), compiled optimized the first time it is asked for
        and cached; ``integrate()`` never builds it. A model the lanes cannot
        take is swept by its own library (``mb_batch_lanes() == 1``: one run
        at a time), after it is optimized. Either way a run is, bit for bit,
        the run :meth:`~multibody.system.System.integrate` makes.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> engine = CEngine(mass_spring_damper().equations, {})
        >>> engine.batch_library().mb_batch_lanes() in (1, 4)
        True
        >>> engine.library.mb_batch_lanes()        # the model's own library: no lanes
        1
        """
        with self._batch_lock:          # a sweep's threads ask at once: one build
            if self._batch is None:
                key = self._batch_key()
                what = f"the {self._n_x}-state model over four runs at once for sweeps"
                build = _announced(lambda folder: self._build_batch(folder, key), what)
                lib = cache.load_library(key, build, loader=_load_batch)[1]
                if hasattr(lib, "mb_no_lanes"):
                    self.wait_optimized()
                    lib = None           # the model's own library
                else:
                    self._check_dims(lib)
                self._batch = (key, lib)
            lib = self._batch[1]
        return self._lib if lib is None else lib

    # -- evaluating -----------------------------------------------------------------

    def constants_of(self, p: np.ndarray, lib=None) -> tuple[np.ndarray, int]:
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

    def check_sizes(self, x, p, r) -> None:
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
        self.check_sizes(x, p, r)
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
            _, ka = self.constants_of(pb)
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
        call.buffers = (x, p, r, out, k, seen, context)  # type: ignore[attr-defined]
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
        lib = self.jacobian_library()
        with self._call_lock:
            (_, pb, _, _, out), (xa, pa, ra, _, ja) = self._buffers(x, p, r)
            _, ka = self.constants_of(pb, lib)
            if lib.mb_jac_k(float(t), xa, pa, ka, ra, ja) != 0:
                out[:] = np.nan
            return out.copy()

    def binary(self, batch: bool = False) -> ModelBinary:
        """The compiled library by value, to load in another process (a Dask worker).

        ``batch``: the sweeps' library (:meth:`batch_library`, built here if
        need be), or the model's own if the lanes cannot take the model.
        """
        self.wait_optimized()   # workers get the optimized library, not the quick one
        key: str = self._key
        build: Callable[[Path], Any] = self._build_rhs
        if batch:
            self.batch_library()
            assert self._batch is not None
            if self._batch[1] is not None:
                key = self._batch[0]
                build = _announced(lambda folder: self._build_batch(folder, key),
                                   "the model over four runs at once for sweeps")
        # Read through the checked entry (rebuilt if the size cap removed it
        # while this process used it: the loaded library still works here).
        data, sources = cache.read_library(key, build)
        return ModelBinary(key, data, self.dims, sources)
