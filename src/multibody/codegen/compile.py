"""Finding the machine's C compiler and building a shared library with it.

The compiler is ``$MULTIBODY_CC`` if set, else ``$CC``, else ``cc``.
``MULTIBODY_DISABLE_C=1`` pretends there is none (the engines then fall back
to NumPy). ``MULTIBODY_CFLAGS`` replaces the default optimization flags.
The compiler's resolved path, its ``--version`` text and the flags are all
part of the cache key (:meth:`Compiler.identity`).

Examples
--------
>>> compiler = find_compiler()
>>> compiler is None or compiler.path.startswith('/')
True
"""

from __future__ import annotations

import json
import os
import shlex
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

__all__ = ["Compiler", "CompilerError", "find_compiler", "compiler_search", "DEFAULT_CFLAGS"]

#: No -march=native: the cache may be shared by machines of different CPUs,
#: and on these straight-line functions it gains little.
DEFAULT_CFLAGS = ("-O2", "-fno-math-errno")
#: Always there: position-independent shared library, linked with libm.
_REQUIRED = ("-fPIC", "-shared")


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
        try:  # best effort, atomic: a reader never sees half a file
            # A fresh name per writer (not per pid: threads share one).
            descriptor, temporary = tempfile.mkstemp(prefix=".compilers-", suffix=".json",
                                                     dir=record.parent)
            try:
                with os.fdopen(descriptor, "w") as stream:
                    stream.write(json.dumps(known, indent=1))
                os.replace(temporary, record)
            except BaseException:
                os.unlink(temporary)
                raise
        except OSError:
            pass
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
    >>> compiler_search()
    "MULTIBODY_CC is '/nonexistent/gcc' (only that compiler is tried when it is set), which does not exist"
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
