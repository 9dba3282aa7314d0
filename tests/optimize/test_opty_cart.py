"""opty's double pendulum on a cart brought upright in the least time: a free duration.

From the gallery script's first guess, opty 1.5 (numpy backend) stops at
h = 0.0074325227 (benchmarks/OPTIMIZE.md); the solution found here must
satisfy opty's own constraints and be no worse.
"""

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System
from multibody.optimize import optimal_control

NODES = 300


def _model():
    N, A1, A2 = sm.symbols("N A1, A2", cls=me.ReferenceFrame)
    t = me.dynamicsymbols._t
    O, P1, P2, P3 = sm.symbols("O P1 P2 P3", cls=me.Point)
    O.set_vel(N, 0)
    q1, q2, q3, u1, u2, u3, F = me.dynamicsymbols("q1 q2 q3 u1 u2 u3 F")
    lx, m1, m2, m3, g, iZZ1, iZZ2 = sm.symbols("lx, m1, m2, m3 g, iZZ1, iZZ2")
    A1.orient_axis(N, q2, N.z)
    A1.set_ang_vel(N, u2 * N.z)
    A2.orient_axis(N, q3, N.z)
    A2.set_ang_vel(N, u3 * N.z)
    P1.set_pos(O, q1 * N.x)
    P2.set_pos(P1, lx * A1.x)
    P2.v2pt_theory(P1, N, A1)
    P3.set_pos(P2, lx * A2.x)
    P3.v2pt_theory(P2, N, A2)
    bodies = [me.Particle("P1a", P1, m1),
              me.RigidBody("P2a", P2, A1, m2, (me.inertia(A1, 0, 0, iZZ1), P2)),
              me.RigidBody("P3a", P3, A2, m3, (me.inertia(A2, 0, 0, iZZ2), P3))]
    loads = [(P1, F * N.x - m1 * g * N.y), (P2, -m2 * g * N.y), (P3, -m3 * g * N.y)]
    kd = sm.Matrix([q1.diff(t) - u1, q2.diff(t) - u2, q3.diff(t) - u3])
    kane = me.KanesMethod(N, q_ind=[q1, q2, q3], u_ind=[u1, u2, u3], kd_eqs=kd)
    fr, frstar = kane.kanes_equations(bodies, loads=loads)
    par_map = {lx: 2.0, m1: 1.0, m2: 1.0, m3: 1.0, g: 9.81, iZZ1: 2.0, iZZ2: 2.0}
    return kane, kd.col_join(fr + frstar), t, F, (q1, q2, q3, u1, u2, u3), par_map


def test_double_pendulum_on_a_cart_in_least_time_beside_opty():
    kane, eom, t, F, states, par_map = _model()
    q1, q2, q3, u1, u2, u3 = states
    initial = {q1: 0.0, q2: -np.pi / 2, q3: -np.pi / 2, u1: 0.0, u2: 0.0, u3: 0.0}
    final = {q2: np.pi / 2, q3: np.pi / 2, u1: 0.0, u2: 0.0, u3: 0.0}
    problem = optimal_control(System(kane, constants=par_map), {F: (-150, 150)},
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
