"""A library is loaded only if this user built it (issue 18, item 2).

Another local user plants a library whose constructor writes a marker file:
in a group-writable cache, as an entry of someone else's, and by swapping
the cache folder for theirs (``renameat2``) while the victim loads. The
marker must never appear. The multi-user cases need root, to run the other
user's part as user id 65534 (``nobody``).
"""

import hashlib
import json
import os
import shutil
import stat
import subprocess
import sys
import tempfile
import textwrap
import time
import types
from pathlib import Path

import numpy as np
import pytest
from other_user import OTHER, as_other, wait_for

from multibody.codegen import cache
from multibody.codegen.c_engine import CEngine
from multibody.codegen.compile import find_compiler
from multibody.models import mass_spring_damper

PLANTED_C = r"""
#include <stdio.h>
__attribute__((constructor)) static void planted(void)
{
    FILE *f = fopen(MARKER, "w");
    if (f) { fputs("the planted library ran", f); fclose(f); }
}
void mb_dims(int *d) { (void)d; }
"""


def _need_root():
    if not hasattr(os, "geteuid") or os.geteuid() != 0:
        pytest.skip("needs root: the other user's part runs as user id 65534")


def _key(monkeypatch, private):
    """The key of the mass-spring-damper's library, found without touching the cache under test."""
    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(private))
    # The optimized library is what these tests plant and load (the quick one
    # first and the background swap: test_staged.py).
    monkeypatch.setenv("MULTIBODY_QUICK", "0")
    compiler = find_compiler()
    if compiler is None:
        pytest.skip("no C compiler")
    eom = mass_spring_damper().equations
    engine = types.SimpleNamespace(equations=eom, expressions={}, _key_parts=None,
                                   compiler=compiler)
    return CEngine._fingerprint(engine)


def _planted(folder: Path, marker: Path) -> bytes:
    source = folder / "planted.c"
    source.write_text(f'#define MARKER "{marker}"\n' + PLANTED_C)
    library = folder / "planted.so"
    subprocess.run([find_compiler().path, "-shared", "-fPIC", "-o", str(library), str(source)],
                   check=True)
    return library.read_bytes()


def _world_folder():
    """A folder user 65534 can reach (pytest's tmp_path is private to root)."""
    base = Path(tempfile.mkdtemp(prefix="mb-trust-"))
    os.chmod(base, 0o755)
    return base


def _plant(root, key, library):
    """Write an entry for ``key`` (folders, model.so, a matching manifest) under ``root``."""
    data = Path(library).read_bytes()
    entry = Path(root) / key[:2] / key
    os.makedirs(entry, mode=0o777, exist_ok=True)
    (entry / "model.so").write_bytes(data)
    (entry / "manifest.json").write_text(json.dumps(
        {"key": key, "size": len(data), "sha256": hashlib.sha256(data).hexdigest()}))


def _works(engine):
    np.testing.assert_allclose(
        engine.rhs(0.0, np.array([1.0, 0.0]), np.array([0.0, 4.0, 1.0]), np.zeros(1)),
        [0.0, -4.0])


def test_a_library_planted_in_a_group_writable_cache_never_loads(tmp_path, monkeypatch):
    """A group member plants model.so and its manifest in a setgid 2775 cache."""
    _need_root()
    key = _key(monkeypatch, tmp_path / "private")
    base = _world_folder()
    try:
        marker = base / "marker"
        library = base / "planted.so"
        library.write_bytes(_planted(tmp_path, marker))
        root = base / "cache"
        root.mkdir()
        os.chown(root, 0, OTHER)
        os.chmod(root, 0o2775)
        assert as_other(_plant, root, key, library) == 0, "the other user's part failed"
        assert (root / key[:2] / key / "model.so").stat().st_uid == OTHER

        monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(root))
        engine = CEngine(mass_spring_damper().equations, {})
        assert not marker.exists(), "the planted library ran as us"
        _works(engine)
        assert stat.S_IMODE(root.stat().st_mode) == 0o700
        assert engine.library_path.read_bytes() != library.read_bytes()
    finally:
        shutil.rmtree(base)


def test_an_entry_of_another_user_in_a_private_cache_never_loads(tmp_path, monkeypatch):
    """The root is ours and 0700 (fixed by hand, say), but an entry in it is not ours."""
    _need_root()
    key = _key(monkeypatch, tmp_path / "private")
    marker = tmp_path / "marker"
    data = _planted(tmp_path, marker)
    for part in ("shard", "entry", "library"):
        root = tmp_path / f"cache-{part}"
        shard, entry = root / key[:2], root / key[:2] / key
        entry.mkdir(parents=True)
        (entry / "model.so").write_bytes(data)
        (entry / "manifest.json").write_text(json.dumps(
            {"key": key, "size": len(data), "sha256": hashlib.sha256(data).hexdigest()}))
        for path in (root, shard, entry):
            os.chmod(path, 0o700)
        os.chown({"shard": shard, "entry": entry, "library": entry / "model.so"}[part],
                 OTHER, OTHER)
        monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(root))
        engine = CEngine(mass_spring_damper().equations, {})
        assert not marker.exists(), f"a library in an entry whose {part} is not ours ran"
        _works(engine)


def test_an_entry_others_can_write_never_loads(tmp_path, monkeypatch):
    """Ours, but writable by the group: someone may have replaced it (no root needed)."""
    key = _key(monkeypatch, tmp_path / "private")
    marker = tmp_path / "marker"
    data = _planted(tmp_path, marker)
    root = tmp_path / "cache"
    entry = root / key[:2] / key
    entry.mkdir(parents=True, mode=0o700)
    (entry / "model.so").write_bytes(data)
    (entry / "manifest.json").write_text(json.dumps(
        {"key": key, "size": len(data), "sha256": hashlib.sha256(data).hexdigest()}))
    os.chmod(entry / "model.so", 0o664)
    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(root))
    engine = CEngine(mass_spring_damper().equations, {})
    assert not marker.exists()
    _works(engine)


def _swap(parent, stop, deadline, count):
    """The other user: swap the cache folder and theirs, atomically, until told to stop."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    at_fdcwd, rename_exchange = -100, 2
    a, b = str(parent / "cache").encode(), str(parent / "evil").encode()
    swaps = 0
    deadline = time.monotonic() + deadline
    while not stop.exists() and time.monotonic() < deadline:
        if libc.renameat2(at_fdcwd, a, at_fdcwd, b, rename_exchange) == 0:
            swaps += 1
    if swaps % 2:
        libc.renameat2(at_fdcwd, a, at_fdcwd, b, rename_exchange)
    count.write_text(str(swaps))


# The victim: loads the model in fresh processes (forked before anything is
# loaded: the dynamic loader of a process that loaded a path once never opens
# that path again), one after another, for a while.
VICTIM = """
    import os, sys, time
    from multibody.codegen import cache
    from multibody.codegen.c_engine import CEngine
    from multibody.codegen.compile import find_compiler
    from multibody.models import mass_spring_damper
    eom = mass_spring_damper().equations
    find_compiler()
    counts = [0, 0, 0]            # loaded, refused (saw the other user's folder), failed
    end = time.monotonic() + float(sys.argv[1])
    while True:                   # at least once
        pid = os.fork()
        if pid == 0:
            code = 2
            try:
                CEngine(eom, {})
                code = 0
            except cache.UnsafeCacheError:
                code = 1
            finally:
                os._exit(code)
        counts[min(os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]), 2)] += 1
        if time.monotonic() >= end:
            break
    print(*counts)
"""


def test_swapping_the_cache_folder_never_loads_a_planted_library(tmp_path, monkeypatch):
    """A private cache whose parent another user can write: they swap the cache
    folder for one of theirs with renameat2 while fresh processes load."""
    _need_root()
    key = _key(monkeypatch, tmp_path / "private")
    base = _world_folder()
    try:
        marker = base / "marker"
        library = base / "planted.so"
        library.write_bytes(_planted(tmp_path, marker))
        parent = base / "parent"
        parent.mkdir()
        os.chown(parent, OTHER, OTHER)    # theirs: they may rename what is in it
        root = parent / "cache"
        env = dict(os.environ, MULTIBODY_CACHE_DIR=str(root))
        warm = subprocess.run([sys.executable, "-c", textwrap.dedent(VICTIM), "0"], env=env,
                              capture_output=True, text=True, timeout=300)
        assert warm.returncode == 0, warm.stderr
        assert stat.S_IMODE(root.stat().st_mode) == 0o700 and root.stat().st_uid == 0
        assert as_other(_plant, parent / "evil", key, library) == 0, "the other user failed"

        stop, count = base / "stop", base / "count"
        count.touch()
        os.chown(count, OTHER, OTHER)
        swapper = as_other(_swap, parent, stop, 60, count, wait=False)
        try:
            counts = []
            for _ in range(2):
                victim = subprocess.run([sys.executable, "-c", textwrap.dedent(VICTIM), "2"],
                                        env=env, capture_output=True, text=True, timeout=120)
                assert not marker.exists(), "the planted library ran as us"
                assert victim.returncode == 0, victim.stderr
                counts.append(tuple(map(int, victim.stdout.split())))
        finally:
            stop.touch()
            assert wait_for(swapper, 30) == 0
        assert int(count.read_text()) > 0
        assert sum(loads for loads, _, _ in counts) > 0
        assert not marker.exists()
    finally:
        shutil.rmtree(base)


def test_while_the_root_is_swapped_an_entry_read_there_is_not_loaded(tmp_path, monkeypatch):
    """Deterministically: the path of the root leads to another user's folder
    right after the root was checked; what is loaded comes from the checked one."""
    _need_root()
    key = _key(monkeypatch, tmp_path / "private")
    marker = tmp_path / "marker"
    data = _planted(tmp_path, marker)
    root = tmp_path / "cache"
    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(root))
    eom = mass_spring_damper().equations
    CEngine(eom, {})                       # the genuine entry
    evil = tmp_path / "evil"
    entry = evil / key[:2] / key
    entry.mkdir(parents=True)
    (entry / "model.so").write_bytes(data)
    (entry / "manifest.json").write_text(json.dumps(
        {"key": key, "size": len(data), "sha256": hashlib.sha256(data).hexdigest()}))
    for path in (evil, *evil.rglob("*")):
        os.chown(path, OTHER, OTHER)
    real_open_root = cache._open_root

    def swapped_after_the_check(*args, **kwargs):
        folder = real_open_root(*args, **kwargs)
        if evil.exists():         # once
            os.rename(root, tmp_path / "away")
            os.rename(evil, root)
        return folder

    monkeypatch.setattr(cache, "_open_root", swapped_after_the_check)
    engine = CEngine(eom, {})
    assert not marker.exists(), "the library under the swapped path ran"
    _works(engine)
