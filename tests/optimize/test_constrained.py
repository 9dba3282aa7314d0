"""A constrained system (the four-bar): its constraints imposed at the start, kept by M u' = f.

Kane's M u' = f of a constrained system carries the velocity constraints'
time derivatives, so the configuration and velocity constraints are imposed
at the start only; along the motion they drift by the discretization's
error, which shrinks at the method's order.
"""

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody.models.four_bar import four_bar
from multibody.optimize import optimal_control


@pytest.fixture(scope="module")
def linkage():
    return four_bar(q1=1.0)


def _solve(system, method, nodes):
    eom = system.equations
    q1, u1, T = eom.coordinates[0], eom.speeds[0], eom.specifieds[0]
    problem = optimal_control(system, {T: (-50, 50)}, 2.0, nodes,
                              sm.Integral(T ** 2, me.dynamicsymbols._t),
                              initial={q1: 1.0, u1: 0}, final={q1: 1.5, u1: 0}, method=method)
    # The guess: the assembled start (the branch to stay on), the crank on a line.
    start = system.initial_conditions
    guess = {x: np.full(nodes, start[x]) for x in eom.states}
    guess[q1] = np.linspace(1.0, 1.5, nodes)
    result = problem.solve(guess)
    assert result.success, result.message
    return result


def _residuals(system, states):
    eom = system.equations
    exprs = [sm.sympify(c).xreplace(system.constants) for c in eom.constraint_expressions()]
    f = sm.lambdify(eom.states, exprs)
    return np.abs(np.array([f(*row) for row in states])).max()


@pytest.mark.parametrize(("method", "order"), [("hermite_simpson", 4), ("trapezoid", 2)])
def test_four_bar_constraints_drift_at_the_order_of_the_method(linkage, method, order):
    drifts = []
    for nodes in (21, 41):
        result = _solve(linkage, method, nodes)
        assert _residuals(linkage, result.states[:1]) < 1e-9    # imposed at the start
        drifts.append(_residuals(linkage, result.states))
    assert np.log2(drifts[0] / drifts[1]) > order - 0.3, drifts


def test_four_bar_resimulated_reaches_the_end(linkage):
    result = _solve(linkage, "hermite_simpson", 41)
    simulated = result.simulate(rtol=1e-9, atol=1e-9)
    assert abs(simulated.states[-1, 0] - 1.5) < 1e-3
    assert np.abs(simulated.states - result.states).max() < 1e-3
