import os

os.environ.setdefault("MPLBACKEND", "Agg")

import pytest  # noqa: E402


@pytest.fixture(scope="session")
def seed_model():
    """The seed's SymPy objects, derived once per test session."""
    from multibody.models.multidof_holonomic import derive

    return derive()
