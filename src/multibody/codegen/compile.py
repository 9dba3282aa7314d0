"""Finding the machine's C compiler and building a shared library with it.

The compiler is ``$MULTIBODY_CC`` if set, else ``$CC``, else ``cc``.
``MULTIBODY_DISABLE_C=1`` pretends there is none (the engines then fall back
to NumPy). ``MULTIBODY_CFLAGS`` replaces the default optimization flags.
The compiler's resolved path, its ``--version`` text and the flags are all
part of the cache key (:meth:`Compiler.identity`). :func:`quick_compiler` is
the one of the first, quick library (see :mod:`multibody.codegen.staged`).

Examples
--------
>>> compiler = find_compiler()
>>> compiler is None or compiler.path.startswith('/')
True
"""

from __future__ import annotations

import contextlib
import json
import os
import shlex
import shutil
import subprocess
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from .. import atomic

__all__ = ["Compiler", "CompilerError", "find_compiler", "compiler_search", "DEFAULT_CFLAGS",
           "parallel_parts", "size_flags", "quick_compiler", "QUICK_FLAGS"]

#: No -march=native: the cache may be shared by machines of different CPUs,
#: and on these straight-line functions it gains little.
DEFAULT_CFLAGS = ("-O2", "-fno-math-errno")
#: Always there: position-independent shared library, linked with libm.
_REQUIRED = ("-fPIC", "-shared")


#: Generated statements from which the code is compiled at -O1 instead of -O2:
#: GCC's -O2 time grows faster with the size than -O1's, for a few per cent of
#: speed on this straight-line code (see benchmarks/bigmodels.py).
O1_FROM = 4000
#: Statements per parallel part (at least 2 parts once the code is split).
STATEMENTS_PER_PART = 3000


def _jobs() -> int:
    return max(1, min(os.cpu_count() or 1, 8))


def parallel_parts(size: int, small: int = 600) -> int:
    """Into how many part files a program of ``size`` statements goes (0: none).

    The parts compile in parallel with the main file (solver and integrators,
    about half a second on its own); below ``small`` statements everything
    stays in one file.
    """
    if size <= small:
        return 0
    return max(1, min(2 * _jobs(), -(-size // STATEMENTS_PER_PART)))


def size_flags(flags: tuple[str, ...], size: int) -> tuple[str, ...]:
    """``flags`` with the optimisation level chosen for ``size`` statements.

    Only the default flags are adapted; ``MULTIBODY_CFLAGS`` is used as given.
    """
    if flags != DEFAULT_CFLAGS or size < O1_FROM:
        return flags
    return tuple("-O1" if f == "-O2" else f for f in flags)


class CompilerError(RuntimeError):
    """The C compiler rejected the generated code; the message has its stderr."""


@dataclass(frozen=True)
class Compiler:
    """A working C compiler: where it is, what it says it is, and our flags."""

    path: str
    version: str
    flags: tuple[str, ...]

    def identity(self) -> str:
        """Everything about the compiler that can change the library it builds."""
        return "\n".join([self.path, self.version, " ".join(self.flags)])

    def build(self, source: Path, output: Path) -> None:
        """Compile ``source`` into the shared library ``output``.

        Raises
        ------
        CompilerError
            With the command and the compiler's stderr if it fails.
        """
        command = [self.path, *self.flags, *_REQUIRED, "-o", str(output), str(source), "-lm"]
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0:
            raise CompilerError(
                f"the C compiler failed (exit {done.returncode}) on {source}:\n"
                f"$ {shlex.join(command)}\n{done.stderr.strip()}")

    def build_many(self, sources: list[Path], output: Path, size: int = 0) -> None:
        """Compile ``sources`` (in parallel, one job per core) and link them into ``output``.

        ``size`` is the number of generated statements: it chooses the
        optimisation level (:func:`size_flags`). One source is compiled and
        linked in one step, as :meth:`build` does.

        Raises
        ------
        CompilerError
            With the command and the compiler's stderr of the first that fails.
        """
        flags = size_flags(self.flags, size)
        if len(sources) == 1:
            Compiler(self.path, self.version, flags).build(sources[0], output)
            return
        from ..progress import progress_bar

        objects = [source.with_suffix(".o") for source in sources]
        commands = [[self.path, *flags, "-fPIC", "-c", "-o", str(o), str(s)]
                    for s, o in zip(sources, objects)]
        # Biggest first, so the last job to start is a short one.
        order = sorted(range(len(sources)), key=lambda i: -sources[i].stat().st_size)
        running: list[tuple[int, subprocess.Popen]] = []
        failure = None
        with progress_bar(len(sources) + 1, "compiling", unit="file") as bar:
            while (order or running) and failure is None:
                while order and len(running) < _jobs():
                    i = order.pop(0)
                    running.append((i, subprocess.Popen(commands[i], stdout=subprocess.PIPE,
                                                        stderr=subprocess.PIPE, text=True)))
                i, job = running.pop(0)
                _, stderr = job.communicate()
                if job.returncode != 0:
                    failure = (i, job.returncode, stderr)
                bar.update()
            for _, job in running:  # after a failure: stop the others
                job.kill()
                job.communicate()
            if failure is not None:
                i, code, stderr = failure
                raise CompilerError(
                    f"the C compiler failed (exit {code}) on {sources[i]}:\n"
                    f"$ {shlex.join(commands[i])}\n{stderr.strip()}")
            link = [self.path, *flags, "-shared", "-o", str(output), *map(str, objects), "-lm"]
            done = subprocess.run(link, capture_output=True, text=True)
            bar.update()
        if done.returncode != 0:
            raise CompilerError(f"linking failed (exit {done.returncode}):\n"
                                f"$ {shlex.join(link)}\n{done.stderr.strip()}")


@lru_cache(maxsize=8)
def _probe(path: str, stamp: str) -> str | None:
    """``path --version``, remembered per process and on disk.

    Running the compiler costs 5-20 ms, a large part of a warm start, so the
    answer is kept in ``<cache>/compilers.json`` under the binary's path,
    size and mtime (``stamp``): an upgraded compiler is probed again.
    """
    from .cache import cache_root

    key = f"{path}|{stamp}"
    try:
        record = Path(cache_root()) / "compilers.json"
    except OSError:  # no usable cache folder: just ask the compiler
        return _run_version(path)
    try:
        known = json.loads(record.read_text())
        if isinstance(known.get(key), str):
            return known[key]
    except (OSError, ValueError, AttributeError):
        known = {}
    version = _run_version(path)
    if version is not None:
        known = known if isinstance(known, dict) else {}
        known[key] = version
        with contextlib.suppress(OSError):  # best effort; a reader never sees half a file
            atomic.write_text(record, json.dumps(known, indent=1))
    return version


def _run_version(path: str) -> str | None:
    try:
        done = subprocess.run([path, "--version"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return None
    if done.returncode != 0:
        return None
    return done.stdout.strip()


def _requested() -> tuple[str, str]:
    """The compiler name to try and how it was chosen, e.g. ``('gcc', '$CC')``."""
    for variable in ("MULTIBODY_CC", "CC"):
        if os.environ.get(variable):
            return os.environ[variable], f"${variable}"
    return "cc", "the default"


def compiler_search() -> str:
    """What :func:`find_compiler` tried and why it found nothing, in one sentence.

    Only one compiler is tried: ``$MULTIBODY_CC`` if set, else ``$CC``, else
    ``cc`` (one set explicitly is what the user wants, so there is no
    fallback to another).

    Examples
    --------
    >>> import os
    >>> os.environ['MULTIBODY_CC'] = '/nonexistent/gcc'
    >>> print(compiler_search())  # doctest: +NORMALIZE_WHITESPACE
    MULTIBODY_CC is '/nonexistent/gcc' (only that compiler is tried when it is set),
    which does not exist
    >>> del os.environ['MULTIBODY_CC']
    """
    if os.environ.get("MULTIBODY_DISABLE_C", "").strip() not in ("", "0"):
        return "MULTIBODY_DISABLE_C is set, so no compiler is used"
    name, source = _requested()
    if source == "the default":
        chosen = "cc (neither MULTIBODY_CC nor CC is set)"
    else:
        chosen = (f"{source[1:]} is {name!r} (only that compiler is tried when it is set)")
    path = shutil.which(name)
    if path is None:
        where = "does not exist" if os.sep in name else "is not on PATH"
        return f"{chosen}, which {where}"
    return f"{chosen}, found at {os.path.realpath(path)}, but '{name} --version' failed"


def find_compiler() -> Compiler | None:
    """The compiler to use, or None if there is none (or C is disabled).

    See :func:`compiler_search` for what was tried when this is None.
    """
    if os.environ.get("MULTIBODY_DISABLE_C", "").strip() not in ("", "0"):
        return None
    name, _ = _requested()
    path = shutil.which(name)
    if path is None:
        return None
    path = os.path.realpath(path)
    try:
        info = os.stat(path)
    except OSError:
        return None
    version = _probe(path, f"{info.st_size}:{info.st_mtime_ns}")
    if version is None:
        return None
    flags = os.environ.get("MULTIBODY_CFLAGS")
    return Compiler(path, version,
                    tuple(shlex.split(flags)) if flags is not None else DEFAULT_CFLAGS)


#: The quick library's flags when there is no tcc: the optimizing compiler at -O0
#: (a quarter of -O2's time on a small model, see benchmarks/first_result.py).
QUICK_FLAGS = ("-O0", "-fno-math-errno")


def quick_compiler(optimized: Compiler, complex_numbers: bool = False) -> Compiler | None:
    """The compiler of the quick first library, or None if there is to be none.

    ``tcc`` if it is on ``PATH`` (it compiles a small model in about 10 ms)
    and the code needs no C99 complex numbers (``complex_numbers``: tcc has
    none), else ``optimized``'s own compiler with :data:`QUICK_FLAGS`. None when
    ``MULTIBODY_QUICK=0``, when ``MULTIBODY_CFLAGS`` is set (flags asked for
    are used from the first library on, and their errors shown at once) or
    when that would be ``optimized`` itself.

    Examples
    --------
    >>> compiler = find_compiler()
    >>> quick = compiler and quick_compiler(compiler)
    >>> quick is None or quick.identity() != compiler.identity()
    True
    """
    if os.environ.get("MULTIBODY_QUICK", "").strip() == "0" or \
            os.environ.get("MULTIBODY_CFLAGS") is not None:
        return None
    quick = None
    path = None if complex_numbers else shutil.which("tcc")
    if path is not None:
        path = os.path.realpath(path)
        try:
            info = os.stat(path)
            version = _probe(path, f"{info.st_size}:{info.st_mtime_ns}")
        except OSError:
            version = None
        if version is not None:
            quick = Compiler(path, version, ())
    if quick is None:
        quick = Compiler(optimized.path, optimized.version, QUICK_FLAGS)
    return None if quick.identity() == optimized.identity() else quick
