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


def _cartesian_pendulum():
    """A particle on a unit rod in x, y with x² + y² = l² (Lagrange's method, one multiplier)."""
    from multibody import System

    x, y, F = me.dynamicsymbols("x y F")
    m, g, l = sm.symbols("m g l")
    N = me.ReferenceFrame("N")
    P = me.Point("P")
    P.set_vel(N, x.diff() * N.x + y.diff() * N.y)
    particle = me.Particle("pa", P, m)
    particle.potential_energy = m * g * y
    lagrange = me.LagrangesMethod(me.Lagrangian(N, particle), [x, y],
                                  hol_coneqs=[x ** 2 + y ** 2 - l ** 2],
                                  forcelist=[(P, F * N.x)], frame=N)
    lagrange.form_lagranges_equations()
    return System(lagrange, constants={m: 1.0, g: 9.81, l: 1.0}), x, y, F


def _angle_pendulum():
    """The same particle on its angle (Kane's method): the horizontal force's torque F l cos θ."""
    from multibody import System

    th, w, F = me.dynamicsymbols("theta omega F")
    m, g, l = sm.symbols("m g l")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (th, N.z))
    A.set_ang_vel(N, w * N.z)
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", -l * A.y)
    P.v2pt_theory(O, N, A)
    kane = me.KanesMethod(N, [th], [w], kd_eqs=[th.diff() - w])
    kane.kanes_equations([me.Particle("pa", P, m)], [(P, -m * g * N.y + F * N.x)])
    return System(kane, constants={m: 1.0, g: 9.81, l: 1.0}), th, w, F


def test_lagrange_multipliers_give_the_minimal_coordinates_optimum():
    t = me.dynamicsymbols._t
    angle = 1.0
    system, th, w, F = _angle_pendulum()
    reference = optimal_control(system, [F], 2.0, 41, sm.Integral(F ** 2, t),
                                initial={th: 0, w: 0}, final={th: angle, w: 0}).solve(tol=1e-12)
    system, x, y, F = _cartesian_pendulum()
    xd = system.equations.speeds[0]
    problem = optimal_control(system, [F], 2.0, 41, sm.Integral(F ** 2, t),
                              initial={x: 0, xd: 0}, final={x: np.sin(angle), xd: 0},
                              bounds={y: (-1.5, 0)})
    guess = {x: np.sin(np.linspace(0, angle, 41)), y: -np.cos(np.linspace(0, angle, 41))}
    result = problem.solve(guess, tol=1e-12)
    assert result.success, result.message
    assert result.objective == pytest.approx(reference.objective, rel=1e-5)
    assert result.states[-1, 1] == pytest.approx(-np.cos(angle), abs=1e-5)
    drift = np.abs(result.states[:, 0] ** 2 + result.states[:, 1] ** 2 - 1).max()
    assert drift < 5e-5       # imposed at the start only: the discretization error
    with pytest.raises(NotImplementedError, match="Lagrange multipliers"):
        optimal_control(system, [F], 2.0, 11, sm.Integral(F ** 2, t), method="midpoint")
