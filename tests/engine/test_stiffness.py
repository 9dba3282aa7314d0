"""Stiffness is noticed: 'auto' switches to Radau, an explicit method warns once with numbers."""

import warnings

import pytest
from exact_problems import problems

from multibody.integrators import StiffnessWarning
from multibody.models import multidof_holonomic


def test_auto_switches_to_radau_on_the_stiff_link():
    problem = problems.stiff_link(t_end=20.0, n_times=201)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # switching is not worth a warning
        x = problem.system.integrate()
    stats = next(iter(problem.system._engines.values())).last_stats
    assert stats["method"] == "DOP853, then Radau", stats
    assert 0.0 < stats["stiff_at"] < 0.1 and stats["stiff_h_rho"] > 6.1
    assert stats["steps"] < 10_000           # DOP853 alone: about 600 000 for 20 s
    assert problem.errors(x).max() < 1e-8


@pytest.mark.parametrize("method", ["RK45", "DOP853"])
def test_explicit_method_warns_with_the_numbers(method):
    problem = problems.stiff_link(t_end=0.05, n_times=11)
    with pytest.warns(StiffnessWarning, match=r"looks stiff from t = .*method='Radau'"):
        x = problem.system.integrate(method=method)
    assert problem.errors(x).max() < 1e-7  # it still finishes, correctly


def test_no_switch_and_no_warning_on_the_seed(seed_model):
    system = multidof_holonomic(seed_model)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        system.integrate()
        system.integrate(method="RK45")
    assert next(iter(system._engines.values())).last_stats["stiff_at"] is None


def test_numpy_engine_switches_and_warns_too():
    problem = problems.stiff_link(t_end=0.05, n_times=11)
    problem.system.backend = "numpy"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        x = problem.system.integrate()            # SciPy's RK45, then SciPy's Radau
    assert problem.errors(x).max() < 1e-7
    with pytest.warns(StiffnessWarning, match=r"SciPy's RK45's steps are limited"):
        problem.system.integrate(method="RK45")


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_the_warning_names_the_users_line(backend):
    # The warning belongs to the line that called integrate(), however many of
    # multibody's modules are between (a fixed stacklevel pointed into system.py
    # once the run moved to integrators/).
    problem = problems.stiff_link(t_end=0.05, n_times=11)
    problem.system.backend = backend
    with pytest.warns(StiffnessWarning) as got:
        problem.system.integrate(method="RK45")
    assert [w.filename for w in got] == [__file__]
