"""opty's double pendulum on a cart brought upright in the least time: a free duration.

From the gallery script's first guess, opty 1.5 (numpy backend) stops at
h = 0.0074325227 (benchmarks/OPTIMIZE.md); the solution found here must
satisfy opty's own constraints and be no worse.
"""

import numpy as np
import pytest
import sympy as sm

from multibody.models.problems import cart_double_pendulum_model
from multibody.optimize import optimal_control

NODES = 300


def test_double_pendulum_on_a_cart_in_least_time_beside_opty():
    model = cart_double_pendulum_model()
    eom, t, F, states, par_map = model.eom, model.t, model.F, model.states, model.par_map
    q1, initial, final = states[0], model.initial, model.final
    problem = optimal_control(model.system, {F: (-150, 150)},
                              (1e-6, float(NODES - 1)), NODES, "time", initial=initial,
                              final=final, bounds={q1: (-5, 5)}, method="backward_euler")
    guess = np.zeros(7 * NODES + 1)          # the gallery script's first guess
    guess[NODES:3 * NODES] = np.tile(np.linspace(-np.pi / 2, np.pi / 2, NODES), 2)
    guess[6 * NODES:7 * NODES] = 50.0
    guess[-1] = 0.01
    z0 = np.concatenate([guess[:7 * NODES].reshape(7, NODES).T.ravel(), [guess[-1] * 299]])
    result = problem.solve(z0)
    assert result.success, result.message
    h = result.duration / (NODES - 1)
    assert h <= 0.0074325227 + 1e-9
    opty = pytest.importorskip("opty")
    hs = sm.symbols("h")
    instance = (tuple(x.subs({t: 0}) - v for x, v in initial.items())
                + tuple(x.subs({t: (NODES - 1) * hs}) - v for x, v in final.items()))
    oracle = opty.Problem(lambda free: free[-1], lambda free: np.eye(len(free))[-1], eom,
                          states, NODES, hs, known_parameter_map=par_map,
                          instance_constraints=instance, time_symbol=t,
                          bounds={F: (-150.0, 150.0), q1: (-5.0, 5.0), hs: (0.0, 1.0)},
                          backend="numpy")
    free = np.concatenate([result.states.T.ravel(), result.controls[F], [h]])
    assert np.abs(oracle.con(free)).max() < 1e-7
