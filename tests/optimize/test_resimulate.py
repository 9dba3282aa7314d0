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
    for method, factor in (("trapezoid", 3.5), ("midpoint", 3.5), ("backward_euler", 1.8)):
        gaps = []
        for nodes in (11, 21, 41):
            problem = optimal_control(b.system, [b.F], 2.0, nodes, sm.Integral(b.F ** 2, b.t),
                                      initial={b.x: 0, b.v: 0}, final={b.x: 1, b.v: 0},
                                      method=method)
            result = problem.solve()
            gaps.append(result.gap())
        assert gaps[0] > factor * gaps[1] > factor ** 2 * gaps[2], (method, gaps)
