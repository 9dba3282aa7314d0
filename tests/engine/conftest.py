"""Shared fixtures of the compiled-engine tests.

Every test compiles into a temporary cache folder (never the user's); most
share one per session so each model is compiled once.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody.models import multidof_holonomic
from multibody.models.multidof_holonomic import derive


@pytest.fixture(scope="session")
def session_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("multibody-cache")


@pytest.fixture(autouse=True)
def _cache_env(session_cache, monkeypatch):
    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(session_cache))
    for name in ("MULTIBODY_CC", "MULTIBODY_DISABLE_C", "MULTIBODY_CFLAGS"):
        monkeypatch.delenv(name, raising=False)


@pytest.fixture(scope="session")
def seed_model():
    return derive()


@pytest.fixture(scope="session")
def seed_expressions(seed_model):
    """The seed's inputs as SymPy expressions of time."""
    t = me.dynamicsymbols._t
    m = seed_model
    return {m.F: 5 * sm.sin(2 * sm.pi * t), m.T: 10 * sm.cos(2 * sm.pi * t)}


@pytest.fixture(scope="session")
def seed_reference(seed_model, tmp_path_factory):
    """A tight trajectory of the seed (its own inputs), by SciPy's DOP853 on NumPy."""
    system = multidof_holonomic(seed_model)
    system.times = np.linspace(0.0, 5.0, 101)
    system.backend = "numpy"
    return system.integrate(method="DOP853", rtol=1e-13, atol=1e-13)


def _random_arguments(eom, rng, n_points: int, t_max: float):
    """``n_points`` random ``(t, x, p, r)``: constants in [0.5, 2], times in [0, t_max]."""
    for _ in range(n_points):
        x = rng.normal(size=len(eom.states))
        p = rng.uniform(0.5, 2.0, size=len(eom.constants))
        r = rng.normal(size=len(eom.specifieds))
        yield rng.uniform(0, t_max), x, p, r


@pytest.fixture(scope="session")
def random_arguments():
    """Random engine arguments ``(t, x, p, r)`` for ``eom``: see ``_random_arguments``."""
    return _random_arguments


@pytest.fixture(scope="session")
def assert_c_matches_numpy():
    """Check the C engine's rhs against the NumPy engine's at random arguments."""
    from multibody.codegen.c_engine import CEngine
    from multibody.codegen.numpy_engine import NumpyEngine

    def check(system, expressions, rng, n_points=20, t_max=10.0):
        eom = system.equations
        c, numpy = CEngine(eom, expressions), NumpyEngine(eom, expressions)
        for t, x, p, r in _random_arguments(eom, rng, n_points, t_max):
            expected = numpy.rhs(t, x, p, r)
            np.testing.assert_allclose(c.rhs(t, x, p, r), expected, rtol=1e-12,
                                       atol=1e-12 * max(1.0, np.abs(expected).max()))
    return check
