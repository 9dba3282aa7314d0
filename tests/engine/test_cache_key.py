"""No stale library (issue 18, item 3): the key covers what shapes the code.

The truths are closed forms: ``m x'' = -a x`` from ``x = 1`` at rest is
``x(t) = cos(sqrt(a/m) t)``, whatever computes the force ``a x``.
"""

import hashlib
import json
import os
import subprocess
import sys
import textwrap
import types

import numpy as np
import pytest
import sympy as sm
from sympy.utilities.lambdify import implemented_function

from multibody.codegen import cache, fingerprint
from multibody.codegen.c_engine import CEngine
from multibody.codegen.compile import Compiler, find_compiler
from multibody.errors import InputError
from multibody.models import mass_spring_damper

# The oscillator with the force law force(x), and a Function subclass that
# prints itself (its own _ccode) with a constant it reads from its closure.
MODEL = textwrap.dedent('''
    import numpy as np, sympy as sm, sympy.physics.mechanics as me
    from multibody import System

    def oscillator(force, **options):
        x, v = me.dynamicsymbols("x v")
        m = sm.symbols("m", positive=True)
        N = me.ReferenceFrame("N")
        O = me.Point("O")
        O.set_vel(N, 0)
        P = O.locatenew("P", x * N.x)
        P.set_vel(N, v * N.x)
        kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        kane.kanes_equations([me.Particle("mass", P, m)], [(P, -force(x) * N.x)])
        return System(kane, constants={m: 1.0}, initial_conditions={x: 1.0, v: 0.0},
                      times=np.linspace(0.0, 10.0, 11), **options)

    def spring(a):
        class g(sm.Function):
            def _ccode(self, printer):
                return f"{a}.0 * ({printer._print(self.args[0])})"
        return g
''')
namespace: dict = {"__name__": "__main__"}   # as in the fresh processes below
exec(MODEL, namespace)
oscillator, spring = namespace["oscillator"], namespace["spring"]


def _exact(a, t=10.0):
    return np.cos(np.sqrt(a) * t)


@pytest.fixture
def private_cache(tmp_path, monkeypatch):
    if find_compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(tmp_path / "cache"))
    # The optimized library first (these tests look at its entry; the quick
    # library and the background build: test_staged.py).
    monkeypatch.setenv("MULTIBODY_QUICK", "0")
    return tmp_path / "cache"


def test_a_function_that_prints_itself_is_keyed_by_what_it_prints(private_cache):
    """Two classes named g, printing 2 x and 3 x, in one process."""
    for a in (2, 3):
        x = oscillator(spring(a), backend="c").integrate()[-1, 0]
        np.testing.assert_allclose(x, _exact(a), atol=1e-5)


def test_a_function_that_prints_itself_is_keyed_by_what_it_prints_across_processes(
        private_cache):
    script = MODEL + textwrap.dedent('''
        import sys
        print(oscillator(spring(int(sys.argv[1])), backend="c").integrate()[-1, 0])
    ''')
    env = dict(os.environ, MULTIBODY_CACHE_DIR=str(private_cache))
    for a in (2, 3):
        done = subprocess.run([sys.executable, "-c", script, str(a)], env=env,
                              capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        np.testing.assert_allclose(float(done.stdout.split()[-1]), _exact(a), atol=1e-5)


def _key(eom, compiler=None, expressions=None):
    """The engine's cache key, computed as CEngine does, without building anything."""
    return CEngine._fingerprint(types.SimpleNamespace(
        equations=eom, expressions=expressions or {}, _key_parts=None,
        compiler=compiler or find_compiler()))


def test_an_edit_anywhere_in_the_package_changes_the_key(private_cache, monkeypatch):
    """codegen/engine.py (not among the files once hashed) edited: a new key.

    (Its digest is kept in the cache under its size and mtime: the edit
    changes those, as any edit does.)
    """
    eom = mass_spring_damper().equations
    fingerprint.package_digest.cache_clear()
    before = _key(eom)
    assert (private_cache / "sources.json").is_file()   # the next digest comes from it
    fingerprint.package_digest.cache_clear()
    assert _key(eom) == before
    real = fingerprint._package_files

    def edited():
        for name, (size, mtime), read in real():
            if name == "codegen/engine.py":
                yield name, (size + 10, mtime + 1), lambda read=read: read() + b"\n# edited\n"
            else:
                yield name, (size, mtime), read

    monkeypatch.setattr(fingerprint, "_package_files", edited)
    fingerprint.package_digest.cache_clear()
    try:
        assert _key(eom) != before
    finally:
        monkeypatch.undo()
        fingerprint.package_digest.cache_clear()
    assert _key(eom) == before


def test_the_compiler_and_its_flags_are_in_the_key(private_cache):
    eom = mass_spring_damper().equations
    cc = find_compiler()
    keys = {_key(eom, cc),
            _key(eom, Compiler(cc.path, cc.version, (*cc.flags, "-ffast-math"))),
            _key(eom, Compiler(cc.path, cc.version + " (patched)", cc.flags)),
            _key(eom, Compiler(cc.path + "-13", cc.version, cc.flags))}
    assert len(keys) == 4
    parts = ["x"]
    assert (fingerprint.cache_key("model", parts, cc)
            == fingerprint.cache_key("model", parts, cc, flags=cc.flags))
    assert (fingerprint.cache_key("model", parts, cc)
            != fingerprint.cache_key("model", parts, cc, flags=("-O0",)))


def _entry(key):
    return cache.entry_dir(key)


def _replace_library(entry, data):
    """Put ``data`` in the entry as its library (a new file), with a manifest that matches."""
    (entry / "new.so").write_bytes(data)
    os.replace(entry / "new.so", entry / cache.LIBRARY)
    manifest = json.loads((entry / "manifest.json").read_text())
    manifest.update(size=len(data), sha256=hashlib.sha256(data).hexdigest())
    (entry / "manifest.json").write_text(json.dumps(manifest))


def _fresh(script, cache_dir):
    """Run MODEL + ``script`` in a fresh process (its dynamic loader has loaded nothing)."""
    env = dict(os.environ, MULTIBODY_CACHE_DIR=str(cache_dir))
    done = subprocess.run([sys.executable, "-c", MODEL + textwrap.dedent(script)], env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout.split()


def test_a_library_carries_its_key_and_another_is_rebuilt(private_cache):
    """A library under the key of another model (a stale or swapped file whose
    manifest matches) is noticed after loading, moved aside and rebuilt."""
    two, three = oscillator(spring(2), backend="c"), oscillator(spring(3), backend="c")
    two.integrate()
    three.integrate()
    key_two, key_three = _key(two.equations), _key(three.equations)
    assert key_two != key_three and _entry(key_three).is_dir()
    _replace_library(_entry(key_three), (_entry(key_two) / cache.LIBRARY).read_bytes())
    x = _fresh("print(oscillator(spring(3), backend='c').integrate()[-1, 0])", private_cache)
    np.testing.assert_allclose(float(x[-1]), _exact(3), atol=1e-5)
    assert ((_entry(key_three) / cache.LIBRARY).read_bytes()
            != (_entry(key_two) / cache.LIBRARY).read_bytes())


def test_a_library_that_does_not_load_is_moved_aside_and_rebuilt(private_cache):
    eom = mass_spring_damper().equations
    CEngine(eom, {})
    entry = _entry(_key(eom))
    _replace_library(entry, b"\x7fELF but not a library")
    out = _fresh("""
        import numpy as np
        from multibody.codegen.c_engine import CEngine
        from multibody.models import mass_spring_damper
        engine = CEngine(mass_spring_damper().equations, {})
        print(*engine.rhs(0.0, np.array([1.0, 0.0]), np.array([0.0, 4.0, 1.0]), np.zeros(1)))
    """, private_cache)
    np.testing.assert_allclose([float(v) for v in out], [0.0, -4.0])
    assert (entry / cache.LIBRARY).stat().st_size > 1000


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_an_implemented_function_is_called(private_cache, backend, recwarn):
    """implemented_function(f, lambda x: 2 x) is the force law, not an input left at 0."""
    f = implemented_function("f", lambda x: 2.0 * x)
    system = oscillator(f, backend=backend)
    x = system.integrate()[-1, 0]
    np.testing.assert_allclose(x, _exact(2), atol=1e-5)
    assert not [w for w in recwarn if "no value for the specified" in str(w.message)]


def test_an_implemented_function_given_a_value_takes_that_value(private_cache):
    f = implemented_function("f", lambda x: 2.0 * x)
    system = oscillator(f, backend="c")
    (symbol,) = system.equations.specifieds
    system.specifieds[symbol] = lambda x, t: 3.0 * x[0]     # the user's word wins
    np.testing.assert_allclose(system.integrate()[-1, 0], _exact(3), atol=1e-5)


def test_an_implemented_function_of_a_constant_is_refused_clearly(private_cache):
    k = sm.symbols("k")
    f = implemented_function("f", lambda x: 2.0 * x)
    system = oscillator(lambda x: f(k * x), backend="c")
    system.constants[k] = 1.0
    with pytest.raises(InputError,
                       match=r"f\(k\*x\(t\)\) is an implemented_function whose arguments use k:"):
        system.integrate()
