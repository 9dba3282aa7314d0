"""Atomic file writes: a file under its final name is always complete, the old or the new.

Every output multibody writes (CSV, netCDF, PNG, HTML, JSON, video) goes to
a temporary file in the target's folder, made with :func:`tempfile.mkstemp`
(a random name, created exclusively, so a planted symlink cannot redirect
it), is flushed to disk, then renamed onto the target with :func:`os.replace`,
which is atomic. A crash (even ``kill -9``) or a full disk part-way leaves the
old file as it was; an error also removes the temporary file (after a
``kill -9`` nothing can, and a hidden ``.NAME.XXXX.SUFFIX`` may remain beside
the target).

The new file keeps the permissions of the one it replaces, or, when there
was none, gets the usual ``0666`` less the umask (``mkstemp`` alone would
make it ``0600``). A target that is a symlink is replaced by the new file,
as ``mv`` would do; the file it pointed to is not written.

Examples
--------
>>> import tempfile, pathlib
>>> target = pathlib.Path(tempfile.mkdtemp()) / 'out.txt'
>>> with atomic_write(target) as stream:
...     _ = stream.write('complete')
>>> target.read_text()
'complete'
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from os import PathLike
from pathlib import Path
from typing import IO

__all__ = ["atomic_write", "atomic_path", "write_text", "write_bytes"]


def _umask() -> int:
    """The process's umask, read without changing it where Linux says it (no race)."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)      # elsewhere: set and restore it
    os.umask(mask)
    return mask


def _mode_for(path: Path) -> int:
    """The permissions the new file gets: the old file's, else ``0666`` less the umask."""
    try:
        old = os.stat(path, follow_symlinks=False)
    except FileNotFoundError:
        return 0o666 & ~_umask()
    if stat.S_ISREG(old.st_mode):
        return stat.S_IMODE(old.st_mode)
    return 0o666 & ~_umask()


def _fsync_folder(folder: Path) -> None:
    """Make the rename itself durable (best effort: not every system opens folders)."""
    try:
        descriptor = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(descriptor)
    except OSError:
        pass
    finally:
        os.close(descriptor)


@contextmanager
def _temporary(path: Path) -> Iterator[tuple[int, Path]]:
    """The descriptor and name of a new file beside ``path``, renamed onto it at the end."""
    folder = path.parent
    mode = _mode_for(path)
    # The stem shortened: the name with mkstemp's 8 random letters must fit NAME_MAX.
    descriptor, name = tempfile.mkstemp(prefix=f".{path.stem[:100]}.", suffix=path.suffix,
                                        dir=folder)
    temporary = Path(name)
    try:
        if hasattr(os, "fchmod"):
            os.fchmod(descriptor, mode)
        else:                                    # Windows before Python 3.13
            os.chmod(temporary, mode)
        yield descriptor, temporary
        # What was written is ours only if the name still is the file mkstemp made.
        if not os.path.samestat(os.fstat(descriptor), os.stat(temporary, follow_symlinks=False)):
            raise OSError(f"{temporary} was replaced while it was written: {path} is "
                          "left as it was")
        os.fsync(descriptor)
        os.replace(temporary, path)
    except BaseException:
        try:
            if os.path.samestat(os.fstat(descriptor),
                                os.stat(temporary, follow_symlinks=False)):
                temporary.unlink()
        except OSError:
            pass
        raise
    finally:
        os.close(descriptor)
    _fsync_folder(folder)


@contextmanager
def atomic_path(path: str | PathLike) -> Iterator[Path]:
    """A temporary path beside ``path`` for a writer that wants a file name; moved onto it after.

    For libraries that open the file themselves (``savefig``, ``to_netcdf``,
    ``to_csv``, a video encoder): the temporary name has ``path``'s suffix, so
    a writer that infers the format from it still does. When the ``with``
    block ends normally the file is synced and renamed onto ``path``; on any
    exception it is removed and ``path`` is untouched.

    Parameters
    ----------
    path : path-like
        The final name.

    Yields
    ------
    pathlib.Path
        Where to write.

    Raises
    ------
    OSError
        If the temporary file was replaced by something else while it was
        written (another user in a shared folder): nothing is renamed.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> target = pathlib.Path(tempfile.mkdtemp()) / 'data.csv'
    >>> with atomic_path(target) as temporary:
    ...     _ = temporary.write_text('a,b\\n1,2\\n')
    >>> target.read_text()
    'a,b\\n1,2\\n'
    """
    with _temporary(Path(path)) as (_, temporary):
        yield temporary


@contextmanager
def atomic_write(path: str | PathLike, mode: str = "w", *, encoding: str | None = "utf-8",
                 newline: str | None = None) -> Iterator[IO]:
    """Open a stream whose text replaces ``path`` whole when the ``with`` block ends.

    Parameters
    ----------
    path : path-like
        The final name.
    mode : {'w', 'wb'}
        Text (``encoding``, default UTF-8, and ``newline`` as for
        :func:`open`) or bytes.
    encoding : str or None, default 'utf-8'
        For text, as for :func:`open`.
    newline : str or None, optional
        For text, as for :func:`open`.

    Yields
    ------
    file object
        Write to it; on an exception in the block nothing replaces ``path``.

    Raises
    ------
    ValueError
        For a mode other than ``'w'`` and ``'wb'``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> target = pathlib.Path(tempfile.mkdtemp()) / 'page.html'
    >>> with atomic_write(target, 'wb') as stream:
    ...     _ = stream.write(b'<!DOCTYPE html>')
    >>> target.read_bytes()
    b'<!DOCTYPE html>'
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_write writes a whole file: mode 'w' or 'wb', not {mode!r}")
    with _temporary(Path(path)) as (descriptor, _):
        # Through the descriptor mkstemp opened, not the name: nothing to swap in between.
        stream: IO
        if mode == "wb":
            stream = os.fdopen(os.dup(descriptor), "wb")
        else:
            stream = os.fdopen(os.dup(descriptor), "w", encoding=encoding, newline=newline)
        with stream:
            yield stream


def write_text(path: str | PathLike, text: str, encoding: str = "utf-8") -> Path:
    """:meth:`pathlib.Path.write_text`, atomically; returns the path.

    Parameters
    ----------
    path : path-like
        The file to write (replaced whole).
    text : str
        Its new text.
    encoding : str, default 'utf-8'
        As for :func:`open`.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> write_text(pathlib.Path(tempfile.mkdtemp()) / 'notes.txt', 'done').read_text()
    'done'
    """
    with atomic_write(path, "w", encoding=encoding) as stream:
        stream.write(text)
    return Path(path)


def write_bytes(path: str | PathLike, data: bytes) -> Path:
    """:meth:`pathlib.Path.write_bytes`, atomically; returns the path.

    Parameters
    ----------
    path : path-like
        The file to write (replaced whole).
    data : bytes
        Its new content.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> write_bytes(pathlib.Path(tempfile.mkdtemp()) / 'data.bin', b'GIF89a').read_bytes()
    b'GIF89a'
    """
    with atomic_write(path, "wb") as stream:
        stream.write(data)
    return Path(path)
