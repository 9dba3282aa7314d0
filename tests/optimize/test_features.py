"""Minimum time, free constants, path constraints, final-state terms, guesses, SciPy."""

import numpy as np
import pytest
import sympy as sm

from multibody.optimize import optimal_control


def _rest_to_rest(b, **kwargs):
    kwargs.setdefault("initial", {b.x: 0, b.v: 0})
    kwargs.setdefault("final", {b.x: 1, b.v: 0})
    return kwargs


def test_minimum_time_block_move_is_bang_bang_in_2_sqrt_D(block):
    b = block
    problem = optimal_control(b.system, {b.F: (-1, 1)}, (0.5, 5.0), 41, "time",
                              **_rest_to_rest(b))
    result = problem.solve()
    assert result.success, result.message
    # |F| <= 1 over D = 1: full push to the middle, full brake after: T = 2.
    assert result.duration == pytest.approx(2.0, abs=1e-6)
    assert result.objective == pytest.approx(result.duration)
    assert result.times[-1] == pytest.approx(result.duration)
    force = result.controls[b.F]
    assert np.all(force[result.times < 0.9] > 1 - 1e-6)
    assert np.all(force[result.times > 1.1] < -1 + 1e-6)


def test_free_constant_with_a_final_term_of_it(block):
    b = block
    # ∫F² = 12 m² D²/T³ = 1.5 m² at T = 2, plus 10 (m - 1)²: the minimum at m = 20/23.
    problem = optimal_control(b.system, [b.F], 2.0, 11,
                              sm.Integral(b.F ** 2, b.t) + 10 * (b.m - 1) ** 2,
                              free_constants={b.m: (0.1, 5)}, **_rest_to_rest(b))
    result = problem.solve(tol=1e-12)
    assert result.success, result.message
    assert result.constants[b.m] == pytest.approx(20 / 23, rel=1e-8)
    m = 20 / 23
    assert result.objective == pytest.approx(1.5 * m ** 2 + 10 * (m - 1) ** 2, rel=1e-10)
    assert result.trajectory.constants[b.m] == pytest.approx(m, rel=1e-8)


def test_final_state_term_instead_of_a_fixed_end(block):
    b = block
    # With x(T) = X free and v(T) = 0: ∫F² = 12 X²/T³ = 1.5 X², so the objective
    # 1.5 X² + 100 (X - 1)² is least at X = 200/203.
    problem = optimal_control(b.system, [b.F], 2.0, 11,
                              sm.Integral(b.F ** 2, b.t) + 100 * (b.x - 1) ** 2,
                              initial={b.x: 0, b.v: 0}, final={b.v: 0})
    result = problem.solve(tol=1e-12)
    x_end = 200 / 203
    assert result.states[-1, 0] == pytest.approx(x_end, rel=1e-9)
    assert result.objective == pytest.approx(1.5 * x_end ** 2 + 100 * (x_end - 1) ** 2)


def test_path_constraint_holds_at_every_node(block):
    b = block
    free = optimal_control(b.system, [b.F], 2.0, 21, sm.Integral(b.F ** 2, b.t),
                           **_rest_to_rest(b)).solve()
    assert free.states[:, 1].max() > 0.7     # the unconstrained peak speed is 0.75
    problem = optimal_control(b.system, [b.F], 2.0, 21, sm.Integral(b.F ** 2, b.t),
                              path_constraints=[b.v <= 0.6, (b.F, -3, 3)], **_rest_to_rest(b))
    result = problem.solve()
    assert result.success, result.message
    assert result.states[:, 1].max() <= 0.6 + 1e-7
    assert result.objective > free.objective


def test_state_and_control_bounds(block):
    b = block
    problem = optimal_control(b.system, [b.F], 2.0, 21, sm.Integral(b.F ** 2, b.t),
                              bounds={b.v: (None, 0.72), b.F: (-1.3, 1.3)}, **_rest_to_rest(b))
    result = problem.solve()
    assert result.success
    assert result.states[:, 1].max() == pytest.approx(0.72, abs=1e-7)   # both bounds active
    assert np.abs(result.controls[b.F]).max() == pytest.approx(1.3, abs=1e-7)


def test_scipy_fallback_agrees_with_ipopt(block):
    pytest.importorskip("cyipopt")
    b = block
    problem = optimal_control(b.system, [b.F], 2.0, 11, sm.Integral(b.F ** 2, b.t),
                              method="trapezoid", **_rest_to_rest(b))
    ipopt = problem.solve(solver="ipopt", tol=1e-12)
    scipy = problem.solve(solver="scipy")
    assert scipy.success and ipopt.success
    assert scipy.solver == "scipy" and ipopt.solver == "ipopt"
    assert scipy.objective == pytest.approx(ipopt.objective, rel=1e-7)
    assert np.allclose(scipy.controls[b.F], ipopt.controls[b.F], atol=1e-5)


def test_guesses_from_a_trajectory_a_dict_and_a_vector(pendulum):
    p = pendulum
    problem = optimal_control(p.system, {p.T: (-2, 2)}, 10.0, 41, sm.Integral(p.T ** 2, p.t),
                              initial={p.theta: 0, p.omega: 0},
                              final={p.theta: np.pi, p.omega: 0}, method="trapezoid")
    first = problem.solve(np.random.default_rng(0).normal(size=problem.n_variables))
    assert first.success
    again = problem.solve(first.trajectory)       # the states of a Trajectory
    assert again.success and again.objective == pytest.approx(first.objective, rel=1e-6)
    by_dict = problem.solve({p.theta: first.states[:, 0], p.omega: first.states[:, 1],
                             p.T: first.controls[p.T]})
    assert by_dict.iterations < first.iterations
    assert by_dict.objective == pytest.approx(first.objective, rel=1e-6)
    assert problem.solve(first.variables).iterations < first.iterations / 2


def test_plot_and_violations(block):
    b = block
    result = optimal_control(b.system, [b.F], 2.0, 11, sm.Integral(b.F ** 2, b.t),
                             **_rest_to_rest(b)).solve()
    kinds = result.violations()
    assert kinds["interval"].shape == (10, 4) and kinds["point"].shape == (21, 1)
    assert max(v.max() for v in kinds.values()) == result.max_violation < 1e-8
    fig = result.plot()
    assert [a.get_title() for a in fig.axes] == ["states", "controls", "constraint violation",
                                                 "objective"]
    assert len(fig.axes[3].lines[0].get_xdata()) == result.iterations + 1


@pytest.mark.parametrize(("method", "form"), [("hermite_simpson", "expression"),
                                              ("hermite_simpson", "function"),
                                              ("hermite_simpson", "tuple"),
                                              ("trapezoid", "expression")])
def test_a_known_input_of_time(block, method, form):
    b = block
    # x'' = F + t: the optimal F is still linear, so F + t is the block move's
    # 1.5 (1 - t) (D = 1, T = 2), F = 1.5 - 2.5 t, and ∫F² = 37/6. The input G = t
    # as an expression, as a function (traced), or in a tuple with the control.
    b.system.specifieds = {
        "expression": {b.G: b.t},
        "function": {b.G: lambda x, t: 1.0 * t},
        "tuple": {(b.F, b.G): lambda x, t: np.array([0.0, t])},
    }[form]
    try:
        problem = optimal_control(b.system, [b.F], 2.0, 11, sm.Integral(b.F ** 2, b.t),
                                  method=method, **_rest_to_rest(b))
        result = problem.solve(tol=1e-12)
        simulated = result.simulate()
    finally:
        b.system.specifieds = {}
    assert abs(simulated.states[-1, 0] - 1.0) < (1e-6 if method == "hermite_simpson" else 2e-2)
    if method == "hermite_simpson":     # exact on cubic states
        assert result.objective == pytest.approx(37 / 6, rel=1e-10)
        assert np.allclose(result.controls[b.F], 1.5 - 2.5 * result.times, atol=1e-8)
    else:
        assert result.objective == pytest.approx(37 / 6, rel=3e-2)   # second order, 11 nodes


def test_time_in_a_free_duration_problem(block):
    b = block
    # Minimum time with |F| <= 1 and a known push G = t/4, which hinders the braking:
    # full push to t1, full brake after, x'' = ±1 + t/4; the ends give t1 = 0.83275,
    # T = 2.36417028 (two equations solved by hand and with fsolve).
    b.system.specifieds = {b.G: b.t / 4}
    try:
        pushed = optimal_control(b.system, {b.F: (-1, 1)}, (0.5, 5.0), 41, "time",
                                 **_rest_to_rest(b)).solve()
        simulated = pushed.simulate(rtol=1e-10, atol=1e-10)
    finally:
        b.system.specifieds = {}
    assert pushed.success, pushed.message
    assert pushed.duration == pytest.approx(2.36417028, abs=1e-3)
    # The push is part of the re-simulated system too: it reaches x = 1.
    assert abs(simulated.states[-1, 0] - 1.0) < 0.05
