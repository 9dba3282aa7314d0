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
    system._backend = "numpy"
    return system.integrate(method="DOP853", rtol=1e-13, atol=1e-13)
