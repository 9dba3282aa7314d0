"""The found controls played into integrate() reach the requested end, closer with more nodes."""

import numpy as np
import sympy as sm

from multibody.optimize import optimal_control


def test_pendulum_swing_up_resimulated_reaches_the_top_at_fourth_order(pendulum):
    p = pendulum
    gaps = []
    for nodes in (101, 201):
        problem = optimal_control(p.system, {p.T: (-2, 2)}, 10.0, nodes,
                                  sm.Integral(p.T ** 2, p.t), initial={p.theta: 0, p.omega: 0},
                                  final={p.theta: np.pi, p.omega: 0})
        result = problem.solve(np.random.default_rng(0).normal(size=problem.n_variables))
        assert result.success, result.message
        simulated = result.simulate(rtol=1e-9, atol=1e-9)
        assert np.array_equal(simulated.times, result.times)
        gaps.append(np.abs(simulated.states[-1] - [np.pi, 0.0]).max())
    # An unstable end (upright), so the gaps are large; they shrink ~16 times a doubling.
    assert gaps[0] > 8 * gaps[1]
    assert gaps[-1] < 1e-3
    # The user's system is left as it was.
    assert p.system.specifieds == {} and p.system.initial_conditions == {}


def test_block_move_resimulated_with_each_method(block):
    b = block
    gaps: dict = {}
    for method in ("trapezoid", "midpoint", "backward_euler"):
        for nodes in (11, 21, 41):
            problem = optimal_control(b.system, [b.F], 2.0, nodes, sm.Integral(b.F ** 2, b.t),
                                      initial={b.x: 0, b.v: 0}, final={b.x: 1, b.v: 0},
                                      method=method)
            result = problem.solve(tol=1e-12)
            assert result.success, (method, nodes, result.message)
            gaps.setdefault(method, []).append(result.gap())
    # Held at the mean of its ends over each interval, the midpoint rule's force moves
    # the double integrator exactly as its equations say (to the integrator's tolerance).
    assert max(gaps["midpoint"]) < 1e-7, gaps
    for method, factor in (("trapezoid", 3.5), ("backward_euler", 1.8)):
        g = gaps[method]
        assert g[0] > factor * g[1] > factor ** 2 * g[2], (method, g)
