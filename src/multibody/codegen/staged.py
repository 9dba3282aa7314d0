"""A first result without waiting for the optimizing compiler.

On a cache miss a library is built twice from the same C source: first by
the quick compiler (:func:`~multibody.codegen.compile.quick_compiler`: tcc
when installed, about 10 ms for a small model; else the C compiler at -O0),
which the caller loads and uses at once; then by the optimizing compiler
(-O2) in a background process, one at a time per process. When that one is
published in the cache, :class:`StagedLibrary` hands it to the caller's
``on_ready`` (which swaps it in), and every later process finds it there
directly (a warm start never sees the quick one). Both libraries compute
the same operations in the same order (no fast-math, no FMA), so their
results agree to the last digit (tests/engine/test_staged.py).

The background build is a separate Python process started in its own
session (one at a time per process; a :meth:`StagedLibrary.wait` for one
still waiting its turn builds it at once): it never blocks the
interpreter's exit, and if the interpreter exits first it still finishes
and publishes the library for next time. It publishes through
:func:`multibody.codegen.cache.load_or_build`, so a library is never seen
half written. Every library, quick or optimized, carries its own key
(:func:`~multibody.codegen.cache.key_source`: the optimized one's C is the
quick one's, read through the checked entry and given the optimized key)
and is loaded only through :func:`~multibody.codegen.cache.load_library`,
which checks the entry (ours, private, no links, matching its manifest)
and the key compiled in: a library planted under the optimized key is never
swapped in. The worker gets its sources on an unlinked file as standard
input, never by a path. A process forked before the optimized
library is ready keeps the quick one until it calls :meth:`StagedLibrary.wait`
(which then builds it there).

``MULTIBODY_QUICK=0`` turns this off: the optimized library is built
before the first result, as before.

Examples
--------
>>> import os
>>> os.environ['MULTIBODY_QUICK'] = '0'
>>> staged_enabled()
False
>>> del os.environ['MULTIBODY_QUICK']
"""

from __future__ import annotations

import ctypes
import json
import os
import subprocess
import sys
import tempfile
import threading
import warnings
from collections.abc import Callable
from pathlib import Path

from . import cache
from .compile import Compiler, CompilerError, quick_compiler

__all__ = ["StagedLibrary", "staged_enabled"]

#: Per entry: what the worker needs beyond the sources (the statement count).
_BUILD_INFO = "build.json"


def staged_enabled() -> bool:
    """Whether a cache miss builds a quick library first (``MULTIBODY_QUICK`` is not 0)."""
    return os.environ.get("MULTIBODY_QUICK", "").strip() != "0"


class StagedLibrary:
    """The library of one model: the optimized one if cached, else a quick one now.

    Parameters
    ----------
    key_of : callable
        ``key_of(compiler) -> str``: the cache key of the library that
        ``compiler`` builds (its identity, flags included, must be in it).
    compiler : Compiler
        The optimizing compiler.
    build : callable
        ``build(folder, compiler, key) -> int``: writes ``model.c`` (and any
        other ``*.c`` beside it: they are compiled together) into ``folder``,
        ``model.c`` ending with ``cache.key_source(key)``, and builds
        ``model.so`` with ``compiler``; returns the size (generated
        statements) that chooses the optimisation level, or 0.
    complex_numbers : bool
        The code needs C99 complex numbers (Radau's library): no tcc.
    loader : callable, default ctypes.CDLL
        ``loader(name)`` loads a library (see :func:`cache.load_library`).
    quick : bool, default True
        False: no quick library, the optimized one is built before the first
        result (as ``MULTIBODY_QUICK=0`` does for every library).

    Attributes
    ----------
    key : str
        The optimized library's key.
    path : pathlib.Path
        The cache path of ``lib`` (for messages: never loaded by it).
    lib : object
        The library in use, as ``loader`` returned it (the optimized one when
        ``optimized``), loaded and checked by :func:`cache.load_library`.
    optimized : bool
        Whether ``lib`` is the optimized library.
    """

    def __init__(self, key_of: Callable[[Compiler], str], compiler: Compiler,
                 build: Callable[[Path, Compiler, str], int], complex_numbers: bool = False,
                 loader: Callable = ctypes.CDLL, quick: bool = True):
        self.key = key_of(compiler)
        self.compiler = compiler
        self._build = build
        self._loader = loader
        # The configured folder, not opened here: each cache call opens and
        # checks it (and works through that descriptor) itself.
        self._root = cache.configured_root()
        self._done = threading.Event()
        self._lock = threading.Lock()
        self._on_ready: Callable[[Path, object], None] | None = None
        self._pid = os.getpid()
        self._quick_key: str | None = None
        self.error: BaseException | None = None
        found = cache.load_library(self.key, None, loader, self._root)   # only if cached
        first = quick_compiler(compiler, complex_numbers) \
            if quick and found is None and staged_enabled() else None
        if first is not None:
            quick_key = key_of(first)
            try:
                self.path, self.lib = cache.load_library(
                    quick_key, _recording(build, first, quick_key), loader, self._root)
                self._quick_key = quick_key
                self.optimized = False
                return
            except CompilerError:
                pass  # the quick compiler cannot take this code: the optimizing one can
        self.path, self.lib = found if found is not None else cache.load_library(
            self.key, _recording(build, compiler, self.key), loader, self._root)
        self.optimized = True
        self._done.set()

    def start(self, on_ready: Callable[[Path, object], None]) -> None:
        """Build the optimized library in the background; ``on_ready(path, lib)`` when published.

        ``on_ready`` runs in a background thread (or in :meth:`wait`); what it
        raises is kept in ``error``. Nothing happens if ``optimized``.
        """
        self._on_ready = on_ready
        if not self.optimized:
            _submit(self)

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for the optimized library; True once it is in use.

        Without ``timeout`` it is certain: if the background build failed or
        this is a forked process that has no background thread, the library
        is built here (a compiler error is raised).
        """
        if self.optimized:
            return True
        here = os.getpid() == self._pid
        if here and timeout is None:
            _withdraw(self)   # if still waiting its turn: built here now, not after the others
        if here and self._done.wait(timeout) and self.optimized:
            return True
        if timeout is not None:
            return self.optimized
        self._switch(*cache.load_library(self.key, self._rebuild, self._loader, self._root))
        return True

    # -- background -------------------------------------------------------------------

    def _sources(self) -> tuple[list[tuple[str, str]], int] | None:
        """The quick library's sources, given the optimized key, and its size; None if gone.

        Read through the checked quick entry (:func:`cache.read_sources`).
        """
        files = cache.read_sources(self._quick_key, self._root) if self._quick_key else None
        if not files or "model.c" not in files:
            return None
        names = sorted(name for name in files if name.endswith(".c"))
        names.sort(key=lambda name: name != "model.c")   # the main file first
        try:
            size = int(json.loads(files.get(_BUILD_INFO, "{}")).get("size", 0))
        except (ValueError, AttributeError):
            size = 0
        # model.c carries the quick library's key: the optimized one carries its own.
        return [(name, cache.rekeyed(files[name], self.key) if name == "model.c"
                 else files[name]) for name in names], size

    def _rebuild(self, folder: Path) -> None:
        """The optimized library from the quick one's sources (in this process)."""
        found = self._sources()
        if found is None:   # the quick entry went (the size cap): generated again
            _recording(self._build, self.compiler, self.key)(folder)
            return
        _compile(self.compiler, *found, folder)

    def _switch(self, path: Path, lib) -> None:
        with self._lock:
            if self.optimized:
                return
            self.path, self.lib, self.optimized = path, lib, True
        if self._on_ready is not None:
            try:
                self._on_ready(path, lib)
            except Exception as error:  # kept; the quick library goes on
                self.error = error

    def _spawn(self):
        """Start the worker process for the optimized library; None if there is nothing to do.

        Started in the caller's thread, so it runs even if the interpreter
        exits at once. Its sources are the quick library's, read here through
        the checked entry and handed over on an unlinked file (its standard
        input): nothing the worker compiles is read by a path.
        """
        if not self._root.is_dir():
            return None   # the cache folder went away (a test's temporary one)
        found = self._sources()
        if found is None:
            return None   # the quick entry went: built in the thread, from scratch
        sources, size = found
        spec = {"key": self.key, "root": str(self._root), "sources": sources, "size": size,
                "compiler": [self.compiler.path, self.compiler.version,
                             list(self.compiler.flags)]}
        try:
            with tempfile.TemporaryFile() as stream:   # unlinked: nobody else can reach it
                stream.write(json.dumps(spec).encode())
                stream.seek(0)
                return subprocess.Popen(
                    [sys.executable, "-c", _WORKER, str(Path(__file__).resolve().parent)],
                    stdin=stream, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                    start_new_session=True)   # not ours to stop: it finishes for next time
        except OSError:
            return None   # no Python to start (an embedded interpreter): built in the thread

    def _finish(self, worker) -> None:
        """Wait for ``worker`` (in the background thread), then switch to its library."""
        try:
            if worker is None:
                if not self._root.is_dir():
                    return
                cache.load_or_build(self.key, self._rebuild, self._root)
                failed, stderr = False, b""
            else:
                _, stderr = worker.communicate()
                failed = worker.returncode != 0
            # Loaded only through the checked entry, and only if it carries its
            # key: a library planted under the key is moved aside, never used.
            found = (cache.load_library(self.key, None, self._loader, self._root)
                     if self._root.is_dir() else None)
            if found is not None:
                self._switch(*found)
            elif failed and self._root.is_dir():
                text = stderr.decode(errors="replace").strip().splitlines()[-20:]
                self.error = CompilerError("\n".join(text))
                warnings.warn("multibody: the optimized library could not be built in the "
                              "background, so the quick one goes on being used:\n"
                              + "\n".join(text), RuntimeWarning, stacklevel=1)
        except Exception as error:  # the quick library goes on working
            self.error = error
        finally:
            self._done.set()


def _recording(build, compiler: Compiler, key: str):
    """``build`` with ``compiler`` and ``key``; the size it returns is kept beside the sources."""
    def recorded(folder: Path) -> None:
        size = build(folder, compiler, key) or 0
        (folder / _BUILD_INFO).write_text(json.dumps({"size": int(size)}))
    return recorded


def _compile(compiler: Compiler, sources: list[tuple[str, str]], size: int,
             folder: Path) -> None:
    paths = []
    for name, text in sources:
        (folder / name).write_text(text)
        paths.append(folder / name)
    compiler.build_many(paths, folder / cache.LIBRARY, size)
    (folder / _BUILD_INFO).write_text(json.dumps({"size": int(size)}))


#: This process's background builds: one worker process at a time (the
#: others wait their turn here), so a loop over models does not start a
#: compiler per model at once.
_PENDING: list[StagedLibrary] = []
_RUNNING: dict[str, int | bool | None] = {"pid": None, "busy": False}
_LOCK = threading.Lock()


def _withdraw(job: StagedLibrary) -> None:
    """Take ``job`` off the waiting list (if it is on it): it is being built elsewhere."""
    with _LOCK:
        if job in _PENDING:
            _PENDING.remove(job)
            job._done.set()


def _submit(job: StagedLibrary) -> None:
    with _LOCK:
        if _RUNNING["pid"] != os.getpid():   # a fork: the parent's worker is not ours
            _RUNNING.update(pid=os.getpid(), busy=False)
            _PENDING.clear()
        if _RUNNING["busy"]:
            _PENDING.append(job)
            return
        _RUNNING["busy"] = True
    _launch(job)


def _launch(job: StagedLibrary) -> None:
    try:
        worker = job._spawn()
    except Exception as error:  # the quick library goes on working
        job.error, worker = error, None

    def wait_and_next():
        job._finish(worker)
        with _LOCK:
            following = _PENDING.pop(0) if _PENDING else None
            _RUNNING["busy"] = following is not None
        if following is not None:
            _launch(following)
    threading.Thread(target=wait_and_next, name="multibody-optimized-build",
                     daemon=True).start()


#: The worker's program: this folder's modules as the package ``multibody.codegen``
#: without running ``multibody/__init__`` (which imports SymPy: a second of
#: start-up for a worker that needs only the cache and the compiler).
_WORKER = """
import os, sys, types
folder = sys.argv[1]
for name, path in (("multibody", os.path.dirname(folder)), ("multibody.codegen", folder)):
    module = types.ModuleType(name)
    module.__path__ = [path]
    sys.modules[name] = module
from multibody.codegen.staged import _main
_main(sys.stdin.read())
"""


def _main(argument: str) -> None:
    """The worker: build one optimized library from the sources given, publish it.

    ``argument`` is JSON: the key, the cache root, the compiler, the sources
    (``model.c`` carrying the key) and the size. Published through the
    checked cache (:func:`cache.load_or_build`); the caller loads it.
    """
    spec = json.loads(argument)
    path, version, flags = spec["compiler"]
    compiler = Compiler(path, version, tuple(flags))
    root = Path(spec["root"])
    if not root.is_dir():
        return
    sources = [(name, text) for name, text in spec["sources"]]
    size = int(spec.get("size", 0))
    cache.load_or_build(spec["key"], lambda out: _compile(compiler, sources, size, out), root)


if __name__ == "__main__":
    _main(sys.stdin.read())
