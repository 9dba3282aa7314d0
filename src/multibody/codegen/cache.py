"""A content-addressed on-disk cache of compiled libraries, safe under concurrency.

Layout: ``<root>/<key[:2]>/<key>/`` holds ``model.so``, the source it was
built from and ``manifest.json`` (the key and the library's SHA-256 and
size). The root is ``$MULTIBODY_CACHE_DIR``, else
``$XDG_CACHE_HOME/multibody``, else ``~/.cache/multibody``, created mode 0700.

The libraries in it are loaded into the process, so whoever can write the
root can run code as us. The root (symbolic links resolved) must therefore
belong to us: if it is ours but group- or other-writable it is made 0700
(unless it is a shared sticky folder such as ``/tmp``: refused) and
everything the cache keeps in it is moved aside and deleted, since anyone
could have put it there; if it belongs to someone else,
:class:`UnsafeCacheError` names it and says what to do. (An error rather
than a silent private fallback: a fallback would recompile every model in
every process without saying why.) Every folder and file of an entry must
be ours and writable by us alone too; one that is not (or is a symbolic
link) is moved aside and the entry rebuilt.

On POSIX the root is held open and everything in it is reached through
folder file descriptors (``openat``), and a library is loaded through
``/proc/self/fd`` from the very file that was checked (Linux): another user
who can rename a folder *above* the root (swapping it for one of theirs
between the check and the load) cannot change what is checked or loaded.
(A build writes by path, as the compiler needs one; what is published is
the temporary folder made through the root's descriptor, checked again, so a
build whose path led elsewhere fails instead.) Each library carries its key
(:func:`key_source`, compiled in): :func:`load_library` checks it after
loading, and moves aside and rebuilds
a library that does not load or carries another key.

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
>>> key_source('ab' * 32)[:34]
'const char mb_cache_key[] = "ababa'
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import hashlib
import json
import math
import os
import re
import secrets
import shutil
import stat
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import overload

try:
    import fcntl
except ImportError:  # Windows: no flock; the rename dance alone still publishes atomically
    fcntl = None  # type: ignore[assignment]  # an optional module: mypy types it Module

__all__ = ["cache_root", "configured_root", "entry_dir", "load_or_build", "lookup",
           "load_library", "read_library", "read_sources", "key_source", "rekeyed",
           "library_key", "cache_info", "clear_cache", "cache_limit", "LIBRARY", "DEFAULT_LIMIT",
           "UnsafeCacheError"]

LIBRARY = "model.so"
_MANIFEST = "manifest.json"
_STALE_SECONDS = 24 * 3600
#: The default size cap: a few hundred models of the seed's size, dozens of big ones.
DEFAULT_LIMIT = 1 << 30
_UNITS = {"": 1, "B": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}
#: The symbol that holds a library's key (see key_source).
_KEY_SYMBOL = "mb_cache_key"

_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_CLOEXEC = getattr(os, "O_CLOEXEC", 0)
_DIRECTORY = getattr(os, "O_DIRECTORY", 0)
_NONBLOCK = getattr(os, "O_NONBLOCK", 0)
#: Whether folders are reached through file descriptors (POSIX) or by path (Windows).
_BY_FD = (hasattr(os, "getuid") and hasattr(os, "fchmod") and os.open in os.supports_dir_fd
          and os.rename in os.supports_dir_fd and os.listdir in os.supports_fd)
#: Whether a library can be loaded from an open file (Linux).
_PROC_FD = (_BY_FD and fcntl is not None and sys.platform.startswith("linux")
            and os.path.isdir("/proc/self/fd"))


class UnsafeCacheError(PermissionError):
    """The cache folder belongs to another user: its libraries cannot be trusted."""


class _Untrusted(Exception):
    """Part of an entry is not a plain folder or file of ours that only we can write."""


def _private(info: os.stat_result) -> bool:
    """Whether a file's owner is us and nobody else can write it."""
    getuid = getattr(os, "getuid", None)
    if getuid is None:  # Windows: no POSIX owners and modes to check
        return True
    return info.st_uid == getuid() and not info.st_mode & (stat.S_IWGRP | stat.S_IWOTH)


class _Folder:
    """A folder of the cache: held open as ``fd`` (POSIX), else known by its path."""

    def __init__(self, path: Path, fd: int | None):
        self.path, self.fd = path, fd

    def close(self) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None

    def __enter__(self) -> _Folder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _at(self, name: str) -> tuple[str, int | None]:
        return (name, self.fd) if self.fd is not None else (str(self.path / name), None)

    def open(self, name: str, flags: int, mode: int = 0o600) -> int:
        where, fd = self._at(name)
        return os.open(where, flags | _NOFOLLOW | _CLOEXEC, mode, dir_fd=fd)

    def lstat(self, name: str) -> os.stat_result:
        where, fd = self._at(name)
        return os.stat(where, dir_fd=fd, follow_symlinks=False)

    def exists(self, name: str) -> bool:
        try:
            self.lstat(name)
        except FileNotFoundError:
            return False
        return True

    def mkdir(self, name: str) -> None:
        where, fd = self._at(name)
        os.mkdir(where, 0o700, dir_fd=fd)

    def names(self) -> list[str]:
        return os.listdir(self.fd if self.fd is not None else self.path)

    def rename(self, name: str, target: _Folder, new: str) -> None:
        """Rename ``name`` to ``target/new`` (replacing a file or an empty folder there)."""
        (source, source_fd), (dest, dest_fd) = self._at(name), target._at(new)
        if source_fd is None:
            os.replace(source, dest)
        else:
            os.rename(source, dest, src_dir_fd=source_fd, dst_dir_fd=dest_fd)

    def remove_tree(self, name: str) -> None:
        where, fd = self._at(name)
        try:
            if stat.S_ISDIR(self.lstat(name).st_mode):
                shutil.rmtree(where, ignore_errors=True, dir_fd=fd)
            else:
                os.unlink(where, dir_fd=fd)
        except OSError:
            pass  # gone, or not ours to delete: it is never loaded anyway

    def checked(self, name: str, folder: bool) -> int:
        """``name`` opened (not through a symbolic link), if it is ours and private.

        Raises
        ------
        FileNotFoundError
            If it does not exist.
        _Untrusted
            If it is a link, of the wrong type, another user's or writable by others.
        """
        try:
            # O_NONBLOCK: a FIFO put there must not hang us (it is refused below).
            fd = self.open(name, os.O_RDONLY | (_DIRECTORY if folder else _NONBLOCK))
        except FileNotFoundError:
            raise
        except OSError as error:
            if error.errno in (errno.ELOOP, errno.ENOTDIR, errno.EISDIR, errno.EACCES):
                raise _Untrusted(f"{self.path / name}: {error.strerror}") from None
            raise
        info = os.fstat(fd)
        kind = stat.S_ISDIR if folder else stat.S_ISREG
        if not (kind(info.st_mode) and _private(info)):
            os.close(fd)
            raise _Untrusted(f"{self.path / name} is not a {'folder' if folder else 'file'} "
                             "of ours that only we can write")
        return fd

    def sub(self, name: str) -> _Folder:
        """The subfolder ``name``, checked like :meth:`checked` (and held open)."""
        if not _BY_FD:
            info = self.lstat(name)
            if not stat.S_ISDIR(info.st_mode):
                raise _Untrusted(f"{self.path / name} is not a folder")
            return _Folder(self.path / name, None)
        return _Folder(self.path / name, self.checked(name, folder=True))


def _aside(name: str) -> str:
    return f".{name}-{os.getpid()}-{time.monotonic_ns()}-{secrets.token_hex(4)}"


def _quarantine(folder: _Folder, name: str) -> None:
    """Move ``name`` aside (so it is never loaded) and delete what we can of it."""
    aside = _aside("untrusted")
    try:
        folder.rename(name, folder, aside)
    except FileNotFoundError:
        return
    folder.remove_tree(aside)


def _ours_by_name(name: str) -> bool:
    """Whether ``name`` in the root is one the cache makes (others are left alone)."""
    return ((len(name) == 2 and all(c in "0123456789abcdef" for c in name))
            or name.startswith((".tmp-", ".trash-", ".compilers-", ".sources-"))
            or name in ("compilers.json", "sources.json"))


def _configured_root() -> Path:
    explicit = os.environ.get("MULTIBODY_CACHE_DIR")
    if explicit:
        return Path(explicit).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "multibody"


def configured_root() -> Path:
    """The cache folder configured (an absolute path), not created, opened or checked.

    Every function here that takes ``root`` opens and checks it itself.
    """
    return _configured_root().absolute()


def _open_root(root: Path | None = None) -> _Folder:
    """``root`` (default: the configured one) resolved, created 0700 if missing, checked.

    Made private if it is ours but others can write it, and then emptied: what
    is in it may have been put there by anyone.

    Raises
    ------
    UnsafeCacheError
        If ``root`` is not a folder owned by the current user.
    """
    root = Path(_configured_root() if root is None else root).expanduser().resolve()
    if not root.is_dir():
        os.makedirs(root, mode=0o700, exist_ok=True)
    if _BY_FD:
        try:
            fd = os.open(root, os.O_RDONLY | _DIRECTORY | _NOFOLLOW | _CLOEXEC)
        except OSError as error:
            raise UnsafeCacheError(f"the multibody cache folder {root} cannot be opened as a "
                                   f"folder ({error.strerror})") from None
        folder = _Folder(root, fd)
        info = os.fstat(fd)
    else:
        folder, info = _Folder(root, None), os.stat(root)
    try:
        if not stat.S_ISDIR(info.st_mode):
            raise UnsafeCacheError(f"the multibody cache folder {root} is not a folder")
        getuid = getattr(os, "getuid", None)
        if getuid is None:  # Windows: no POSIX owners and modes to check
            return folder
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
                    f"the multibody cache folder {root} is a shared folder (writable by "
                    "others, sticky): set MULTIBODY_CACHE_DIR to a folder of its own inside it")
            # Ours: from now on nobody else can add to it; what others could have
            # put in it until now (a library and its manifest) goes.
            if folder.fd is not None:
                os.fchmod(folder.fd, 0o700)
            else:
                os.chmod(root, 0o700)
            for name in folder.names():
                if _ours_by_name(name):
                    _quarantine(folder, name)
        return folder
    except BaseException:
        folder.close()
        raise


def _checked_root(root: Path) -> Path:
    """``root`` resolved, created 0700 if missing, and checked (see :func:`_open_root`)."""
    with _open_root(root) as folder:
        return folder.path


def cache_root() -> Path:
    """The cache folder: created mode 0700 if missing, checked to be private.

    Raises
    ------
    UnsafeCacheError
        If the folder belongs to another user.
    """
    return _checked_root(_configured_root())


def entry_dir(key: str, root: Path | None = None) -> Path:
    """Where the entry of ``key`` lives (whether or not it exists)."""
    root = cache_root() if root is None else root
    return root / key[:2] / key


def key_source(key: str) -> str:
    """C that puts ``key`` into a library, for :func:`load_library` to check after loading.

    Raises
    ------
    ValueError
        If ``key`` is not a hex digest.
    """
    if not key or any(c not in "0123456789abcdef" for c in key):
        raise ValueError(f"a cache key is lower-case hex digits, not {key!r}")
    return f'const char {_KEY_SYMBOL}[] = "{key}";\n'


def rekeyed(source: str, key: str) -> str:
    """C ``source`` with the key it carries (:func:`key_source`) replaced by ``key``.

    Examples
    --------
    >>> rekeyed(key_source('ab') + 'int x;', 'cd').splitlines()
    ['const char mb_cache_key[] = "cd";', 'int x;']
    """
    line = key_source(key).rstrip("\n")
    new, found = re.subn(rf'^const char {_KEY_SYMBOL}\[\] = "[0-9a-f]*";$', line, source,
                         flags=re.M)
    return new if found else source + "\n" + line + "\n"


def library_key(lib) -> str | None:
    """The key compiled into the loaded library ``lib`` (None if it carries none)."""
    try:
        value = ctypes.c_char_p(ctypes.addressof(ctypes.c_char.in_dll(lib, _KEY_SYMBOL))).value
    except (ValueError, AttributeError):
        return None
    return None if value is None else value.decode("ascii", "replace")


def _sha256_fd(fd: int) -> str:
    h = hashlib.sha256()
    os.lseek(fd, 0, os.SEEK_SET)
    for block in iter(lambda: os.read(fd, 1 << 20), b""):
        h.update(block)
    os.lseek(fd, 0, os.SEEK_SET)
    return h.hexdigest()


def _read_fd(fd: int) -> bytes:
    return b"".join(iter(lambda: os.read(fd, 1 << 20), b""))


@dataclass
class _Found:
    """A checked entry: its library open as ``fd`` and the entry folder's identity."""

    path: Path
    fd: int
    ident: tuple[int, int]

    def close(self) -> None:
        os.close(self.fd)


def _valid(shard: _Folder, key: str, mark_used: bool = False) -> _Found | None:
    """The entry ``key`` of ``shard`` if it is complete, ours and matches its manifest.

    An entry with a part that is not ours (or is writable by others, or a
    link) is moved aside; a corrupt or incomplete one is left for the
    builder to replace (under the lock).
    """
    try:
        entry = shard.sub(key)
    except FileNotFoundError:
        return None
    except _Untrusted:
        _quarantine(shard, key)
        return None
    with entry:
        try:
            manifest_fd = entry.checked(_MANIFEST, folder=False)
            try:
                manifest = json.loads(_read_fd(manifest_fd))
            finally:
                os.close(manifest_fd)
            fd = entry.checked(LIBRARY, folder=False)
        except _Untrusted:
            _quarantine(shard, key)
            return None
        except (OSError, ValueError):
            return None  # incomplete or corrupt: rebuilt
        try:
            info = os.fstat(fd)
            good = (isinstance(manifest, dict) and manifest.get("key") == key
                    and info.st_size == manifest.get("size")
                    and _sha256_fd(fd) == manifest.get("sha256"))
        except BaseException:
            os.close(fd)
            raise
        if not good:
            os.close(fd)
            return None
        where = os.fstat(entry.fd) if entry.fd is not None else shard.lstat(key)
        if mark_used:
            _mark_used(entry)
        return _Found(entry.path / LIBRARY, fd, (where.st_dev, where.st_ino))


def _open_entry(top: _Folder, key: str, mark_used: bool = False) -> _Found | None:
    """The checked entry of ``key`` in the root ``top`` (see :func:`_valid`)."""
    try:
        shard = top.sub(key[:2])
    except FileNotFoundError:
        return None
    except _Untrusted:
        _quarantine(top, key[:2])
        return None
    with shard:
        return _valid(shard, key, mark_used)


def _shard(top: _Folder, name: str) -> _Folder:
    """The shard folder ``name`` (created if missing; an untrusted one replaced)."""
    for _ in range(3):
        with contextlib.suppress(FileExistsError):
            top.mkdir(name)
        try:
            return top.sub(name)
        except _Untrusted:
            _quarantine(top, name)
        except FileNotFoundError:
            pass  # removed meanwhile
    raise OSError(f"cannot make the cache folder {top.path / name}")


def _sweep(top: _Folder) -> None:
    """Remove temporary, discarded and untrusted folders left by killed builds."""
    now = time.time()
    for name in top.names():
        if name.startswith(".tmp-"):
            try:
                if now - top.lstat(name).st_mtime > _STALE_SECONDS:
                    top.remove_tree(name)
            except OSError:
                pass
        elif name.startswith((".trash-", ".untrusted-")):
            top.remove_tree(name)


@contextlib.contextmanager
def _locked(folder: _Folder, name: str):
    """Hold an exclusive ``flock`` on ``folder/name`` (created if missing)."""
    if fcntl is None:
        yield
        return
    descriptor = folder.open(name, os.O_RDWR | os.O_CREAT, 0o600)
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
        if entry.name.startswith(".") or entry.parent.name.startswith("."):
            continue  # moved aside
        try:
            size = sum(f.stat().st_size for f in entry.iterdir() if f.is_file())
            found.append((entry, size, manifest.stat().st_mtime))
        except OSError:
            continue  # removed meanwhile
    return sorted(found, key=lambda item: item[2])


def _remove(entry: Path, root: Path) -> bool:
    """Move ``entry`` aside under its lock, then delete it; False if it was gone."""
    key = entry.name
    with _open_root(root) as top:
        try:
            shard = top.sub(key[:2])
        except (FileNotFoundError, _Untrusted):
            return False
        with shard, _locked(shard, f"{key}.lock"):
            if not shard.exists(key):
                return False
            trash = _aside("trash")
            try:
                shard.rename(key, top, trash)
            except OSError:
                return False
        top.remove_tree(trash)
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
    with _open_root(root) as top:
        _sweep(top)
    return removed, freed


def _mark_used(entry: _Folder) -> None:
    where, fd = entry._at(_MANIFEST)
    # Removed meanwhile, or a read-only cache: only the order of removal suffers.
    with contextlib.suppress(OSError, NotImplementedError):
        os.utime(where, dir_fd=fd, follow_symlinks=fd is None)


def _seal(folder: _Folder, key: str) -> None:
    """Make the built files writable by us alone and write the manifest of ``LIBRARY``."""
    if folder.fd is not None:
        for name in folder.names():
            info = folder.lstat(name)
            if stat.S_ISREG(info.st_mode) and info.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
                fd = folder.open(name, os.O_RDONLY)
                try:
                    os.fchmod(fd, stat.S_IMODE(info.st_mode) & ~(stat.S_IWGRP | stat.S_IWOTH))
                finally:
                    os.close(fd)
    fd = folder.checked(LIBRARY, folder=False)
    try:
        manifest = {"key": key, "size": os.fstat(fd).st_size, "sha256": _sha256_fd(fd),
                    "created": time.time()}
    finally:
        os.close(fd)
    fd = folder.open(_MANIFEST, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w") as stream:
        stream.write(json.dumps(manifest, indent=1))


def _build_and_publish(top: _Folder, key: str, build: Callable[[Path], None],
                       limit: int | None) -> None:
    _sweep(top)
    name = _aside("tmp")
    top.mkdir(name)
    try:
        build(top.path / name)
        # Through the folder we made: if the path led elsewhere during the
        # build (a renamed ancestor), what was built there is not published.
        with top.sub(name) as temporary:
            _seal(temporary, key)
        with _shard(top, key[:2]) as shard, _locked(shard, f"{key}.lock"):
            # Re-checked under the lock: another process may have published
            # a good entry since we looked; that one is never moved aside.
            found = _valid(shard, key)
            if found is not None:
                found.close()
                return
            if shard.exists(key):
                # Corrupt (or half-removed): move it aside atomically.
                trash = _aside("trash")
                shard.rename(key, top, trash)
                top.remove_tree(trash)
            try:
                top.rename(name, shard, key)  # atomic: readers see all of it or nothing
            except OSError:
                # Only without flock (or with a writer that takes no lock):
                # someone published between our check and the rename.
                found = _valid(shard, key)
                if found is None:
                    raise
                found.close()
        _trim(top.path, limit, keep=top.path / key[:2] / key)
    finally:
        if top.exists(name):
            top.remove_tree(name)


@overload
def _acquire(key: str, build: Callable[[Path], None], root: Path | None) -> _Found: ...
@overload
def _acquire(key: str, build: Callable[[Path], None] | None, root: Path | None
             ) -> _Found | None: ...
def _acquire(key: str, build: Callable[[Path], None] | None, root: Path | None
             ) -> _Found | None:
    """The checked entry of ``key``, built first if needed, its library held open.

    Without ``build``: None if the cache holds no valid entry of ``key``.
    """
    limit = cache_limit()
    with _open_root(root) as top:
        found = _open_entry(top, key, mark_used=True)
        for _ in range(3):
            if found is not None or build is None:
                return found
            _build_and_publish(top, key, build, limit)
            found = _open_entry(top, key)
    raise OSError(f"the cache entry {top.path / key[:2] / key} was removed each time it "
                  "was built (another process clearing the cache?)")


def load_or_build(key: str, build: Callable[[Path], None], root: Path | None = None) -> Path:
    """The path of the library for ``key``, building it with ``build`` if needed.

    To load the library use :func:`load_library`, which loads the checked
    file itself (a path can lead elsewhere by the time it is opened).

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
    found = _acquire(key, build, root)
    found.close()
    return found.path


def lookup(key: str, root: Path | None = None) -> Path | None:
    """The library of ``key`` if the cache holds a valid entry of it (marked used), else None.

    The entry passes the checks of :func:`load_library` that need no loading
    (every level ours, private, not a link; the library matching its
    manifest): one that fails them is moved aside and None returned. The
    path is for messages and tests: to load the library use
    :func:`load_library` (with ``build=None`` for "only if cached"), which
    loads the checked file itself and checks the key compiled into it.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> lookup('cd' * 32, pathlib.Path(tempfile.mkdtemp())) is None
    True
    """
    found = _acquire(key, None, root)
    if found is None:
        return None
    found.close()
    return found.path


def read_sources(key: str, root: Path | None = None) -> dict[str, str] | None:
    """The C sources (``*.c``) and ``*.json`` notes beside the library of ``key``.

    Read through the checked entry (see :func:`lookup`), each file checked to
    be ours and private; None if the cache holds no valid entry of ``key``.
    """
    with _open_root(root) as top:
        found = _open_entry(top, key)
        if found is None:
            return None
        found.close()
        try:
            with top.sub(key[:2]) as shard, shard.sub(key) as entry:
                where = os.fstat(entry.fd) if entry.fd is not None else shard.lstat(key)
                if (where.st_dev, where.st_ino) != found.ident:
                    return None   # replaced since it was checked
                return _texts(entry, lambda name: name.endswith((".c", ".json"))
                              and name != _MANIFEST)
        except (FileNotFoundError, _Untrusted):
            return None


def _texts(entry: _Folder, wanted: Callable[[str], bool]) -> dict[str, str]:
    """The files of ``entry`` whose names are ``wanted``, each checked, as text."""
    texts = {}
    for name in sorted(entry.names()):
        if wanted(name):
            fd = entry.checked(name, folder=False)
            try:
                texts[name] = _read_fd(fd).decode()
            finally:
                os.close(fd)
    return texts


def read_library(key: str, build: Callable[[Path], None], root: Path | None = None
                 ) -> tuple[bytes, dict[str, str]]:
    """The checked bytes of the library of ``key`` and the C sources beside it.

    Built with ``build`` if needed, like :func:`load_or_build`; read through
    the checked file, for sending the library to another process.
    """
    found = _acquire(key, build, root)
    try:
        data = _read_fd(found.fd)
    finally:
        found.close()
    with _open_root(root) as top, top.sub(key[:2]) as shard, shard.sub(key) as entry:
        sources = _texts(entry, lambda name: name.startswith("model") and name.endswith(".c"))
    return data, sources


#: The dynamic loader hands back the library it loaded first for a name it
#: has seen, even when that name (/proc/self/fd/5) now leads to another file;
#: so every file gets a name of its own, kept while it stays loaded (always).
_NAMES: set[str] = set()
_NAME_OF_FILE: dict[tuple[int, int], str] = {}
_NAMES_LOCK = threading.Lock()
#: Where duplicates of a descriptor go when its own number's name was taken.
_NEXT_FD = [100]


@contextlib.contextmanager
def _proc_name(fd: int):
    """A name under ``/proc/self/fd`` for the open file ``fd``, to load it by.

    The name this very file was loaded by before (same device and inode: a
    loaded library's file is never freed, so its inode is not reused), else
    one never given to the loader: ``fd``'s own, or a duplicate's under a new
    number (while it is loaded).
    """
    info = os.fstat(fd)
    ident = (info.st_dev, info.st_ino)
    duplicate = None
    with _NAMES_LOCK:
        name = _NAME_OF_FILE.get(ident)
        if name is None:
            name, depth = f"/proc/self/fd/{fd}", 0
            while name in _NAMES:
                if duplicate is not None:
                    os.close(duplicate)
                    duplicate = None
                try:
                    duplicate = fcntl.fcntl(fd, fcntl.F_DUPFD_CLOEXEC, _NEXT_FD[0])
                    _NEXT_FD[0] = duplicate + 1
                    name = f"/proc/self/fd/{duplicate}"
                except OSError:  # out of numbers: the same file by a longer name
                    depth += 1
                    name = f"/proc/self/fd/{'./' * depth}{fd}"
        # Never given out again, whether or not the load works (a library the
        # loader took may still fail the caller's checks).
        _NAMES.add(name)
    try:
        yield name
        with _NAMES_LOCK:
            _NAME_OF_FILE[ident] = name
    finally:
        if duplicate is not None:
            os.close(duplicate)


def _discard(key: str, root: Path | None, ident: tuple[int, int]) -> None:
    """Move the entry of ``key`` aside, unless it is no longer the one ``ident`` names."""
    with _open_root(root) as top:
        try:
            shard = top.sub(key[:2])
        except (FileNotFoundError, _Untrusted):
            return
        with shard, _locked(shard, f"{key}.lock"):
            try:
                info = shard.lstat(key)
            except FileNotFoundError:
                return
            if (info.st_dev, info.st_ino) != ident:
                return  # already replaced by a fresh build
            trash = _aside("trash")
            shard.rename(key, top, trash)
        top.remove_tree(trash)


@overload
def load_library(key: str, build: Callable[[Path], None], loader: Callable = ...,
                 root: Path | None = None) -> tuple[Path, object]: ...
@overload
def load_library(key: str, build: Callable[[Path], None] | None, loader: Callable = ...,
                 root: Path | None = None) -> tuple[Path, object] | None: ...
def load_library(key: str, build: Callable[[Path], None] | None, loader: Callable = ctypes.CDLL,
                 root: Path | None = None) -> tuple[Path, object] | None:
    """The library of ``key`` (built with ``build`` if needed), loaded and checked.

    It is loaded from the checked file itself (``/proc/self/fd`` on Linux)
    and must carry ``key`` (see :func:`key_source`). A
    library that fails to load or carries another key is moved aside and
    built again, once.

    Parameters
    ----------
    key, build, root
        As for :func:`load_or_build`; ``build`` must compile
        ``key_source(key)`` into the library. With ``build=None``
        nothing is built: a library that is not cached (or fails a check and
        is moved aside) gives None.
    loader : callable, default ctypes.CDLL
        ``loader(name)`` loads the library (raising OSError if it cannot, or
        AttributeError for a symbol it lacks).

    Returns
    -------
    (pathlib.Path, object) or None
        The library's path in the cache (for messages; never to load) and
        what ``loader`` returned (None only without ``build``).

    Raises
    ------
    OSError
        If the library still does not load (or carries another key) after it
        was built again.
    UnsafeCacheError
        If the cache folder belongs to another user.
    """
    failure: OSError | None = None
    for _ in range(2):
        found = _acquire(key, build, root)
        if found is None:   # not cached, and no build asked for
            return None
        try:
            if _PROC_FD:
                with _proc_name(found.fd) as name:
                    lib = loader(name)
            else:
                lib = loader(str(found.path))
        except (OSError, AttributeError) as error:
            # AttributeError: ctypes lacks a symbol the loader sets up (a
            # library of another kind planted under the key): not loadable either.
            failure = error if isinstance(error, OSError) else OSError(
                f"the cached library {found.path} does not load: {error}")
        else:
            got = library_key(lib)
            if got == key:
                return found.path, lib
            failure = OSError(f"the cached library {found.path} carries the key {got!r}, "
                              f"not {key!r}")
        finally:
            found.close()
        _discard(key, root, found.ident)
    assert failure is not None  # each pass that does not return sets it
    raise failure
