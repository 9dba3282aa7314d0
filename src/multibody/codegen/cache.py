"""A content-addressed on-disk cache of compiled libraries, safe under concurrency.

Layout: ``<root>/<key[:2]>/<key>/`` holds ``model.so``, the source it was
built from and ``manifest.json`` (the key and the library's SHA-256 and
size). The root is ``$MULTIBODY_CACHE_DIR``, else
``$XDG_CACHE_HOME/multibody``, else ``~/.cache/multibody``, created mode 0700.

The libraries in it are loaded into the process, so whoever can write the
root can run code as us. The root (symbolic links resolved) must therefore
belong to us: if it is ours but group- or other-writable it is made 0700
(unless it is a shared sticky folder such as ``/tmp``: refused); if it
belongs to someone else, :class:`UnsafeCacheError` names it and says
what to do. (An error rather than a silent private fallback: a fallback
would recompile every model in every process without saying why.)

An entry is built in a fresh temporary directory inside the root and then
renamed into place in one ``os.replace``-style rename, which is atomic: a
reader sees a complete entry or none. Two processes building the same key
both succeed; the second finds the first's entry already there, checks it
and throws its own away. A build killed half way leaves only a temporary
directory (swept later). An entry whose library does not match its manifest
(truncated, edited) is moved aside and rebuilt. Moving aside and publishing
happen under an exclusive ``flock`` on ``<key>.lock`` beside the entry, and
the entry is checked again under it, so a process never moves aside a good
entry that another one published meanwhile (readers of a valid entry take
no lock).

The cache has a size cap, ``$MULTIBODY_CACHE_SIZE`` (bytes, or with a
suffix ``K``, ``M``, ``G``; ``0`` for none), default :data:`DEFAULT_LIMIT`.
Each load marks its entry as used (the manifest's modification time); after
a new entry is published, the least recently used others are removed until
the cache fits. A removed entry is moved aside in one rename, under its
lock, so a reader sees all of it or nothing (and rebuilds it if it was
gone). :func:`cache_info` and :func:`clear_cache` are behind ``multibody
cache info`` and ``multibody cache clear``.

Examples
--------
>>> import tempfile, pathlib
>>> root = pathlib.Path(tempfile.mkdtemp())
>>> def build(folder):
...     (folder / 'model.so').write_bytes(b'not really a library')
>>> path = load_or_build('ab' * 16, build, root=root)
>>> path.name, path.read_bytes()
('model.so', b'not really a library')
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import shutil
import stat
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

try:
    import fcntl
except ImportError:  # Windows: no flock; the rename dance alone still publishes atomically
    fcntl = None

__all__ = ["cache_root", "entry_dir", "load_or_build", "lookup", "cache_info", "clear_cache",
           "cache_limit", "LIBRARY", "DEFAULT_LIMIT", "UnsafeCacheError"]

LIBRARY = "model.so"
_MANIFEST = "manifest.json"
_STALE_SECONDS = 24 * 3600
#: The default size cap: a few hundred models of the seed's size, dozens of big ones.
DEFAULT_LIMIT = 1 << 30
_UNITS = {"": 1, "B": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}


class UnsafeCacheError(PermissionError):
    """The cache folder belongs to another user: its libraries cannot be trusted."""


def _checked_root(root: Path) -> Path:
    """``root`` resolved, created 0700 if missing, and checked to be ours and private.

    Raises
    ------
    UnsafeCacheError
        If ``root`` is not a folder owned by the current user.
    """
    root = Path(root).expanduser().resolve()
    if not root.is_dir():
        os.makedirs(root, mode=0o700, exist_ok=True)
    info = os.stat(root)
    if not stat.S_ISDIR(info.st_mode):
        raise UnsafeCacheError(f"the multibody cache folder {root} is not a folder")
    getuid = getattr(os, "getuid", None)
    if getuid is None:  # Windows: no POSIX owners and modes to check
        return root
    if info.st_uid != getuid():
        raise UnsafeCacheError(
            f"the multibody cache folder {root} belongs to user id {info.st_uid}, not to "
            f"you (user id {getuid()}): compiled libraries from it would run as you. "
            "Set MULTIBODY_CACHE_DIR to a folder of your own (or remove this one).")
    if info.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        if info.st_mode & stat.S_ISVTX:
            # A shared sticky folder such as /tmp (ours when we are root):
            # never change its mode; entries in it could be planted anyway.
            raise UnsafeCacheError(
                f"the multibody cache folder {root} is a shared folder (writable by others, "
                "sticky): set MULTIBODY_CACHE_DIR to a folder of its own inside it")
        os.chmod(root, 0o700)  # ours: others must not be able to plant libraries
    return root


def cache_root() -> Path:
    """The cache folder: created mode 0700 if missing, checked to be private.

    Raises
    ------
    UnsafeCacheError
        If the folder belongs to another user.
    """
    explicit = os.environ.get("MULTIBODY_CACHE_DIR")
    if explicit:
        root = Path(explicit).expanduser()
    else:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"),
                                                                ".cache")
        root = Path(base) / "multibody"
    return _checked_root(root)


def entry_dir(key: str, root: Path | None = None) -> Path:
    """Where the entry of ``key`` lives (whether or not it exists)."""
    root = cache_root() if root is None else root
    return root / key[:2] / key


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _valid(entry: Path, key: str) -> bool:
    try:
        manifest = json.loads((entry / _MANIFEST).read_text())
        library = entry / LIBRARY
        return (manifest.get("key") == key
                and library.stat().st_size == manifest.get("size")
                and _sha256(library) == manifest.get("sha256"))
    except (OSError, ValueError, AttributeError):
        return False


def _sweep(root: Path) -> None:
    """Remove temporary and discarded directories left by killed builds."""
    now = time.time()
    for stale in root.glob(".tmp-*"):
        try:
            if now - stale.stat().st_mtime > _STALE_SECONDS:
                shutil.rmtree(stale, ignore_errors=True)
        except OSError:
            pass
    for trash in root.glob(".trash-*"):
        shutil.rmtree(trash, ignore_errors=True)


@contextlib.contextmanager
def _locked(path: Path):
    """Hold an exclusive ``flock`` on ``path`` (created if missing)."""
    if fcntl is None:
        yield
        return
    descriptor = os.open(path, os.O_RDWR | os.O_CREAT, 0o600)
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX)
        yield
    finally:
        os.close(descriptor)  # releases the lock


def cache_limit() -> int | None:
    """The size cap in bytes from ``$MULTIBODY_CACHE_SIZE`` (None: no cap).

    Raises
    ------
    ValueError
        If the variable is not a size such as ``500M``.

    Examples
    --------
    >>> import os
    >>> os.environ['MULTIBODY_CACHE_SIZE'] = '500M'
    >>> cache_limit()
    524288000
    >>> del os.environ['MULTIBODY_CACHE_SIZE']
    """
    text = os.environ.get("MULTIBODY_CACHE_SIZE", "").strip().upper().removesuffix("IB")
    if not text:
        return DEFAULT_LIMIT
    number, unit = text.rstrip("BKMGT"), text[len(text.rstrip("BKMGT")):]
    try:
        value = float(number) * _UNITS[unit.removesuffix("B") if unit != "B" else unit]
        if not (math.isfinite(value) and value >= 0):
            raise ValueError
    except (ValueError, KeyError):
        raise ValueError(f"MULTIBODY_CACHE_SIZE is {os.environ['MULTIBODY_CACHE_SIZE']!r}: "
                         "give a size such as 500M or 2G (0 for no cap)") from None
    return None if value == 0 else int(value)


def _entries(root: Path) -> list[tuple[Path, int, float]]:
    """Every entry of the cache: (folder, bytes, last use), least recently used first."""
    found = []
    for manifest in root.glob(f"??/*/{_MANIFEST}"):
        entry = manifest.parent
        try:
            size = sum(f.stat().st_size for f in entry.iterdir() if f.is_file())
            found.append((entry, size, manifest.stat().st_mtime))
        except OSError:
            continue  # removed meanwhile
    return sorted(found, key=lambda item: item[2])


def _remove(entry: Path, root: Path) -> bool:
    """Move ``entry`` aside under its lock, then delete it; False if it was gone."""
    key = entry.name
    with _locked(entry.parent / f"{key}.lock"):
        if not entry.exists():
            return False
        trash = root / f".trash-{os.getpid()}-{time.monotonic_ns()}"
        try:
            os.replace(entry, trash)
        except OSError:
            return False
    shutil.rmtree(trash, ignore_errors=True)
    return True


def _trim(root: Path, limit: int | None, keep: Path) -> None:
    """Remove the least recently used entries (never ``keep``) until under ``limit``."""
    if limit is None:
        return
    entries = _entries(root)
    total = sum(size for _, size, _ in entries)
    for entry, size, _ in entries:
        if total <= limit:
            break
        if entry != keep and _remove(entry, root):
            total -= size


def cache_info(root: Path | None = None) -> dict:
    """What the cache holds: its folder, entries, bytes and cap.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> cache_info(pathlib.Path(tempfile.mkdtemp()))['entries']
    0
    """
    root = cache_root() if root is None else _checked_root(root)
    entries = _entries(root)
    return {"root": root, "entries": len(entries),
            "bytes": sum(size for _, size, _ in entries), "limit": cache_limit(),
            "last_used": max((used for _, _, used in entries), default=None)}


def clear_cache(root: Path | None = None) -> tuple[int, int]:
    """Remove every compiled model; returns ``(entries, bytes)`` removed."""
    root = cache_root() if root is None else _checked_root(root)
    removed = freed = 0
    for entry, size, _ in _entries(root):
        if _remove(entry, root):
            removed, freed = removed + 1, freed + size
    _sweep(root)
    return removed, freed


def _mark_used(entry: Path) -> None:
    try:
        os.utime(entry / _MANIFEST)
    except OSError:
        pass  # removed meanwhile, or a read-only cache: only the order of removal suffers


def lookup(key: str, root: Path | None = None) -> Path | None:
    """The library of ``key`` if the cache holds a valid entry of it (marked used), else None."""
    root = cache_root() if root is None else _checked_root(root)
    entry = entry_dir(key, root)
    if _valid(entry, key):
        _mark_used(entry)
        return entry / LIBRARY
    return None


def load_or_build(key: str, build: Callable[[Path], None], root: Path | None = None) -> Path:
    """The path of the library for ``key``, building it with ``build`` if needed.

    Parameters
    ----------
    key : str
        Hex digest of everything the library depends on.
    build : callable
        ``build(folder)`` writes ``folder / 'model.so'`` (and whatever else it
        likes); it may raise, and then nothing is cached.
    root : pathlib.Path, optional
        Cache folder; default :func:`cache_root`. Checked like it.

    Returns
    -------
    pathlib.Path
        ``<entry>/model.so``, checked against its manifest.

    Raises
    ------
    UnsafeCacheError
        If the cache folder belongs to another user.
    """
    root = cache_root() if root is None else _checked_root(root)
    limit = cache_limit()
    entry = entry_dir(key, root)
    if _valid(entry, key):
        _mark_used(entry)
        return entry / LIBRARY
    _sweep(root)
    temporary = Path(tempfile.mkdtemp(prefix=".tmp-", dir=root))
    try:
        build(temporary)
        library = temporary / LIBRARY
        manifest = {"key": key, "size": library.stat().st_size, "sha256": _sha256(library),
                    "created": time.time()}
        (temporary / _MANIFEST).write_text(json.dumps(manifest, indent=1))
        os.makedirs(entry.parent, mode=0o700, exist_ok=True)
        with _locked(entry.parent / f"{key}.lock"):
            # Re-checked under the lock: another process may have published
            # a good entry since we looked; that one is never moved aside.
            if _valid(entry, key):
                return entry / LIBRARY
            if os.path.lexists(entry):
                # Corrupt (or half-removed): move it aside atomically.
                trash = root / f".trash-{os.getpid()}-{time.monotonic_ns()}"
                os.replace(entry, trash)
                shutil.rmtree(trash, ignore_errors=True)
            try:
                os.replace(temporary, entry)  # atomic: readers see all of it or nothing
            except OSError:
                # Only without flock (or with a writer that takes no lock):
                # someone published between our check and the rename.
                if not _valid(entry, key):
                    raise
        _trim(root, limit, keep=entry)
        return entry / LIBRARY
    finally:
        if temporary.exists():
            shutil.rmtree(temporary, ignore_errors=True)
