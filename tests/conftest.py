import os

os.environ.setdefault("MPLBACKEND", "Agg")

import pytest  # noqa: E402


@pytest.fixture(scope="session")
def seed_model():
    """The seed's SymPy objects, derived once per test session."""
    from multibody.models.multidof_holonomic import derive

    return derive()


@pytest.fixture(scope="session")
def bicycle_model():
    """The Whipple bicycle's SymPy objects, derived once per test session (about 5 s)."""
    from multibody.models.whipple_bicycle import derive

    return derive()


@pytest.fixture(scope="session")
def bicycle(bicycle_model):
    """The benchmark bicycle's System; its compiled functions are shared by the tests."""
    from multibody.models.whipple_bicycle import whipple_bicycle

    return whipple_bicycle(bicycle_model, speed=5.0)


@pytest.fixture(scope="session")
def four_bar_model():
    from multibody.models.four_bar import derive

    return derive()
