"""The compiled Radau IIA: its constants, closed forms, a tight reference, its Jacobians."""

import numpy as np
import pytest
from exact_problems import problems

from multibody.integrators import _radau5_data as data
from multibody.integrators.tableaux import compute_radau5
from multibody.models import multidof_holonomic
from multibody.models.mass_spring_damper import closed_form, mass_spring_damper


def test_constants_match_their_definition():
    computed = compute_radau5()
    for name, value in computed.items():
        np.testing.assert_allclose(np.array(getattr(data, name)), np.array(value),
                                   rtol=0, atol=1e-15, err_msg=name)
    # The collocation conditions of Radau IIA: A c^(k-1) = c^k / k for k = 1..3.
    A, c = np.array(data.A), np.array(data.C)
    for k in (1, 2, 3):
        np.testing.assert_allclose(A @ c ** (k - 1), c**k / k, atol=1e-15)


def test_free_oscillator_closed_form():
    system = mass_spring_damper(m=2.0, c=0.5, k=8.0, x0=0.3, v0=-2.0)
    exact = closed_form(system.times, 2.0, 0.5, 8.0, 0.3, -2.0)
    errors = []
    for tol in (1e-6, 1e-8, 1e-10):
        x = system.integrate(method="Radau", rtol=tol, atol=tol)
        errors.append(np.abs(x[:, 0] - exact).max())
    engine = next(iter(system._engines.values()))
    assert engine.last_stats["method"] == "Radau"
    assert errors[0] < 1e-4 and errors[1] < 1e-6 and errors[2] < 1e-8, errors
    assert errors[0] > errors[1] > errors[2]  # it converges


def test_stiff_link_exact():
    """Linear, exact by its eigen-decomposition; eigenvalues -5e4 +- 8.7e4 i
    and +-1 i: an explicit method would need millions of steps."""
    problem = problems.stiff_link(t_end=10.0, n_times=201)
    x = problem.system.integrate(method="Radau")
    assert problem.errors(x).max() < 1e-8
    stats = next(iter(problem.system._engines.values())).last_stats
    assert stats["steps"] < 5000 and stats["jacobians"] < 20, stats


def test_stiff_spring_exact():
    """x = 1e-3 cos(1e4 t): Radau must resolve the oscillation (it damps what it does not)."""
    problem = problems.stiff_spring(t_end=0.02, n_times=201)
    x = problem.system.integrate(method="Radau", rtol=1e-10, atol=1e-10)
    assert problem.errors(x).max() < 1e-7  # velocity amplitude 10


def test_seed_against_tight_reference(seed_model, seed_reference):
    system = multidof_holonomic(seed_model)
    system.times = np.linspace(0.0, 5.0, 101)
    x = system.integrate(method="Radau", rtol=1e-11, atol=1e-11)
    assert np.abs(x - seed_reference).max() < 1e-8


def test_finite_difference_jacobian_gives_the_same_answer(seed_model, seed_reference):
    """With an input callback the analytic Jacobian (inputs held fixed) is not
    used: forward differences of f, which see the callback, are."""
    from multibody.models.multidof_holonomic import seed_inputs

    system = multidof_holonomic(seed_model)
    system.times = np.linspace(0.0, 5.0, 101)
    system.specifieds = {(seed_model.F, seed_model.T): seed_inputs}
    system.trace_inputs = False
    x = system.integrate(method="Radau", rtol=1e-10, atol=1e-10)
    assert np.abs(x - seed_reference).max() < 1e-7


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_every_backend_takes_radau(backend):
    system = mass_spring_damper(c=0.2)
    system.backend = backend
    x = system.integrate(method="Radau")
    np.testing.assert_allclose(x[:, 0], closed_form(system.times, 1.0, 0.2, 4.0, 1.0, 0.0),
                               atol=1e-7)
