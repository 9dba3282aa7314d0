"""The on-disk cache: concurrent builds, corrupt entries, killed builds, warm starts."""

import json
import os
import stat
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from multibody.codegen import c_engine, cache
from multibody.codegen.c_engine import CEngine
from multibody.models import mass_spring_damper

# Builds a model in a fresh process and prints its library's path.
BUILD = textwrap.dedent("""
    import numpy as np
    from multibody.codegen.c_engine import CEngine
    from multibody.models import mass_spring_damper
    engine = CEngine(mass_spring_damper().equations, {})
    x = engine.rhs(0.0, np.array([1.0, 0.0]), np.array([0.0, 4.0, 1.0]), np.zeros(1))
    assert np.allclose(x, [0.0, -4.0]), x
    print(engine.library_path)
""")


def _run(env_cache, *, wait=True):
    # The optimized library built first, as the tests of the cache expect (the quick
    # library and the background build: test_staged.py).
    env = dict(os.environ, MULTIBODY_CACHE_DIR=str(env_cache), MULTIBODY_QUICK="0")
    process = subprocess.Popen([sys.executable, "-c", BUILD], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    return process.communicate() + (process.returncode,) if wait else process


def _entries(root):
    return [p for p in root.glob("*/*") if p.is_dir() and not p.parent.name.startswith(".")
            and not p.name.startswith(".")]


def _is_valid(entry):
    """Whether the entry folder ``entry`` is complete and checks out."""
    with cache._open_root(entry.parent.parent) as top:
        found = cache._open_entry(top, entry.name)
    if found is None:
        return False
    found.close()
    return True


def test_two_processes_build_the_same_model(tmp_path):
    processes = [_run(tmp_path, wait=False) for _ in range(2)]
    outputs = [p.communicate() + (p.returncode,) for p in processes]
    for _out, err, code in outputs:
        assert code == 0, err
    assert outputs[0][0] == outputs[1][0]
    entries = _entries(tmp_path)
    assert len(entries) == 1
    assert _is_valid(entries[0])
    assert not list(tmp_path.glob(".tmp-*"))


def test_truncated_library_is_rebuilt(tmp_path):
    out, err, code = _run(tmp_path)
    assert code == 0, err
    library = tmp_path / out.strip().split(str(tmp_path) + "/", 1)[1]
    size = library.stat().st_size
    with open(library, "r+b") as stream:
        stream.truncate(size // 3)
    out2, err2, code2 = _run(tmp_path)
    assert code2 == 0, err2
    assert out2 == out
    assert library.stat().st_size == size
    assert _is_valid(library.parent)


def test_cache_folder_is_private(tmp_path, monkeypatch):
    root = tmp_path / "new" / "cache"
    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(root))
    assert cache.cache_root() == root
    assert stat.S_IMODE(root.stat().st_mode) == 0o700


def test_default_location_follows_xdg(tmp_path, monkeypatch):
    monkeypatch.delenv("MULTIBODY_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cache.cache_root() == tmp_path / "multibody"


def _writer(content):
    def build(folder):
        (folder / cache.LIBRARY).write_bytes(content)
    return build


def test_bad_manifest_is_rebuilt_and_failed_build_leaves_nothing(tmp_path):
    key = "cd" * 32
    path = cache.load_or_build(key, _writer(b"one"), root=tmp_path)
    (path.parent / "manifest.json").write_text("{not json")
    path = cache.load_or_build(key, _writer(b"two"), root=tmp_path)
    assert path.read_bytes() == b"two"
    manifest = json.loads((path.parent / "manifest.json").read_text())
    assert manifest["size"] == 3 and manifest["key"] == key

    def failing(folder):
        (folder / cache.LIBRARY).write_bytes(b"half")
        raise RuntimeError("killed")

    with pytest.raises(RuntimeError):
        cache.load_or_build("ef" * 32, failing, root=tmp_path)
    assert not (tmp_path / "ef" / ("ef" * 32)).exists()
    assert not list(tmp_path.glob(".tmp-*"))


def test_stale_temporary_folders_are_swept(tmp_path):
    stale = tmp_path / ".tmp-killed"
    stale.mkdir()
    (stale / cache.LIBRARY).write_bytes(b"half")
    old = time.time() - 3 * 24 * 3600
    os.utime(stale, (old, old))
    cache.load_or_build("12" * 32, _writer(b"x"), root=tmp_path)
    assert not stale.exists()


def test_warm_cache_does_not_generate_code(monkeypatch):
    eom = mass_spring_damper().equations
    CEngine(eom, {})  # warm the session cache

    def forbidden(*args, **kwargs):
        raise AssertionError("code generation on a warm cache")

    monkeypatch.setattr(c_engine, "model_source", forbidden)
    engine = CEngine(eom, {})
    np.testing.assert_allclose(
        engine.rhs(0.0, np.array([1.0, 0.0]), np.array([0.0, 4.0, 1.0]), np.zeros(1)),
        [0.0, -4.0])


def test_simultaneous_builds_both_succeed(tmp_path):
    """Both builders are inside build() at once (a barrier), then both publish."""
    import threading

    barrier = threading.Barrier(2, timeout=10)
    results, errors = [], []

    def build(folder):
        barrier.wait()
        (folder / cache.LIBRARY).write_bytes(b"same content")

    def worker():
        try:
            results.append(cache.load_or_build("99" * 32, build, root=tmp_path))
        except BaseException as error:
            errors.append(error)

    threads = [threading.Thread(target=worker) for _ in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors and len(results) == 2 and results[0] == results[1]
    assert len(_entries(tmp_path)) == 1 and not list(tmp_path.glob(".tmp-*"))


def test_group_writable_cache_folder_of_ours_is_made_private(tmp_path, monkeypatch):
    root = tmp_path / "shared"
    root.mkdir()
    os.chmod(root, 0o777)
    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(root))
    assert cache.cache_root() == root.resolve()
    assert stat.S_IMODE(root.stat().st_mode) == 0o700


def test_what_a_cache_folder_open_to_others_held_is_not_trusted(tmp_path, monkeypatch):
    """Anyone could have put entries there: they go, other files stay."""
    root = tmp_path / "shared"
    key = "ab" * 32
    cache.load_or_build(key, _writer(b"planted?"), root=root)
    (root / "notes.txt").write_text("not the cache's")
    os.chmod(root, 0o2775)
    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(root))
    cache.cache_root()
    assert stat.S_IMODE(root.stat().st_mode) == 0o700
    assert sorted(p.name for p in root.iterdir()) == ["notes.txt"]
    assert cache.load_or_build(key, _writer(b"ours"), root=root).read_bytes() == b"ours"


def test_cache_folder_of_another_user_is_refused(tmp_path, monkeypatch):
    root = tmp_path / "theirs"
    root.mkdir(mode=0o700)
    link = tmp_path / "link"
    link.symlink_to(root)  # the check is on the folder the link leads to
    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(link))
    # Pretend to be someone else rather than chown (which needs root).
    monkeypatch.setattr(cache.os, "getuid", lambda: root.stat().st_uid + 1)
    with pytest.raises(cache.UnsafeCacheError, match=r"theirs.*MULTIBODY_CACHE_DIR"):
        cache.cache_root()
    with pytest.raises(cache.UnsafeCacheError):
        cache.load_or_build("ab" * 32, _writer(b"x"), root=root)
    assert not list(root.iterdir())  # nothing built or loaded there


def test_replacing_a_corrupt_entry_never_removes_a_good_one(tmp_path, monkeypatch):
    """Two builders find the same corrupt entry; A is held up right after it
    judged the entry corrupt, while B replaces it with a good one. A must not
    then move B's good entry aside (a reader of B's path would fail to load
    it): whichever entry is published first stays."""
    import threading

    key = "77" * 32
    path = cache.load_or_build(key, _writer(b"E0"), root=tmp_path)
    path.write_bytes(b"corrupted")  # no longer matches its manifest
    b_done = threading.Event()
    a_built = threading.Event()
    a_judged = threading.Event()
    valid = cache._valid

    def checked(*args):
        result = valid(*args)
        if (threading.current_thread().name == "A" and a_built.is_set()
                and not result and not b_done.is_set()):
            a_judged.set()
            # Holding the lock (fixed code) B cannot finish: give up after a while.
            b_done.wait(timeout=2)
        return result

    monkeypatch.setattr(cache, "_valid", checked)
    seen, errors = {}, []

    def worker(content):
        def build(folder):
            (folder / cache.LIBRARY).write_bytes(content)
            if threading.current_thread().name == "A":
                a_built.set()
            else:
                a_judged.wait(timeout=5)  # B builds once A judged the entry corrupt
        try:
            library = cache.load_or_build(key, build, root=tmp_path)
            seen[threading.current_thread().name] = library.read_bytes()
        except BaseException as error:
            errors.append(error)
        finally:
            if threading.current_thread().name == "B":
                b_done.set()

    threads = [threading.Thread(target=worker, args=(c,), name=n) for n, c in
               (("A", b"A"), ("B", b"B"))]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors
    final = path.read_bytes()
    assert seen["A"] == seen["B"] == final and final in (b"A", b"B")
    assert _is_valid(path.parent)


def test_engine_retries_once_when_loading_fails(monkeypatch):
    eom = mass_spring_damper().equations
    assert CEngine(eom, {}).wait_optimized()  # warm: the optimized library is cached
    real, calls = c_engine._load, []

    def flaky(path):
        calls.append(path)
        if len(calls) == 1:
            raise OSError("the entry vanished under us")
        return real(path)

    monkeypatch.setattr(c_engine, "_load", flaky)
    engine = CEngine(eom, {})
    assert len(calls) == 2
    np.testing.assert_allclose(
        engine.rhs(0.0, np.array([1.0, 0.0]), np.array([0.0, 4.0, 1.0]), np.zeros(1)),
        [0.0, -4.0])


def test_shared_sticky_folder_is_refused_not_chmodded(tmp_path, monkeypatch):
    """Like /tmp (ours when running as root): its mode must never be changed."""
    root = tmp_path / "like-tmp"
    root.mkdir()
    os.chmod(root, 0o1777)
    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(root))
    with pytest.raises(cache.UnsafeCacheError, match="shared folder"):
        cache.cache_root()
    assert stat.S_IMODE(root.stat().st_mode) == 0o1777


def _fake(size):
    def build(folder):
        (folder / cache.LIBRARY).write_bytes(b"x" * size)
    return build


def test_size_cap_removes_the_least_recently_used(tmp_path, monkeypatch):
    monkeypatch.setenv("MULTIBODY_CACHE_SIZE", "25K")
    keys = [f"{i:02d}" * 32 for i in range(4)]
    for key in keys[:2]:
        cache.load_or_build(key, _fake(10_000), root=tmp_path)
    os.utime(cache.entry_dir(keys[0], tmp_path) / "manifest.json", (1, 1))  # long unused
    os.utime(cache.entry_dir(keys[1], tmp_path) / "manifest.json", (2, 2))
    cache.load_or_build(keys[0], _fake(10_000), root=tmp_path)   # a load marks it used
    cache.load_or_build(keys[2], _fake(10_000), root=tmp_path)   # 30 kB > 25 kB
    left = {p.name for p in _entries(tmp_path)}
    assert left == {keys[0], keys[2]}, "the least recently used (keys[1]) goes first"
    info = cache.cache_info(tmp_path)
    assert info["entries"] == 2 and info["limit"] == 25 * 1024
    # A new entry bigger than the cap is kept (it is in use); all others go.
    cache.load_or_build(keys[3], _fake(30_000), root=tmp_path)
    assert {p.name for p in _entries(tmp_path)} == {keys[3]}


def test_cache_size_setting(monkeypatch):
    for text, limit in (("0", None), ("2G", 2 << 30), ("1.5MiB", 3 << 19), ("4096", 4096)):
        monkeypatch.setenv("MULTIBODY_CACHE_SIZE", text)
        assert cache.cache_limit() == limit
    for text in ("lots", "-5", "-1G", "nan", "inf", "1e999"):   # not "no cap", not a crash
        monkeypatch.setenv("MULTIBODY_CACHE_SIZE", text)
        with pytest.raises(ValueError, match="give a size such as 500M"):
            cache.cache_limit()


def test_clear_cache(tmp_path):
    for i in range(3):
        cache.load_or_build(f"{i:02d}" * 32, _fake(100), root=tmp_path)
    assert cache.clear_cache(tmp_path)[0] == 3 and not _entries(tmp_path)


def test_libraries_loaded_one_after_another_are_each_their_own(tmp_path):
    """Loaded through /proc/self/fd/N: the loader must never hand back an earlier
    library for a name it has seen (the same N, another file)."""
    from multibody.codegen.compile import find_compiler

    compiler = find_compiler()
    if compiler is None:
        pytest.skip("no C compiler")

    def builder(key, value):
        def build(folder):
            source = folder / "model.c"
            source.write_text(f"int value(void) {{ return {value}; }}\n" + cache.key_source(key))
            compiler.build(source, folder / cache.LIBRARY)
        return build

    keys = {f"{i:02x}" * 32: i for i in range(1, 4)}
    for _ in range(5):
        for key, value in keys.items():
            _, lib = cache.load_library(key, builder(key, value), root=tmp_path)
            assert lib.value() == value
    if cache._PROC_FD:
        assert len(cache._NAME_OF_FILE) >= 3 and all(
            len(name) < 40 for name in cache._NAME_OF_FILE.values())
