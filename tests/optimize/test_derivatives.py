"""The generated sparse Jacobian, gradient and exact Lagrangian Hessian, by finite differences.

At every method, with a free duration and a free constant, a path constraint
and a final-state term, so every kind of block and variable is in play.
"""

import numpy as np
import pytest
import scipy.sparse as sp
import sympy as sm

from multibody.optimize import METHODS, optimal_control


def _dense(values, rows, cols, shape):
    return sp.coo_matrix((values, (rows, cols)), shape=shape).toarray()


@pytest.mark.parametrize("duration", [10.0, (5.0, 15.0)])
@pytest.mark.parametrize("method", METHODS)
def test_derivatives_match_finite_differences(pendulum, method, duration):
    p = pendulum
    problem = optimal_control(
        p.system, {p.T: (-2, 2)}, duration, 5,
        sm.Integral(p.T ** 2 + p.m * sm.cos(p.theta) * p.omega ** 2 + sm.sin(p.t) * p.theta ** 2,
                    p.t) + p.theta ** 2 * p.omega + p.t * p.omega,
        initial={p.theta: 0, p.omega: 0}, final={p.theta: np.pi, p.omega: 0}, method=method,
        free_constants={p.m: (0.5, 2)},
        path_constraints=[p.omega ** 2 * sm.cos(p.theta) + p.T * p.theta <= 4])
    rng = np.random.default_rng(1)
    z = rng.normal(size=problem.n_variables)
    z[-1] = 7.0 if problem.free_duration else z[-1] ** 2 + 0.5
    n, m = problem.n_variables, problem.n_constraints
    eps = 1e-6
    steps = np.eye(n) * eps
    jac = _dense(problem.jacobian(z), problem.jacobian_rows, problem.jacobian_cols, (m, n))
    jac_fd = np.column_stack([(problem.constraints(z + e) - problem.constraints(z - e)) / (2 * eps)
                              for e in steps])
    assert np.abs(jac - jac_fd).max() < 1e-6 * max(1.0, np.abs(jac).max())
    grad_fd = np.array([(problem.objective(z + e) - problem.objective(z - e)) / (2 * eps)
                        for e in steps])
    assert np.allclose(problem.gradient(z), grad_fd, rtol=1e-6, atol=1e-6)
    lam, sigma = rng.normal(size=m), 0.7
    lower = _dense(problem.hessian(z, lam, sigma), problem.hessian_rows, problem.hessian_cols,
                   (n, n))
    assert np.all(problem.hessian_rows >= problem.hessian_cols)
    hess = lower + np.tril(lower, -1).T

    def lagrangian_gradient(z):
        jac = _dense(problem.jacobian(z), problem.jacobian_rows, problem.jacobian_cols, (m, n))
        return sigma * problem.gradient(z) + jac.T @ lam

    hess_fd = np.column_stack([(lagrangian_gradient(z + e) - lagrangian_gradient(z - e))
                               / (2 * eps) for e in steps])
    assert np.abs(hess - hess_fd).max() < 1e-5 * max(1.0, np.abs(hess).max())
    # The sparsity is that of the problem: far nodes do not meet.
    assert problem.jacobian_rows.size < 0.5 * m * n


def test_warm_cache_gives_the_same_structure_without_differentiating(pendulum, monkeypatch):
    p = pendulum
    args = (p.system, {p.T: (-2, 2)}, 10.0, 5, sm.Integral(p.T ** 2, p.t))
    first = optimal_control(*args, initial={p.theta: 0}, final={p.theta: 1})
    from multibody.optimize import c_problem

    def refuse(block):
        raise AssertionError("a warm cache differentiated again")

    monkeypatch.setattr(c_problem, "derivatives", refuse)
    again = optimal_control(*args, initial={p.theta: 0}, final={p.theta: 1})
    assert np.array_equal(first.jacobian_cols, again.jacobian_cols)
    assert np.array_equal(first.hessian_rows, again.hessian_rows)


def test_derivatives_of_a_model_formed_by_multibody():
    """The double pendulum on a cart of the catalog: its equations are a program (z_i)."""
    from multibody.models.n_link_pendulum_on_cart import n_link_pendulum_on_cart

    system = n_link_pendulum_on_cart(2)
    eom = system.equations
    assert eom.program
    q0, q1, q2 = eom.coordinates
    (F,) = eom.specifieds
    problem = optimal_control(system, {F: (-50, 50)}, (0.5, 5.0), 4, "time",
                              initial={q0: 0, q1: 0, q2: 0}, final={q1: np.pi, q2: np.pi},
                              bounds={q0: (-3, 3)})
    z = np.random.default_rng(2).normal(size=problem.n_variables)
    z[-1] = 2.0
    n, m, eps = problem.n_variables, problem.n_constraints, 1e-6
    jac = _dense(problem.jacobian(z), problem.jacobian_rows, problem.jacobian_cols, (m, n))
    jac_fd = np.column_stack([(problem.constraints(z + e) - problem.constraints(z - e)) / (2 * eps)
                              for e in np.eye(n) * eps])
    assert np.abs(jac - jac_fd).max() < 1e-6 * max(1.0, np.abs(jac).max())
    lam = np.random.default_rng(3).normal(size=m)
    lower = _dense(problem.hessian(z, lam, 1.0), problem.hessian_rows, problem.hessian_cols,
                   (n, n))

    def lagrangian_gradient(z):
        jac = _dense(problem.jacobian(z), problem.jacobian_rows, problem.jacobian_cols, (m, n))
        return problem.gradient(z) + jac.T @ lam

    hess_fd = np.column_stack([(lagrangian_gradient(z + e) - lagrangian_gradient(z - e))
                               / (2 * eps) for e in np.eye(n) * eps])
    hess = lower + np.tril(lower, -1).T
    assert np.abs(hess - hess_fd).max() < 1e-5 * max(1.0, np.abs(hess).max())
