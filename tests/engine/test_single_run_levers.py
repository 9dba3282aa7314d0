"""A small run made fast keeps its answers: L D L^T, shared input numbers, a reused plan."""

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System
from multibody.integrators.simulation import prepare
from multibody.models import mass_spring_damper, multidof_holonomic
from multibody.models.mass_spring_damper import closed_form


def test_the_seeds_inputs_share_their_frequency_and_match_the_callbacks():
    """5 sin(2 pi t) and 10 cos(2 pi t): one parameter for 2 pi (one sincos in C),
    and the run equals the one that calls the Python function back at every step."""
    sys = multidof_holonomic()
    _, p, _, plan, _ = prepare(sys)
    assert sorted(plan.parameters.values()) == [5.0, 2 * np.pi, 10.0]
    (f_arg,) = plan.expressions[0].atoms(sm.sin)
    (t_arg,) = plan.expressions[1].atoms(sm.cos)
    assert f_arg.args == t_arg.args
    traced = sys.integrate(rtol=1e-12, atol=1e-12)
    sys.trace_inputs = False
    called = sys.integrate(rtol=1e-12, atol=1e-12)
    assert np.abs(traced - called).max() < 1e-9


def test_a_symmetric_mass_matrix_solved_without_square_roots_gives_the_closed_form():
    """Two masses on springs: a 2 x 2 symmetric M with off-diagonal terms (L D L^T)."""
    x1, x2, v1, v2 = me.dynamicsymbols("x1 x2 v1 v2")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P1 = O.locatenew("P1", x1 * N.x)
    P1.set_vel(N, v1 * N.x)
    P2 = P1.locatenew("P2", x2 * N.x)       # x2 relative to x1: M = [[2, 1], [1, 1]]
    P2.set_vel(N, (v1 + v2) * N.x)
    kane = me.KanesMethod(N, [x1, x2], [v1, v2], kd_eqs=[x1.diff() - v1, x2.diff() - v2])
    kane.kanes_equations([me.Particle("a", P1, 1.0), me.Particle("b", P2, 1.0)],
                         [(P1, -4.0 * x1 * N.x + 9.0 * x2 * N.x), (P2, -9.0 * x2 * N.x)])
    times = np.linspace(0.0, 5.0, 51)
    sys = System(kane, initial_conditions={x1: 0.0, x2: 0.1}, times=times)
    x = sys.integrate(rtol=1e-11, atol=1e-11)
    # Kane's equations here: M u' = -K q, M = [[2, 1], [1, 1]], K = diag(4, 9);
    # exactly, with the eigen-decomposition of the linear system
    M, K = np.array([[2.0, 1.0], [1.0, 1.0]]), np.diag([4.0, 9.0])
    system = np.block([[np.zeros((2, 2)), np.eye(2)],
                       [-np.linalg.solve(M, K), np.zeros((2, 2))]])
    w, V = np.linalg.eig(system)
    c = np.linalg.solve(V, np.array([0.0, 0.1, 0.0, 0.0]))
    exact = np.real((V * c) @ np.exp(np.outer(w, times)))
    assert np.abs(x - exact.T).max() < 1e-8


def test_a_reused_plan_sees_a_changed_gain_a_written_constant_and_an_edited_array():
    """The plan is reused only while nothing it depends on changed: a number a
    traced function reads, a constant written, an array of inputs edited in place."""
    sys = mass_spring_damper(c=0.0, k=4.0)
    (F,) = sys.specifieds_symbols
    gain = {"a": 0.0}
    sys.specifieds = {F: lambda x, t: gain["a"] * np.ones(1)}
    free = sys.integrate()
    assert np.abs(free[:, 0] - closed_form(sys.times, 1.0, 0.0, 4.0, 1.0, 0.0)).max() < 1e-7
    gain["a"] = 4.0                               # constant force 4: x = 1 (static), at rest
    assert np.abs(sys.integrate()[:, 0] - 1.0).max() < 1e-7
    gain["a"] = 0.0
    sys.constants["k"] = 1.0                       # x = cos t
    assert np.abs(sys.integrate()[:, 0] - np.cos(sys.times)).max() < 1e-7
    forces = np.zeros(1)
    sys.specifieds = {F: forces}
    assert np.abs(sys.integrate()[:, 0] - np.cos(sys.times)).max() < 1e-7
    forces[0] = 1.0                                # edited in place: x = 1 again
    assert np.abs(sys.integrate()[:, 0] - 1.0).max() < 1e-7
