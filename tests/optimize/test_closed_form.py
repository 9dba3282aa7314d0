"""Minimum-effort rest-to-rest motions whose optimum is known exactly, at every method.

The block (x'' = F) moved over D in T: F = (6D/T²)(1 − 2t/T), cost 12 D²/T³,
x = D(3s² − 2s³) with s = t/T. The block on a unit spring (x'' = F − x):
F = a cos t + b sin t (the costate solves the same oscillator), a and b from
the two end conditions. The tables of error against nodes show each
method's order.
"""

import itertools

import numpy as np
import pytest
import sympy as sm
from scipy.integrate import quad

from multibody.optimize import METHODS, optimal_control

D, T = 1.0, 2.0
NODES = (11, 21, 41, 81)


def _solve(model, method, nodes, duration=T):
    problem = optimal_control(model.system, {model.F: (-100, 100)}, duration, nodes,
                              sm.Integral(model.F ** 2, model.t),
                              initial={model.x: 0, model.v: 0}, final={model.x: D, model.v: 0},
                              method=method)
    result = problem.solve(tol=1e-12)
    assert result.success, result.message
    return result


def _orders(errors):
    return [np.log2(a / b) for a, b in itertools.pairwise(errors)]


# Orders seen on the block: (objective, states). Backward Euler's and the
# midpoint rule's objective converge at second order (the rectangle rules' errors
# cancel on this problem); backward Euler's states only at first.
BLOCK_ORDERS = {"backward_euler": (2, 1), "midpoint": (2, 2), "trapezoid": (2, 2)}


@pytest.mark.parametrize("method", METHODS)
def test_block_move_converges_to_the_closed_form_at_the_order_of_the_method(block, method):
    cost = 12 * D ** 2 / T ** 3
    objective_errors, state_errors = [], []
    for nodes in NODES:
        result = _solve(block, method, nodes)
        s = result.times / T
        objective_errors.append(abs(result.objective - cost))
        state_errors.append(np.abs(result.states[:, 0] - D * (3 * s ** 2 - 2 * s ** 3)).max())
        if method == "hermite_simpson":
            force = 6 * D / T ** 2 * (1 - 2 * s)
            assert np.abs(result.controls[block.F] - force).max() < 1e-8
    if method == "hermite_simpson":
        # Cubic states and a linear force are in its space: exact at any nodes.
        assert max(objective_errors) < 1e-9 * cost
        assert max(state_errors) < 1e-9
        return
    want_objective, want_states = BLOCK_ORDERS[method]
    for errors, want in ((objective_errors, want_objective), (state_errors, want_states)):
        orders = _orders(errors)
        assert min(orders) > want - 0.3, (errors, orders)
        assert orders[-1] == pytest.approx(want, abs=0.15), (errors, orders)


def _spring_optimum(duration):
    """The exact minimum of ∫F² for x'' + x = F from rest at 0 to rest at D."""
    basis = (np.cos, np.sin)
    kernels = (lambda s: np.sin(duration - s), lambda s: np.cos(duration - s))
    rows = [[quad(lambda s, f=f, k=k: k(s) * f(s), 0, duration, epsabs=1e-14)[0] for f in basis]
            for k in kernels]
    a, b = np.linalg.solve(np.array(rows), [D, 0.0])
    cost = quad(lambda s: (a * np.cos(s) + b * np.sin(s)) ** 2, 0, duration, epsabs=1e-14)[0]
    return cost, (a, b)


SPRING_ORDERS = {"backward_euler": 1, "midpoint": 2, "trapezoid": 2, "hermite_simpson": 4}


@pytest.mark.parametrize("method", METHODS)
def test_spring_block_converges_at_the_order_of_the_method(spring_block, method):
    cost, (a, b) = _spring_optimum(T)
    nodes = (6, 11, 21) if method == "hermite_simpson" else NODES
    errors = []
    for n in nodes:
        result = _solve(spring_block, method, n)
        errors.append(abs(result.objective - cost))
        if method == "hermite_simpson" and n == nodes[-1]:
            force = a * np.cos(result.times) + b * np.sin(result.times)
            # The controls converge at second order (the states and cost at fourth).
            assert np.abs(result.controls[spring_block.F] - force).max() < 2e-3
    orders = _orders(errors)
    assert min(orders) > SPRING_ORDERS[method] - 0.2, (errors, orders)
    assert errors[-1] < {1: 0.05, 2: 3e-3, 4: 2e-6}[SPRING_ORDERS[method]] * cost
