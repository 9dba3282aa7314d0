"""Every output file is written whole or not at all: kill -9, a full disk, planted symlinks."""

from __future__ import annotations

import errno
import hashlib
import itertools
import json
import os
import random
import select
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from multibody.atomic import atomic_path, atomic_write, write_text

WRITER = Path(__file__).with_name("atomic_writer.py")
KINDS = {"csv": ".csv", "netcdf": ".nc", "png": ".png", "html": ".html"}
TRIES = 15


class _Writer:
    """tests/atomic_writer.py for one kind of file, with a deadline on every answer."""

    def __init__(self, kind: str, folder: Path, references: Path):
        self.process = subprocess.Popen(
            [sys.executable, str(WRITER), kind, str(folder), str(references)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
            env={**os.environ, "MPLBACKEND": "Agg"})
        self.target = folder / f"out{KINDS[kind]}"
        self.info = json.loads(self.answer(120))

    def answer(self, seconds: float) -> str:
        ready, _, _ = select.select([self.process.stdout], [], [], seconds)
        if not ready:
            raise TimeoutError(f"the writer did not answer in {seconds} s")
        line = self.process.stdout.readline()
        if not line:
            raise RuntimeError(f"the writer ended (status {self.process.wait(5)})")
        return line.strip()

    def ask(self, command: str, seconds: float = 60) -> str:
        self.process.stdin.write(command + "\n")
        self.process.stdin.flush()
        return self.answer(seconds)

    def close(self):
        self.process.kill()
        self.process.wait(10)


@pytest.fixture(params=sorted(KINDS))
def writer(request, tmp_path):
    folder, references = tmp_path / "out", tmp_path / "references"
    folder.mkdir()
    references.mkdir()
    process = _Writer(request.param, folder, references)
    yield process
    process.close()


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _leftovers(writer) -> list[str]:
    return sorted(p.name for p in writer.target.parent.iterdir() if p != writer.target)


def _folder_state(target: Path):
    names = frozenset(os.listdir(target.parent))
    info = target.stat()
    return names, (info.st_ino, info.st_size, info.st_mtime_ns)


def _wait_until_writing(target: Path, before, seconds: float = 10.0) -> None:
    """Until the folder shows a write has begun: a new name in it, or the target changed.

    (A plotting library draws first and opens the file only at the end: a
    moment picked at random in the whole rewrite would rarely fall inside
    the writing itself.)
    """
    deadline = time.monotonic() + seconds
    while _folder_state(target) == before:
        if time.monotonic() > deadline:
            raise TimeoutError(f"no write to {target} began in {seconds} s")
        time.sleep(0.0005)


def test_kill_9_mid_rewrite_leaves_the_old_or_the_new_file(writer):
    """SIGKILL at random moments once a rewrite has begun: the file is always one whole version."""
    old, new = writer.info["hashes"]
    assert old != new
    rng = random.Random(writer.target.suffix)
    torn = []
    for _attempt in range(TRIES):
        before = _folder_state(writer.target)
        child = int(writer.ask("rewrite"))
        try:
            _wait_until_writing(writer.target, before)
            time.sleep(rng.uniform(0.0, 0.05))
        finally:
            os.kill(child, signal.SIGKILL)
        assert writer.ask("reap") == "reaped"
        if _digest(writer.target) not in (old, new):
            torn.append(writer.target.stat().st_size)
    assert torn == [], (f"{len(torn)} of {TRIES} kills left a half-written "
                        f"{writer.target.name} (sizes {torn}; whole: {writer.info['size']})")
    # A kill -9 cannot clean up: what may remain is a hidden temporary beside the target.
    stem, suffix = writer.target.stem, writer.target.suffix
    assert all(name.startswith(f".{stem}.") and name.endswith(suffix)
               for name in _leftovers(writer)), _leftovers(writer)


def test_a_full_disk_mid_rewrite_leaves_the_old_file(writer):
    """Writes past half the file's size refused (RLIMIT_FSIZE): the old file, nothing beside it."""
    old, _ = writer.info["hashes"]
    assert writer.ask(f"limit {writer.info['size'] // 2}") == f"error {errno.EFBIG}"
    assert _digest(writer.target) == old
    assert _leftovers(writer) == []


def test_a_disk_that_fills_up_mid_rewrite_keeps_the_old_file(writer, tmp_path):
    """A real full disk (needs root): a tmpfs with the old file and room for little more.

    The new version is larger than the old one and the free space together,
    so a rewrite in place (the old file truncated first) runs out of space
    as surely as a new file beside it.
    """
    if os.geteuid() != 0:
        pytest.skip("mounting a small tmpfs (a disk that fills up) needs root; the "
                    "RLIMIT_FSIZE test covers the same path without it")
    disk = tmp_path / "small-disk"
    disk.mkdir()
    old, new = writer.info["sizes"]
    assert new > 1.2 * old
    size = (old + new) // 2
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size},mode=0755", "tmpfs",
                              str(disk)], capture_output=True, text=True, timeout=30)
    if mounted.returncode:
        pytest.skip(f"cannot mount a tmpfs here: {mounted.stderr.strip()}")
    try:
        target = disk / writer.target.name
        shutil.copyfile(writer.target, target)
        assert writer.ask(f"once {target}") == f"error {errno.ENOSPC}"
        assert _digest(target) == writer.info["hashes"][0]
        assert os.listdir(disk) == [target.name]
    finally:
        subprocess.run(["umount", str(disk)], capture_output=True, timeout=30, check=True)


# -- the module itself ----------------------------------------------------------------


def _half_then_enospc(stream, data):
    stream.write(data[: len(data) // 2])
    stream.flush()
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


@pytest.mark.parametrize("mode", ["w", "wb"])
def test_no_space_part_way_through_a_stream_leaves_the_old_file(tmp_path, mode):
    target = tmp_path / "page.html"
    target.write_text("old page")
    data = "new page " * 10_000 if mode == "w" else b"new page " * 10_000
    with pytest.raises(OSError) as raised, atomic_write(target, mode) as stream:
        _half_then_enospc(stream, data)
    assert raised.value.errno == errno.ENOSPC
    assert target.read_text() == "old page"
    assert [p.name for p in tmp_path.iterdir()] == ["page.html"]


def test_no_space_in_a_library_writing_to_the_path_leaves_the_old_file(tmp_path):
    target = tmp_path / "sweep.nc"
    target.write_bytes(b"old data")
    with pytest.raises(OSError, match="No space"), atomic_path(target) as temporary:
        assert temporary.parent == tmp_path and temporary.suffix == ".nc"
        with open(temporary, "wb") as stream:
            _half_then_enospc(stream, b"new data" * 1000)
    assert target.read_bytes() == b"old data"
    assert [p.name for p in tmp_path.iterdir()] == ["sweep.nc"]


def test_permissions_are_the_old_files_else_the_umask_default(tmp_path):
    previous = os.umask(0o027)
    try:
        fresh = write_text(tmp_path / "new.csv", "a\n")
        kept = tmp_path / "kept.csv"
        kept.write_text("old")
        os.chmod(kept, 0o604)
        write_text(kept, "new")
    finally:
        os.umask(previous)
    assert stat.S_IMODE(fresh.stat().st_mode) == 0o640          # 0666 less the umask, not 0600
    assert stat.S_IMODE(kept.stat().st_mode) == 0o604 and kept.read_text() == "new"


def test_a_symlink_at_the_target_is_replaced_not_followed(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("the victim's file")
    link = tmp_path / "out.csv"
    link.symlink_to(victim)
    write_text(link, "new")
    assert victim.read_text() == "the victim's file"
    assert not link.is_symlink() and link.read_text() == "new"


def test_symlinks_planted_at_the_temporary_names_are_not_followed(tmp_path, monkeypatch):
    """Even when the random names are known in advance, a planted link is skipped, not written."""
    names = [f"guess{i}" for i in range(5)]
    monkeypatch.setattr(tempfile, "_get_candidate_names",
                        lambda: itertools.chain(names, tempfile._RandomNameSequence()))
    victim = tmp_path / "victim.txt"
    victim.write_text("the victim's file")
    for name in names[:3]:
        (tmp_path / f".out.{name}.csv").symlink_to(victim)
    write_text(tmp_path / "out.csv", "mine")
    assert victim.read_text() == "the victim's file"
    assert (tmp_path / "out.csv").read_text() == "mine"


def test_a_temporary_swapped_while_a_library_writes_it_is_not_renamed(tmp_path):
    target = tmp_path / "out.png"
    target.write_bytes(b"old")
    with (pytest.raises(OSError, match="replaced while it was written"),
          atomic_path(target) as temporary):
        temporary.unlink()
        temporary.write_bytes(b"someone else's")     # a new file under that name
    assert target.read_bytes() == b"old"


def test_bad_mode_is_an_error():
    with pytest.raises(ValueError, match="'a'"), atomic_write("x.txt", "a"):
        pass
