"""Every method on the compiled engine follows a tight reference of the seed."""

import numpy as np
import pytest

from multibody.integrators import METHODS
from multibody.models import multidof_holonomic

# Looser for the stiff and low-order methods at the default rtol = atol = 1e-9.
TOLERANCE = {"auto": 3e-7, "RK45": 3e-7, "DOP853": 3e-7, "RK23": 3e-7, "LSODA": 3e-7, "BDF": 1e-6,
             "Radau": 3e-7, "scipy-Radau": 3e-7}


def _seed(seed_model, times):
    system = multidof_holonomic(seed_model)
    system.times = times
    return system


@pytest.mark.parametrize("method", list(METHODS))
@pytest.mark.parametrize("inputs", ["expressions", "callable"])
def test_method_matches_reference(method, inputs, seed_model, seed_expressions,
                                  seed_reference):
    system = _seed(seed_model, np.linspace(0.0, 5.0, 101))
    if inputs == "expressions":
        system.specifieds = seed_expressions
    x = system.integrate(method=method)
    assert type(system._engines[next(iter(system._engines))]).__name__ == "CEngine"
    assert x.shape == seed_reference.shape
    assert np.abs(x - seed_reference).max() < TOLERANCE[method]


def test_defaults_as_accurate_as_pydy(seed_model, seed_expressions):
    """The defaults keep the seed within 3e-7 of a tight reference over 20 s."""
    system = multidof_holonomic(seed_model)
    system.specifieds = seed_expressions
    reference = system.integrate(method="DOP853", rtol=1e-13, atol=1e-13)
    assert np.abs(system.integrate() - reference).max() < 3e-7


def test_tight_tolerances_in_c(seed_model, seed_expressions, seed_reference):
    system = _seed(seed_model, np.linspace(0.0, 5.0, 101))
    system.specifieds = seed_expressions
    for method in ("RK45", "DOP853"):
        x = system.integrate(method=method, rtol=1e-12, atol=1e-12)
        assert np.abs(x - seed_reference).max() < 1e-9


def test_max_step_is_respected(seed_model, seed_expressions):
    system = _seed(seed_model, np.linspace(0.0, 1.0, 3))
    system.specifieds = seed_expressions
    system.integrate(max_step=1e-3)
    engine = next(iter(system._engines.values()))
    assert engine.last_stats["steps"] >= 1000


def test_output_times_not_on_a_grid(seed_model, seed_expressions):
    # Dense output at arbitrary times, one of them landing inside the first step.
    inside = np.sort(np.random.default_rng(3).uniform(0, 3, 40))
    times = np.concatenate(([0.0, 1e-7], inside, [3.0]))
    system = _seed(seed_model, times)
    system.specifieds = seed_expressions
    reference = system.integrate(method="DOP853", rtol=1e-13, atol=1e-13)
    system._backend = "numpy"
    system._engines.clear()
    numpy_reference = system.integrate(method="DOP853", rtol=1e-13, atol=1e-13)
    assert np.abs(reference - numpy_reference).max() < 1e-10


def test_single_output_time(seed_model):
    system = _seed(seed_model, [0.0])
    np.testing.assert_array_equal(system.integrate()[0], [1, 0, 0, 0, 0, 0])


def test_awkward_end_times(seed_model, seed_expressions):
    # Ends where t + (t_end - t) does not round back to t_end.
    for end in (0.3, 0.7, 1.1, 2.9000000000000004):
        system = _seed(seed_model, [0.0, 0.1, end])
        system.specifieds = seed_expressions
        for method in ("RK45", "DOP853"):
            assert np.all(np.isfinite(system.integrate(method=method)))
