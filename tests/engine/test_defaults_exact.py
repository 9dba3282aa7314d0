"""The defaults against exact answers: at least as accurate as PyDy's defaults, everywhere.

Issue 12: on a driven oscillator the old default (DOP853 at 1e-9) was 9.8e-7
off between steps, PyDy's default (odeint at 1.49e-8) 2.1e-7. Each problem
here has an answer worked out without any integrator (``benchmarks/problems.py``);
the default ``integrate()`` must be no further from it than PyDy's default,
at its worst and at every output time (against the worst PyDy error up to
that time).
"""

import warnings

import numpy as np
import pytest
from exact_problems import problems

PROBLEMS = {
    "driven": problems.driven_oscillator,
    "free": problems.free_oscillator,
    "pendulum": problems.pendulum,
    "kepler": problems.kepler,
    "two modes": problems.two_mode_chain,
    "chain energy": problems.pendulum_chain_energy,
}


@pytest.fixture(scope="module", params=list(PROBLEMS))
def case(request):
    problem = PROBLEMS[request.param]()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # PyDy's own deprecation warnings
        pydy = problem.errors(problem.pydy_system().integrate()).max(axis=1)
    return problem, pydy


def _check(errors, pydy):
    assert errors.max() <= pydy.max(), (errors.max(), pydy.max())
    running = np.maximum.accumulate(pydy)
    # At every output time, no further off than PyDy has been by then
    # (1e-12: below it both are rounding).
    worst = np.max(errors / np.maximum(running, 1e-12))
    assert worst <= 1.0, worst


def test_default_is_as_accurate_as_pydy(case):
    problem, pydy = case
    problem.system.backend = "c"
    errors = problem.errors(problem.system.integrate()).max(axis=1)
    _check(errors, pydy)


def test_numpy_fallback_default_is_as_accurate_as_pydy(case):
    problem, pydy = case
    if problem.name.startswith("two-mode") or "energy" in problem.name:
        pytest.skip("slow in Python; the same methods are checked on the other problems")
    problem.system.backend = "numpy"
    try:
        errors = problem.errors(problem.system.integrate()).max(axis=1)
    finally:
        problem.system.backend = "c"
    _check(errors, pydy)


def test_issue_12_driven_oscillator_between_steps():
    """The issue's figures: 2001 outputs over 20 s, exact by sympy.dsolve; the
    velocity was 9.8e-7 off, in spikes between steps."""
    problem = problems.driven_oscillator()
    x = problem.system.integrate()
    assert problem.errors(x).max() < 2e-8
    engine = next(iter(problem.system._engines.values()))
    assert engine.last_stats["method"] == "DOP853"
    # Many outputs fall inside each step: they come from the checked dense output.
    assert engine.last_stats["steps"] < len(problem.system.times) / 5


@pytest.mark.parametrize("tol", [1e-6, 1e-8, 1e-10, 1e-12])
def test_error_follows_the_tolerance(tol):
    """The table in the guide *Integrating*: on the driven oscillator the error stays within
    20 tolerances at any rtol = atol (measured: 0.3 to 3)."""
    problem = problems.driven_oscillator(np.linspace(0.0, 20.0, 401))
    x = problem.system.integrate(rtol=tol, atol=tol)
    assert problem.errors(x).max() < 20 * tol
