"""A first result from a quick library, the optimized one swapped in when ready.

Issue 17, item 5.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from other_user import OTHER, as_other

from multibody.codegen import cache, staged
from multibody.codegen import compile as compile_module
from multibody.codegen.c_engine import CEngine
from multibody.codegen.compile import QUICK_FLAGS, find_compiler, quick_compiler
from multibody.models import mass_spring_damper, multidof_holonomic

SRC = Path(__file__).resolve().parents[2] / "src"


@pytest.fixture
def fresh_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("MULTIBODY_QUICK", raising=False)
    return tmp_path


@pytest.fixture
def gate(monkeypatch):
    """No switch to the optimized library before ``gate.set()``: the quick one is surely in use."""
    opened = threading.Event()
    real = staged.StagedLibrary._finish

    def held(self, worker):
        opened.wait(300)
        real(self, worker)
    monkeypatch.setattr(staged.StagedLibrary, "_finish", held)
    yield opened
    opened.set()


def _oscillator_truth(system, states):
    """x'' + (c/m) x' + (k/m) x = 0 from x(0) = 1, v(0) = 0, solved by hand (underdamped)."""
    c, k, m = 0.5, 4.0, 1.0
    t = system.times
    sigma, omega = c / (2 * m), np.sqrt(k / m - (c / (2 * m)) ** 2)
    x = np.exp(-sigma * t) * (np.cos(omega * t) + sigma / omega * np.sin(omega * t))
    return np.abs(states[:, 0] - x).max()


def test_first_result_comes_from_the_quick_library_then_the_optimized_one(fresh_cache, gate):
    system = mass_spring_damper(c=0.5, k=4.0)
    system.times = np.linspace(0.0, 10.0, 201)
    first = system.integrate(rtol=1e-10, atol=1e-12)
    engine = next(iter(system._engines.values()))
    assert not engine.optimized                       # the quick library answered
    quick_entry = engine.library_path.parent
    gate.set()
    assert engine.wait_optimized(timeout=300)
    assert engine.optimized and engine.library_path.parent != quick_entry
    assert engine.library_path.parent.name == engine._staged.key   # the -O2 entry
    again = system.integrate(rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(again, first)        # the same numbers, to the bit
    assert _oscillator_truth(system, first) < 1e-8     # and the right ones
    # A new System of the same model: the optimized library straight away.
    other = mass_spring_damper(c=0.5, k=4.0)
    other.times = system.times
    np.testing.assert_array_equal(other.integrate(rtol=1e-10, atol=1e-12), first)
    assert next(iter(other._engines.values())).optimized


def test_seed_with_inputs_agrees_between_quick_and_optimized(fresh_cache, gate, seed_reference):
    system = multidof_holonomic()
    system.times = np.linspace(0.0, 5.0, 101)
    first = system.integrate(method="DOP853", rtol=1e-12, atol=1e-12)
    engine = next(iter(system._engines.values()))
    assert not engine.optimized
    gate.set()
    assert engine.wait_optimized(timeout=300)
    again = system.integrate(method="DOP853", rtol=1e-12, atol=1e-12)
    scale = np.abs(first).max()
    assert np.abs(again - first).max() <= 1e-12 * scale
    np.testing.assert_allclose(first, seed_reference, atol=1e-9 * scale)


def test_quick_off_builds_the_optimized_library_first(fresh_cache, monkeypatch):
    monkeypatch.setenv("MULTIBODY_QUICK", "0")
    engine = CEngine(mass_spring_damper().equations, {})
    assert engine.optimized and engine.wait_optimized(timeout=0)


def test_without_tcc_the_quick_library_is_gcc_at_O0(fresh_cache, gate, monkeypatch):
    real_which = shutil.which
    monkeypatch.setattr(compile_module.shutil, "which",
                        lambda name: None if name == "tcc" else real_which(name))
    gcc = find_compiler()
    quick = quick_compiler(gcc)
    assert quick.path == gcc.path and quick.flags == QUICK_FLAGS
    system = mass_spring_damper(c=0.5, k=4.0)
    system.times = np.linspace(0.0, 10.0, 201)
    states = system.integrate(rtol=1e-10, atol=1e-12)
    assert not next(iter(system._engines.values())).optimized
    assert _oscillator_truth(system, states) < 1e-8


def test_radau_on_a_quick_library_without_it_waits_for_the_optimized_one(fresh_cache):
    if shutil.which("tcc") is None:
        pytest.skip("tcc is not installed: the quick library (gcc -O0) has Radau")
    system = mass_spring_damper(c=0.5, k=4.0)
    system.times = np.linspace(0.0, 10.0, 201)
    # A callback (a branch on t cannot be traced into an expression): Radau then
    # runs in the model library itself, which tcc builds without Radau.
    system.specifieds = {"F": lambda x, t: 0.0 if t < 1e9 else 1.0}
    states = system.integrate(method="Radau", rtol=1e-10, atol=1e-12)
    engine = next(iter(system._engines.values()))
    assert engine.expressions == {} and engine.optimized
    assert _oscillator_truth(system, states) < 1e-7


def test_workers_get_the_optimized_library(fresh_cache, gate):
    engine = CEngine(mass_spring_damper().equations, {})
    assert not engine.optimized
    gate.set()
    binary = engine.binary()           # waits for the optimized library: that is what goes
    assert binary.key == engine._staged.key and engine.optimized
    assert binary.data == engine.library_path.read_bytes()


def _in_fork(engine, results):
    results.put((engine.wait_optimized(), engine.optimized,
                 engine.rhs(0.0, np.array([1.0, 0.0]), np.array([0.0, 4.0, 1.0]),
                            np.zeros(1)).tolist()))


def test_a_forked_process_builds_the_optimized_library_itself(fresh_cache, gate):
    engine = CEngine(mass_spring_damper().equations, {})
    context = multiprocessing.get_context("fork")
    results = context.Queue()
    child = context.Process(target=_in_fork, args=(engine, results))
    child.start()                      # the parent's background build is still held
    waited, optimized, rhs = results.get(timeout=300)
    child.join(60)
    assert waited and optimized and rhs == [0.0, -4.0]


_EXITING = """
import numpy as np
from multibody.models import mass_spring_damper
system = mass_spring_damper()
system.integrate()
engine = next(iter(system._engines.values()))
print(engine.optimized, engine._staged.key)
"""


def test_exit_is_not_blocked_and_the_library_is_published_whole(fresh_cache):
    env = dict(os.environ, PYTHONPATH=str(SRC), MULTIBODY_CACHE_DIR=str(fresh_cache))
    done = subprocess.run([sys.executable, "-c", _EXITING], env=env, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    optimized, key = done.stdout.split()
    assert optimized == "False"        # it exited on the quick library, not waiting
    deadline = time.monotonic() + 300
    while cache.lookup(key, fresh_cache) is None and time.monotonic() < deadline:
        time.sleep(0.2)                # the background build goes on after the exit
    library = cache.lookup(key, fresh_cache)
    assert library is not None          # lookup checked it: ours, private, as its manifest says
    loaded = cache.load_library(key, None, root=fresh_cache)   # and it carries its key
    assert loaded is not None and cache.library_key(loaded[1]) == key
    assert json.loads((library.parent / "manifest.json").read_text())["key"] == key
    for _ in range(100):               # its temporary folder goes once it is published
        if not list(fresh_cache.glob(".tmp-*")):
            break
        time.sleep(0.1)
    assert not list(fresh_cache.glob(".tmp-*"))


def test_the_cache_key_names_the_compiler_and_its_flags(fresh_cache):
    engine = CEngine(mass_spring_damper().equations, {})
    gcc = engine.compiler
    keys = {engine._fingerprint(c) for c in
            (gcc, compile_module.Compiler(gcc.path, gcc.version, QUICK_FLAGS),
             compile_module.Compiler(gcc.path, gcc.version, ("-O1",)))}
    assert len(keys) == 3


def test_quick_and_optimized_libraries_agree_to_the_bit_on_the_seed(fresh_cache, monkeypatch):
    """Same operations in the same order: x**2 is printed (x*x), as GCC makes pow(x, 2) at -O2."""
    import multibody.integrators.simulation as simulation_module

    monkeypatch.setenv("MULTIBODY_QUICK", "0")
    gcc = find_compiler()
    compilers = [gcc, compile_module.Compiler(gcc.path, gcc.version, QUICK_FLAGS)]
    if shutil.which("tcc"):
        compilers.append(compile_module.Compiler(os.path.realpath(shutil.which("tcc")), "tcc", ()))
    system = multidof_holonomic()
    runs = []
    for compiler in compilers:
        monkeypatch.setattr(
            simulation_module, "build_engine",
            lambda eom, expressions, backend, c=compiler: CEngine(eom, expressions, c))
        system._engines.clear()
        runs.append(system.integrate(method="DOP853"))
    for states in runs[1:]:
        np.testing.assert_array_equal(states, runs[0])


def test_the_stiff_methods_library_is_staged_too(fresh_cache, gate):
    system = mass_spring_damper(c=0.5, k=4.0)
    system.times = np.linspace(0.0, 10.0, 201)
    first = system.integrate(method="Radau", rtol=1e-10, atol=1e-12)   # analytic Jacobian
    engine = next(iter(system._engines.values()))
    staged_jacobian = engine._jac_staged
    assert staged_jacobian is not None and not staged_jacobian.optimized   # gcc -O0 first
    assert "-O0" in QUICK_FLAGS and _oscillator_truth(system, first) < 1e-7
    gate.set()
    assert engine.wait_optimized(timeout=300) and staged_jacobian.optimized
    assert engine._jac_lib is staged_jacobian.lib       # the checked optimized one
    assert cache.library_key(engine._jac_lib) == staged_jacobian.key
    np.testing.assert_array_equal(system.integrate(method="Radau", rtol=1e-10, atol=1e-12),
                                  first)


# -- the background swap honours the cache's trust checks (issues 17 item 5 + 18 items 2, 3) --


PLANTED_C = r"""
#include <stdio.h>
__attribute__((constructor)) static void planted(void)
{
    FILE *f = fopen(MARKER, "w");
    if (f) { fputs("the planted library ran", f); fclose(f); }
}
void mb_dims(int *d) { (void)d; }
"""


def _planted_library(folder: Path, marker: Path, carried: str) -> bytes:
    """A library that writes ``marker`` when loaded and carries the key ``carried``."""
    source = folder / "planted.c"
    source.write_text(f'#define MARKER "{marker}"\n' + PLANTED_C + cache.key_source(carried))
    library = folder / "planted.so"
    subprocess.run([find_compiler().path, "-shared", "-fPIC", "-o", str(library), str(source)],
                   check=True)
    return library.read_bytes()


def _write_entry(entry: Path, key: str, data: bytes) -> None:
    """An entry for ``key``: folder 0700, model.so and a manifest that matches it."""
    os.makedirs(entry, mode=0o700)
    (entry / "model.so").write_bytes(data)
    (entry / "manifest.json").write_text(json.dumps(
        {"key": key, "size": len(data), "sha256": hashlib.sha256(data).hexdigest()}))
    for name in ("model.so", "manifest.json"):
        os.chmod(entry / name, 0o600)


def _replace_published(root: Path, key: str, planted: Path) -> None:
    """Once the worker has published ``key``, put the folder ``planted`` in its place."""
    deadline = time.monotonic() + 300
    while cache.lookup(key, root) is None and time.monotonic() < deadline:
        time.sleep(0.05)
    entry = root / key[:2] / key
    assert cache.lookup(key, root) == entry / "model.so", "the worker published nothing"
    shutil.rmtree(entry)
    os.rename(planted, entry)


def _rhs_works(engine):
    np.testing.assert_allclose(
        engine.rhs(0.0, np.array([1.0, 0.0]), np.array([0.0, 4.0, 1.0]), np.zeros(1)),
        [0.0, -4.0])


def test_an_optimized_library_planted_by_another_user_is_never_swapped_in(fresh_cache, gate):
    """While the quick library is in use, another user's entry takes the optimized key.

    It matches its manifest and carries the right key: only the owner check
    stands between it and the swap-in, which must refuse it (its constructor
    would write the marker), keep the quick library, and build a good one on
    wait_optimized().
    """
    if not hasattr(os, "geteuid") or os.geteuid() != 0:
        pytest.skip("needs root: the other user's part runs as user id 65534")
    engine = CEngine(mass_spring_damper().equations, {})
    assert not engine.optimized
    key = engine._staged.key
    base = Path(tempfile.mkdtemp(prefix="mb-staged-"))   # reachable by user 65534
    try:
        os.chmod(base, 0o755)
        stage = base / "stage"                           # and writable by it
        stage.mkdir()
        os.chown(stage, OTHER, OTHER)
        marker = base / "marker"
        data = _planted_library(base, marker, key)
        assert as_other(_write_entry, stage / key, key, data) == 0
        assert (stage / key / "model.so").stat().st_uid == OTHER
        _replace_published(fresh_cache, key, stage / key)
        _refused_then_rebuilt(engine, key, marker, fresh_cache, gate)
    finally:
        shutil.rmtree(base, ignore_errors=True)


def _refused_then_rebuilt(engine, key, marker, root, gate):
    """The held background thread looks at the planted entry: refused, then built here."""
    gate.set()                                     # the background thread looks now
    assert engine._staged._done.wait(300)
    assert not marker.exists(), "the planted library was loaded"
    assert not engine.optimized and engine._lib is engine._staged.lib
    assert cache.library_key(engine._lib) != key   # still the quick library
    entry = root / key[:2] / key
    assert not entry.exists() or entry.stat().st_uid == os.getuid()   # moved aside
    _rhs_works(engine)
    # Waiting builds the optimized library here, from the quick one's checked sources.
    assert engine.wait_optimized() and engine.optimized
    assert not marker.exists()
    assert cache.library_key(engine._lib) == key
    assert (entry / "model.so").stat().st_uid == os.getuid()
    _rhs_works(engine)


def test_an_optimized_library_carrying_another_key_is_never_swapped_in(fresh_cache, gate,
                                                                        tmp_path):
    """Ours and private, matching its manifest, but built for another key: refused too."""
    engine = CEngine(mass_spring_damper().equations, {})
    assert not engine.optimized
    key = engine._staged.key
    other_key = "0" * 64
    work = tmp_path / "work"
    work.mkdir()
    data = _planted_library(work, work / "marker", other_key)
    _write_entry(work / "planted", key, data)
    _replace_published(fresh_cache, key, work / "planted")

    gate.set()
    assert engine._staged._done.wait(300)
    assert not engine.optimized and engine._lib is engine._staged.lib
    assert cache.library_key(engine._lib) not in (key, other_key)
    assert cache.lookup(key, fresh_cache) is None      # moved aside after the key check
    _rhs_works(engine)
    assert engine.wait_optimized() and engine.optimized
    assert cache.library_key(engine._lib) == key
    _rhs_works(engine)
