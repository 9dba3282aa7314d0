"""Code generation details: hoisting, fingerprints, non-symmetric mass matrices."""

import os
import subprocess
import sys
import textwrap

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from multibody.codegen.c_engine import CEngine
from multibody.codegen.c_printer import model_source
from multibody.codegen.hoist import hoist_constants
from multibody.codegen.numpy_engine import NumpyEngine
from multibody.equations import EquationsOfMotion, equations_of_motion
from multibody.models import n_link_pendulum_on_cart
from multibody.models.n_link_pendulum_on_cart import derive as derive_n_link


def formed_n_link(n, **options):
    """The n-link pendulum's equations formed by SymPy (the expanded sums hoisting is for)."""
    return equations_of_motion(derive_n_link(n, formed=True, **options).kane)


def test_hoisted_expressions_have_the_same_values():
    eom = formed_n_link(3, joint_torques=True)
    flat = eom.plain()
    plain = eom.plain_symbols
    varying = set(plain["x"]) | set(plain["r"]) | {plain["t"]}
    hoisted, constants = hoist_constants(flat, varying)
    assert constants and all(not (e.free_symbols & varying) for e in constants.values())
    rng = np.random.default_rng(6)
    values = {s: rng.normal() for s in plain["x"] + plain["p"] + plain["r"] + [plain["t"]]}
    k = {s: e.xreplace(values) for s, e in constants.items()}
    for before, after in zip(flat, hoisted):
        assert abs(float(before.xreplace(values)) - float(after.xreplace(k).xreplace(values))) \
            < 1e-12


def test_large_functions_are_split(monkeypatch):
    from multibody.codegen import c_printer

    monkeypatch.setattr(c_printer, "_LOCALS_LIMIT", 5)
    monkeypatch.setattr(c_printer, "_CHUNK", 7)
    eom = formed_n_link(2)
    source = model_source(eom, NumpyEngine(eom, {}).plain_expressions())
    assert "static void mb_eval_1(" in source and "double c[" in source


KEY = textwrap.dedent("""
    from multibody.codegen.c_engine import CEngine
    from multibody.models import n_link_pendulum_on_cart
    print(CEngine(n_link_pendulum_on_cart(2, joint_torques=True).equations, {})._key)
""")


def test_cache_key_is_the_same_in_every_process():
    keys = set()
    for seed in ("1", "2"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        done = subprocess.run([sys.executable, "-c", KEY], env=env, capture_output=True,
                              text=True, check=True)
        keys.add(done.stdout.strip())
    assert len(keys) == 1


def test_non_symmetric_mass_matrix():
    q1, q2, u1, u2 = me.dynamicsymbols("q1 q2 u1 u2")
    a, b = sm.symbols("a b")
    eom = EquationsOfMotion((q1, q2), (u1, u2), sm.Matrix([u1 + q2, u2]),
                            sm.Matrix([[1 + sm.cos(q1)**2, a], [b * sm.sin(q2), 2]]),
                            sm.Matrix([-q1 + u2, -sm.sin(q2) * u1]))
    c, numpy = CEngine(eom, {}), NumpyEngine(eom, {})
    assert "#define MB_SYMMETRIC 0" in c.library_path.with_name("model.c").read_text()
    rng = np.random.default_rng(7)
    for _ in range(5):
        x, p = rng.normal(size=4), rng.uniform(0.1, 0.5, size=2)
        np.testing.assert_allclose(c.rhs(0, x, p, np.zeros(0)), numpy.rhs(0, x, p, np.zeros(0)),
                                   rtol=1e-12, atol=1e-14)


def test_lagrange_with_multipliers():
    """An augmented, indefinite M over [u', lambda]: LU, and only u' is returned."""
    from multibody.equations import equations_of_motion

    x, y = me.dynamicsymbols("x y")
    m, g, l = sm.symbols("m g l")
    N = me.ReferenceFrame("N")
    P = me.Point("P")
    P.set_vel(N, x.diff() * N.x + y.diff() * N.y)
    particle = me.Particle("p", P, m)
    particle.potential_energy = m * g * y
    lagrange = me.LagrangesMethod(me.Lagrangian(N, particle), [x, y],
                                  hol_coneqs=[x**2 + y**2 - l**2])
    lagrange.form_lagranges_equations()
    eom = equations_of_motion(lagrange)
    assert eom.n_extra == 1
    c, numpy = CEngine(eom, {}), NumpyEngine(eom, {})
    p = np.array([{"g": 9.81, "l": 1.0, "m": 2.0}[str(s)] for s in eom.constants])
    angle = 0.3
    state = np.array([np.sin(angle), -np.cos(angle), 0.5 * np.cos(angle), 0.5 * np.sin(angle)])
    np.testing.assert_allclose(c.rhs(0, state, p, np.zeros(0)),
                               numpy.rhs(0, state, p, np.zeros(0)), rtol=1e-12, atol=1e-13)


def test_cache_key_covers_the_python_generator(monkeypatch):
    """Editing the generator (without bumping GENERATOR_VERSION) changes the key."""
    from multibody.codegen import c_engine, fingerprint

    names = {name for name, _, _ in fingerprint._package_files()}
    assert {"codegen/c_printer.py", "codegen/program_c.py", "codegen/hoist.py",
            "codegen/c_engine.py", "codegen/compile.py", "codegen/engine.py",
            "codegen/solve.c", "integrators/loop.c"} <= names
    eom = n_link_pendulum_on_cart(1).equations
    before = CEngine(eom, {})._key
    monkeypatch.setattr(c_engine, "_generator_digest", lambda: "an edited hoist.py")
    assert CEngine(eom, {})._key != before
