"""opty's pendulum swing-up: its discretizations, its objective, opty itself as the oracle.

opty 1.5 (backward Euler and midpoint, IPOPT with a limited-memory Hessian)
reaches 15.64155362 with 501 nodes from a random guess (measured; see
benchmarks/OPTIMIZE.md). opty's own functions, where opty is installed,
check that the solution found here satisfies opty's discretization.
"""

import numpy as np
import pytest
import sympy as sm

from multibody.optimize import optimal_control

DURATION = 10.0


def _problem(p, nodes, method):
    return optimal_control(p.system, {p.T: (-2, 2)}, DURATION, nodes, sm.Integral(p.T ** 2, p.t),
                           initial={p.theta: 0, p.omega: 0},
                           final={p.theta: np.pi, p.omega: 0}, method=method)


def _random_guess(n_free, seed=0):
    """opty's guess, np.random normal over its free vector (states, then inputs, node-major)."""
    return np.random.default_rng(seed).normal(size=n_free)


def _ours(opty_vector, nodes):
    return opty_vector.reshape(3, nodes).T.ravel()


def _opty_vector(result, p):
    return np.concatenate([result.states[:, 0], result.states[:, 1], result.controls[p.T]])


def test_backward_euler_reaches_optys_objective_at_501_nodes(pendulum):
    nodes = 501
    result = _problem(pendulum, nodes, "backward_euler").solve(_ours(_random_guess(3 * nodes),
                                                                     nodes))
    assert result.success, result.message
    assert result.objective == pytest.approx(15.64155362, rel=1e-7)
    assert np.abs(result.controls[pendulum.T]).max() <= 2 + 1e-7   # IPOPT relaxes by 1e-8
    # And it is a solution of opty's own discretization, by opty's functions.
    oracle = _opty_problem(nodes, "backward euler")
    free = _opty_vector(result, pendulum)
    assert np.abs(oracle.con(free)).max() < 1e-7
    assert oracle.obj(free) == pytest.approx(result.objective, rel=1e-12)


def test_backward_euler_with_too_few_nodes_is_infeasible_and_says_so(pendulum):
    # Backward Euler's numerical damping at h = 0.1 leaves |T| <= 2 short of the top.
    result = _problem(pendulum, 101, "backward_euler").solve(_ours(_random_guess(303), 101))
    assert not result.success
    assert "infeasible" in result.message
    assert result.max_violation > 1e-3


def _opty_problem(nodes, method):
    opty = pytest.importorskip("opty")
    I, m, g, d, t = sm.symbols("I, m, g, d, t")
    theta, omega, T = sm.symbols("theta, omega, T", cls=sm.Function)
    eom = sm.Matrix([theta(t).diff() - omega(t),
                     I * omega(t).diff() + m * g * d * sm.sin(theta(t)) - T(t)])
    h = DURATION / (nodes - 1)
    obj, grad = opty.create_objective_function(
        sm.Integral(T(t) ** 2, t), (theta(t), omega(t)), (T(t),), (), nodes, h,
        integration_method=method, time_symbol=t)
    return opty.Problem(obj, grad, eom, (theta(t), omega(t)), nodes, h,
                        known_parameter_map={I: 1.0, m: 1.0, g: 9.81, d: 1.0},
                        instance_constraints=(theta(0.0), theta(DURATION) - np.pi, omega(0.0),
                                              omega(DURATION)),
                        bounds={T(t): (-2.0, 2.0)}, time_symbol=t, backend="numpy",
                        integration_method=method)


def test_midpoint_solution_satisfies_optys_discretization_and_is_no_worse(pendulum):
    nodes = 101
    oracle = _opty_problem(nodes, "midpoint")
    guess = _random_guess(oracle.num_free, seed=3)
    result = _problem(pendulum, nodes, "midpoint").solve(_ours(guess, nodes), tol=1e-10)
    assert result.success, result.message
    free = _opty_vector(result, pendulum)
    # opty's own constraint and objective functions at the solution found here.
    assert np.abs(oracle.con(free)).max() < 1e-7
    assert oracle.obj(free) == pytest.approx(result.objective, rel=1e-12)
    # opty from the same guess lands no lower: its midpoint objective's gradient
    # (utils.create_objective_function) is not that objective's, so it stops a
    # little above the optimum of its own discretization (9.5103 against 9.5087).
    oracle.add_option("print_level", 0)
    _, info = oracle.solve(guess)
    assert result.objective <= info["obj_val"] + 1e-9
