"""sys.results.stats: what the integrator did, counted by the loops themselves (issue 17 item 7)."""


import numpy as np
import pytest
from exact_problems import problems

from multibody.errors import IntegrationError
from multibody.models import mass_spring_damper


def test_rk45_evaluations_follow_its_first_same_as_last_structure():
    # Dormand-Prince 5(4) has 7 stages, the last at the step's end being the next
    # step's first: 6 evaluations per attempted step, rejected ones too, plus f(x0)
    # and the one of the initial step size (Hairer's). The stiff link rejects steps.
    problem = problems.stiff_link(t_end=0.02, n_times=5)
    with pytest.warns(RuntimeWarning):
        problem.system.integrate(method="RK45")
    stats = problem.system.results.stats
    assert stats.methods == ("RK45",) and stats.engine == "C"
    assert stats.rejected > 0 and stats.steps > 100
    assert stats.evaluations == 2 + 6 * (stats.steps + stats.rejected)
    assert stats.jacobians == stats.factorizations == 0
    assert stats.stiff_at is not None and stats.switched_at is None


def test_dop853_evaluations_are_within_its_stage_counts():
    # 12 stages, the first the last step's end: 11 new per attempted step; one that
    # passes the error test adds f at its end, 3 dense stages and the defect's 1
    # (16 in all; the defect may still reject it).
    sys = mass_spring_damper(c=0.4, k=4.0)
    sys.integrate(method="DOP853")
    s = sys.results.stats
    assert s.rejected == 0 and s.evaluations == 2 + 16 * s.steps
    sys.integrate(method="DOP853", rtol=1e-12, atol=1e-12)   # smaller steps: rejections
    s = sys.results.stats
    attempted = s.steps + s.rejected
    assert 2 + 11 * attempted + 5 * s.steps <= s.evaluations <= 2 + 16 * attempted


def test_auto_says_where_it_switched_to_radau():
    problem = problems.stiff_link(t_end=20.0, n_times=201)
    problem.system.integrate()
    stats = problem.system.results.stats
    assert stats.methods == ("DOP853", "Radau") and stats.method == "DOP853, then Radau"
    assert 0.0 < stats.switched_at < 0.1 and stats.switched_at == stats.stiff_at
    engine_stats = next(iter(problem.system._engines.values())).last_stats
    assert stats.switched_at == engine_stats["stiff_at"]
    assert stats.jacobians >= 1 and stats.factorizations >= stats.jacobians
    assert f"switched at t = {stats.switched_at:.6g}" in str(stats)


@pytest.mark.parametrize("method", ["BDF", "LSODA", "scipy-Radau"])
def test_the_scipy_path_reports_scipys_own_counts(method):
    # The same rhs and Jacobian (the compiled ones) through solve_ivp: SciPy's
    # nfev, njev, nlu and its steps are what results.stats says.
    from scipy.integrate import solve_ivp

    sys = mass_spring_damper(c=0.4, k=400.0)
    sys.times = np.linspace(0.0, 2.0, 11)
    sys.integrate(method=method, rtol=1e-6, atol=1e-8)
    stats = sys.results.stats
    engine = next(iter(sys._engines.values()))
    p = np.array([sys.constants[c] for c in sys.equations.constants])
    r = np.zeros(len(sys.equations.specifieds))
    x0 = np.array([sys.initial_conditions.get(s, 0.0) for s in sys.states])
    jac = {"jac": lambda t, x: engine.jacobian(t, x, p, r)}
    solution = solve_ivp(lambda t, x: engine.rhs(t, x, p, r), (0.0, 2.0), x0,
                         method="Radau" if method == "scipy-Radau" else method,
                         rtol=1e-6, atol=1e-8, **jac)
    assert stats.engine == "SciPy" and stats.methods == (method,)
    assert (stats.steps, stats.evaluations, stats.jacobians, stats.factorizations) == (
        len(solution.t) - 1, solution.nfev, solution.njev, solution.nlu)
    np.testing.assert_allclose(sys.results.states[-1], solution.y[:, -1], rtol=0, atol=1e-12)


def test_wall_time_is_the_loop_alone(tmp_path, monkeypatch):
    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(tmp_path))   # empty: compiles
    sys = mass_spring_damper(c=0.3, k=2.0)
    sys.integrate()
    assert sys.results.stats.wall_time > 0.0
    assert sys.results.stats.largest_step > 0


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_a_step_limit_on_a_stiff_problem_says_it_looks_stiff(backend):
    problem = problems.stiff_link(t_end=1.0, n_times=3)
    problem.system.backend = backend
    with pytest.raises(IntegrationError, match=r"more than 2000 steps.*pass max_steps=.*"
                       r"looks stiff from t = .*method='Radau'"):
        problem.system.integrate(method="RK45", max_steps=2000)
    sys = mass_spring_damper(c=0.0, k=1.0)
    sys.times = np.linspace(0.0, 1000.0, 3)
    sys.backend = backend
    with pytest.raises(IntegrationError, match="more than 300 steps") as error:
        sys.integrate(method="RK45", max_steps=300)
    assert "stiff" not in str(error.value)            # not stiff: no such hint


def test_rk23_on_a_stiff_problem_is_judged_by_its_step_and_spectral_radius():
    # RK23 has no stiffness test; its step-limit failure estimates h times the
    # spectral radius (the link's -5e4 +- 8.7e4 i: |lambda| = 1e5, steps of 4e-5
    # once the transient is gone, h rho about 4).
    problem = problems.stiff_link(t_end=1.0, n_times=3)
    with pytest.raises(IntegrationError, match=r"more than 20000 steps.*looks stiff at "
                       r"t = .*largest eigenvalue reached [2-9]\..*method='Radau'"):
        problem.system.integrate(method="RK23", rtol=1e-6, atol=1e-6, max_steps=20000,
                                 progress=False)
    # At 1e-9 the first 3000 steps are held by accuracy (the fast transient is
    # still above the tolerance): h rho = 0.02, no hint.
    with pytest.raises(IntegrationError, match="more than 3000 steps") as error:
        problem.system.integrate(method="RK23", max_steps=3000)
    assert "stiff" not in str(error.value)
    sys = mass_spring_damper(c=0.0, k=1.0)
    sys.times = np.linspace(0.0, 1000.0, 3)
    with pytest.raises(IntegrationError, match="more than 300 steps") as error:
        sys.integrate(method="RK23", max_steps=300)
    assert "stiff" not in str(error.value)
