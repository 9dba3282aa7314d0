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
session: it never blocks the interpreter's exit, and if the interpreter
exits first it still finishes and publishes the library for next time. It
publishes through :func:`multibody.codegen.cache.load_or_build`, so a
library is never seen half written. A process forked before the optimized
library is ready keeps the quick one until it calls :meth:`StagedLibrary.wait`
(which then builds it there).

``MULTIBODY_QUICK=0`` turns this off: the optimized library is built
before the first result, as before.

Examples
--------
>>> from multibody.codegen.compile import find_compiler
>>> staged_enabled() in (True, False)
True
"""

from __future__ import annotations

import json
import os
import queue
import subprocess
import sys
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
        ``build(folder, compiler) -> int``: writes ``model.c`` (and any other
        ``*.c`` beside it: they are compiled together) into ``folder`` and
        builds ``model.so`` with ``compiler``; returns the size (generated
        statements) that chooses the optimisation level, or 0.

    Attributes
    ----------
    key : str
        The optimized library's key.
    path : pathlib.Path
        The library to load now (the optimized one when :attr:`optimized`).
    optimized : bool
        Whether :attr:`path` is the optimized library.
    """

    def __init__(self, key_of: Callable[[Compiler], str], compiler: Compiler,
                 build: Callable[[Path, Compiler], int]):
        self.key = key_of(compiler)
        self.compiler = compiler
        self._root = cache.cache_root()
        self._done = threading.Event()
        self._lock = threading.Lock()
        self._on_ready: Callable[[Path], None] | None = None
        self._pid = os.getpid()
        self.error: BaseException | None = None
        found = cache.lookup(self.key, self._root)
        quick = quick_compiler(compiler) if found is None and staged_enabled() else None
        if quick is not None:
            try:
                self.path = cache.load_or_build(key_of(quick), _recording(build, quick),
                                                self._root)
                self.optimized = False
                return
            except CompilerError:
                pass  # the quick compiler cannot take this code: the optimizing one can
        self.path = found if found is not None else cache.load_or_build(
            self.key, _recording(build, compiler), self._root)
        self.optimized = True
        self._done.set()

    def start(self, on_ready: Callable[[Path], None]) -> None:
        """Build the optimized library in the background; ``on_ready(path)`` when published.

        ``on_ready`` runs in a background thread (or in :meth:`wait`); what it
        raises is kept in :attr:`error`. Nothing happens if :attr:`optimized`.
        """
        self._on_ready = on_ready
        if not self.optimized:
            _queue().put(self)

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for the optimized library; True once it is in use.

        Without ``timeout`` it is certain: if the background build failed or
        this is a forked process that has no background thread, the library
        is built here (a compiler error is raised).
        """
        if self.optimized:
            return True
        if os.getpid() == self._pid and self._done.wait(timeout) and self.optimized:
            return True
        if timeout is not None:
            return self.optimized
        path = cache.load_or_build(self.key, self._rebuild, self._root)
        self._switch(path)
        return True

    # -- background -------------------------------------------------------------------

    def _sources(self) -> tuple[list[tuple[str, str]], int]:
        folder = self.path.parent
        names = sorted(p.name for p in folder.glob("*.c"))
        names.sort(key=lambda name: name != "model.c")   # the main file first
        try:
            size = int(json.loads((folder / _BUILD_INFO).read_text()).get("size", 0))
        except (OSError, ValueError, AttributeError):
            size = 0
        return [(name, (folder / name).read_text()) for name in names], size

    def _rebuild(self, folder: Path) -> None:
        """The optimized library from the quick one's sources (in this process)."""
        sources, size = self._sources()
        _compile(self.compiler, sources, size, folder)

    def _switch(self, path: Path) -> None:
        with self._lock:
            if self.optimized:
                return
            self.path, self.optimized = path, True
        if self._on_ready is not None:
            try:
                self._on_ready(path)
            except Exception as error:  # noqa: BLE001 - kept; the quick library goes on
                self.error = error

    def _run_background(self) -> None:
        """Run the worker process and wait for it (in the queue's thread)."""
        try:
            if not self._root.is_dir():
                return   # the cache folder went away (a test's temporary one)
            sources, size = self._sources()
            spec = {"key": self.key, "root": str(self._root), "size": size,
                    "compiler": [self.compiler.path, self.compiler.version,
                                 list(self.compiler.flags)],
                    "sources": sources}
            package = str(Path(__file__).resolve().parents[2])
            env = dict(os.environ, PYTHONPATH=os.pathsep.join(
                [package] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
            try:
                worker = subprocess.Popen(
                    [sys.executable, "-m", "multibody.codegen.staged"], stdin=subprocess.PIPE,
                    stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env,
                    start_new_session=True)   # not ours to stop: it finishes for next time
                _, stderr = worker.communicate(json.dumps(spec).encode())
                failed = worker.returncode != 0
            except OSError:
                # No Python to start (an embedded interpreter): build in this thread.
                cache.load_or_build(self.key, self._rebuild, self._root)
                failed, stderr = False, b""
            path = cache.lookup(self.key, self._root)
            if path is not None:
                self._switch(path)
            elif failed and self._root.is_dir():
                text = stderr.decode(errors="replace").strip().splitlines()
                self.error = CompilerError("\n".join(text[-20:]))
                warnings.warn("multibody: the optimized library could not be built in the "
                              "background, so the quick one goes on being used:\n"
                              + "\n".join(text[-20:]), RuntimeWarning, stacklevel=1)
        except Exception as error:  # noqa: BLE001 - the quick library goes on working
            self.error = error
        finally:
            self._done.set()


def _recording(build, compiler: Compiler):
    """``build`` with ``compiler``, recording the size it returns beside the sources."""
    def recorded(folder: Path) -> None:
        size = build(folder, compiler) or 0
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


_JOBS: queue.Queue | None = None
_JOBS_LOCK = threading.Lock()


def _queue() -> queue.Queue:
    """The background builds of this process, run one at a time by a daemon thread."""
    global _JOBS
    with _JOBS_LOCK:
        if _JOBS is None or _JOBS_PID != os.getpid():
            _start_queue()
        return _JOBS


_JOBS_PID = -1


def _start_queue() -> None:
    global _JOBS, _JOBS_PID
    _JOBS, _JOBS_PID = queue.Queue(), os.getpid()
    jobs = _JOBS

    def work():
        while True:
            jobs.get()._run_background()

    threading.Thread(target=work, name="multibody-optimized-build", daemon=True).start()


def _main() -> None:
    """The worker: build one optimized library from the spec on stdin, publish it."""
    spec = json.loads(sys.stdin.buffer.read())
    path, version, flags = spec["compiler"]
    compiler = Compiler(path, version, tuple(flags))
    root = Path(spec["root"])
    if not root.is_dir():
        return

    def build(folder: Path) -> None:
        _compile(compiler, [tuple(s) for s in spec["sources"]], spec["size"], folder)
    cache.load_or_build(spec["key"], build, root)


if __name__ == "__main__":
    _main()
