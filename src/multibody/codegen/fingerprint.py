"""Cheap, process-independent fingerprints: of SymPy expressions, and cache keys.

The compiled-code cache is keyed on what the code computes. Printing the
expressions (``srepr``) would do, but it expands shared subexpressions into
a tree: megabytes and seconds for a 32-link pendulum. Here each *distinct*
node of the expression DAG is hashed once, from its class name and its
children's digests (atoms from their ``srepr``), so the cost is linear in the
size of the DAG. Python's ``hash()`` is not used: it changes from process to
process.

A node of a class from outside SymPy (a user's ``Function`` subclass with
its own ``_ccode``) is also hashed by what it does: the C that the
generator's printer makes of it (and of its ``fdiff``, if it has its own),
since its printing method may read anything (a closure, a global), not only
its name.

:func:`cache_key` is the key of a compiled library: the expressions' digest
and whatever else the caller adds, the source of the whole package
(:func:`package_digest`), SymPy's version, and the compiler: its path, its
``--version`` text and the flags the library is built with.

Examples
--------
>>> import sympy as sm
>>> x, y = sm.symbols('x y')
>>> expression_digest([sm.sin(x) + y]) == expression_digest([y + sm.sin(x)])
True
>>> expression_digest([x]) == expression_digest([y])
False
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
from collections.abc import Callable, Iterable, Sequence
from functools import lru_cache
from importlib import resources
from pathlib import Path

import sympy as sm
from sympy.core.function import AppliedUndef

from .. import atomic

__all__ = ["expression_digest", "cache_key", "package_digest"]

#: Per class: whether it comes from outside SymPy (so its name does not say what it does).
_CUSTOM: dict[type, bool] = {}


def _atom_text(node: sm.Basic) -> bytes:
    # srepr of an atom is short and spells out its class, name/value and
    # assumptions (Symbol('x', real=True) differs from Symbol('x')).
    return sm.srepr(node).encode()


def _is_custom(cls: type) -> bool:
    known = _CUSTOM.get(cls)
    if known is None:
        module = getattr(cls, "__module__", None) or ""
        # An undefined function (q(t), an input F(t)) is its name; SymPy's own
        # classes are what SymPy's version (in the key) says they are.
        known = not (issubclass(cls, AppliedUndef) or module == "sympy"
                     or module.startswith("sympy."))
        _CUSTOM[cls] = known
    return known


def _behaviour(node: sm.Basic) -> bytes:
    """What a node of a class from outside SymPy turns into in C (see the module docstring)."""
    from .c_printer import ArrayCPrinter

    printer = ArrayCPrinter({})
    printer._settings["strict"] = False  # a state x(t) among the arguments prints as x(t)
    cls = type(node)
    texts = [f"{cls.__module__}.{cls.__qualname__}"]
    exprs = [lambda: node]
    if getattr(cls, "fdiff", None) is not getattr(sm.Function, "fdiff", None) and node.args:
        exprs += [lambda i=i: node.fdiff(i) for i in range(1, len(node.args) + 1)]
    for expr in exprs:
        try:
            texts.append(printer.doprint(expr()))
        except Exception as error:  # the build will say what is wrong
            texts.append(f"not printable: {type(error).__name__}: {error}")
    return "\n".join(texts).encode()


def expression_digest(expressions: Iterable[sm.Basic]) -> str:
    """Hex digest of the structure of ``expressions``, in order.

    Parameters
    ----------
    expressions : iterable of sympy.Basic

    Returns
    -------
    str
        64 hex digits (BLAKE2b-256); equal for structurally equal inputs in
        every process.
    """
    memo: dict[int, bytes] = {}
    keep: list = []  # holds nodes alive so their id()s stay unique
    top = hashlib.blake2b(digest_size=32)
    for expr in expressions:
        expr = sm.sympify(expr)
        stack = [(expr, False)]
        while stack:
            node, expanded = stack.pop()
            key = id(node)
            if key in memo:
                continue
            args = node.args
            custom = _is_custom(type(node))
            if not args:
                memo[key] = hashlib.blake2b(
                    b"A" + type(node).__name__.encode() + b":" + _atom_text(node)
                    + (b":" + _behaviour(node) if custom else b""),
                    digest_size=16).digest()
                keep.append(node)
                continue
            if not expanded:
                stack.append((node, True))
                stack.extend((a, False) for a in args if id(a) not in memo)
                continue
            h = hashlib.blake2b(digest_size=16)
            # An applied undefined function (q1(t)) is its own class: name it.
            h.update(b"N" + type(node).__name__.encode() + b"(")
            for a in args:
                h.update(memo[id(a)])
            if custom:
                h.update(b")" + _behaviour(node))
            memo[key] = h.digest()
            keep.append(node)
        top.update(memo[id(expr)])
        top.update(b";")
    return top.hexdigest()


#: Folders of the package that never reach compiled code: the viewer's vendored
#: three.js bundle (40 % of the package's bytes, hashed on every start otherwise).
_NOT_CODE = ("viz/static/",)


def _reader(path: str) -> Callable[[], bytes]:
    """A function that reads the file at ``path`` when called."""
    return lambda: Path(path).read_bytes()


def _package_files() -> Iterable[tuple[str, tuple | None, Callable[[], bytes]]]:
    """Every file of the package (bytecode caches and :data:`_NOT_CODE` aside).

    Yields ``(name, stamp, read)``: the name relative to the package, its
    ``(size, mtime_ns)`` (None where the files are not in a folder, a zip
    say) and a function that reads it.
    """
    top = Path(__file__).resolve().parent.parent   # multibody/ (no importlib.resources:
    if (top / "codegen" / "fingerprint.py").is_file():  # its first use costs ~3 ms)
        stack = [("", str(top))]
        while stack:
            prefix, folder = stack.pop()
            for item in os.scandir(folder):
                if item.is_dir(follow_symlinks=False):
                    name = prefix + item.name + "/"
                    if item.name != "__pycache__" and name not in _NOT_CODE:
                        stack.append((name, item.path))
                elif not item.name.endswith((".pyc", ".pyo")):
                    info = item.stat()
                    yield (prefix + item.name, (info.st_size, info.st_mtime_ns),
                           _reader(item.path))
        return
    tree = [("", resources.files("multibody"))]  # a zip, say
    while tree:
        prefix, entry = tree.pop()
        for node in entry.iterdir():
            name = prefix + node.name
            if node.is_dir():
                if node.name != "__pycache__" and name + "/" not in _NOT_CODE:
                    tree.append((name + "/", node))
            elif not node.name.endswith((".pyc", ".pyo")):
                yield name, None, node.read_bytes


#: Where the digests of the package's files are kept, by size and mtime, in the cache.
_SOURCES_RECORD = "sources.json"


@lru_cache(maxsize=1)
def package_digest() -> str:
    """Digest of the source of the whole package, once per process.

    Everything that generates, builds or loads the C is in it, so an edit
    anywhere (forgotten version bump) never reuses an old library. Reading
    and hashing it all costs a few milliseconds, a large part of a warm
    start, so each file's digest is kept in the cache folder under its size
    and modification time (which any edit changes) and only files whose
    stamp changed are read again.

    Examples
    --------
    >>> len(package_digest())
    64
    """
    try:
        from .cache import cache_root

        record = cache_root() / _SOURCES_RECORD
    except OSError:  # no usable cache folder: hash everything
        record = None
    known = {}
    if record is not None:
        try:
            known = json.loads(record.read_text())
            known = known if isinstance(known, dict) else {}
        except (OSError, ValueError):
            known = {}
    files, changed = {}, False
    for name, stamp, read in _package_files():
        seen = known.get(name)
        if stamp is not None and isinstance(seen, list) and seen[:2] == list(stamp):
            files[name] = seen
        else:
            files[name] = [*(stamp or (None, None)), hashlib.blake2b(read(),
                                                                     digest_size=32).hexdigest()]
            changed = changed or stamp is not None
    h = hashlib.blake2b(digest_size=32)
    for name in sorted(files):
        h.update(f"{name}\0{files[name][2]}\0".encode())
    if record is not None and (changed or set(known) != set(files)):
        with contextlib.suppress(OSError):  # best effort; a reader never sees half a file
            atomic.write_text(record, json.dumps(files))
    return h.hexdigest()


def symbol_parts(equations) -> list[str]:
    """What fixes the layout of ``x``, ``p`` and ``r``: the order of the states,
    constants and inputs, the time and the size of ``M`` (parts of a key)."""
    return ["|".join(sm.srepr(s) for s in equations.states),
            "|".join(sm.srepr(s) for s in equations.constants),
            "|".join(sm.srepr(s) for s in equations.specifieds),
            sm.srepr(equations.time), repr(equations.mass_matrix.shape)]


def cache_key(kind: str, parts: Iterable[str], compiler, flags: Sequence[str] | None = None,
              package: str | None = None) -> str:
    """The cache key of a library of ``kind`` built from ``parts`` by ``compiler``.

    Parameters
    ----------
    kind : str
        What the library is (``'model'``, ``'linear'``, ...): libraries of
        different kinds never share a key.
    parts : iterable of str
        Everything else the code depends on (expression digests, orders of
        symbols, sizes).
    compiler : Compiler
        Its resolved path and ``--version`` text (probed once per process)
        are hashed.
    flags : sequence of str, optional
        The flags the library is compiled with; default ``compiler.flags``.
    package : str, optional
        The package's source digest; default :func:`package_digest`.

    Returns
    -------
    str
        64 hex digits (BLAKE2b-256).

    Examples
    --------
    >>> from multibody.codegen.compile import Compiler
    >>> cc = Compiler('/usr/bin/cc', 'cc 1.0', ('-O2',))
    >>> cache_key('model', ['a'], cc) == cache_key('model', ['a'], cc, flags=('-O2',))
    True
    >>> cache_key('model', ['a'], cc) == cache_key('model', ['a'], cc, flags=('-O0',))
    False
    """
    from .c_printer import GENERATOR_VERSION

    flags = tuple(compiler.flags if flags is None else flags)
    h = hashlib.blake2b(digest_size=32)
    for part in (kind, GENERATOR_VERSION, package_digest() if package is None else package,
                 sm.__version__, compiler.path, compiler.version, "\x1f".join(flags), *parts):
        h.update(part.encode())
        h.update(b"\0")
    return h.hexdigest()
