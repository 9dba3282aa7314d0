"""Two catalog optimal control problems, ready to ``solve()``, and the scenes that draw them.

:func:`pendulum_swing_up` is opty's gallery swing-up (the least effort that
brings a torque-limited pendulum from hanging to upright);
:func:`cart_double_pendulum_upright` is opty's gallery double pendulum on a
cart brought upright in the least time. Each returns an
:class:`~multibody.optimize.OptimalControlProblem`; :func:`scene` draws a
solved one's motion (:class:`~multibody.viz.Scene`, for the offline page).

Examples
--------
>>> problem = pendulum_swing_up(nodes=51)
>>> result = problem.solve(np.random.default_rng(0).normal(size=problem.n_variables))
>>> result.success, round(result.objective, 2), round(float(result.states[-1, 0]), 6)
(True, 9.32, 3.141593)
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from ..optimize import OptimalControlProblem, OptimalControlResult
from ..system import System

__all__ = ["pendulum_swing_up", "cart_double_pendulum_upright", "scene", "pendulum_model",
           "cart_double_pendulum_model"]

#: opty's objective for the swing-up at 501 nodes with backward Euler (its gallery).
SWING_UP_OPTIMUM = 15.64155362
#: The least time of opty's gallery cart problem at 300 nodes, backward Euler (299 h).
CART_LEAST_TIME = 299 * 0.0074267048


def pendulum_model() -> SimpleNamespace:
    """The swing-up's pendulum: ``I θ'' + m g d sin θ = T``, ``I = m = d = 1``, ``g = 9.81``.

    Returns
    -------
    types.SimpleNamespace
        ``system`` (a :class:`~multibody.System`, the constants set), ``kane``,
        the states ``theta``, ``omega``, the torque ``T`` and the constants
        ``m, g, d, I``.

    Examples
    --------
    >>> model = pendulum_model()
    >>> model.system.states
    [theta(t), omega(t)]
    """
    theta, omega, T = me.dynamicsymbols("theta omega T")
    m, g, d, I = sm.symbols("m g d I")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (theta, N.z))
    A.set_ang_vel(N, omega * N.z)
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", -d * A.y)
    P.v2pt_theory(O, N, A)
    bob = me.RigidBody("bob", P, A, m, (me.inertia(A, 0, 0, I - m * d ** 2), P))
    kane = me.KanesMethod(N, [theta], [omega], kd_eqs=[theta.diff() - omega])
    kane.kanes_equations([bob], [(P, -m * g * N.y), (A, T * N.z)])
    system = System(kane, constants={m: 1.0, g: 9.81, d: 1.0, I: 1.0})
    return SimpleNamespace(system=system, kane=kane, theta=theta, omega=omega, T=T, m=m, g=g,
                           d=d, I=I, t=me.dynamicsymbols._t)


def pendulum_swing_up(nodes: int = 101, method: str | None = None,
                      duration: float = 10.0) -> OptimalControlProblem:
    """opty's pendulum swing-up: the least effort from hanging at rest to upright at rest.

    A pendulum of inertia ``I`` about its pivot, mass ``m`` at distance ``d``,
    ``I θ'' + m g d sin θ = T`` with ``I = m = d = 1``, ``g = 9.81``, is driven
    by a torque ``|T| <= 2`` N m, too weak to lift it in one go (``m g d`` is
    9.81): it must pump, swinging back and forth with growing amplitude, from
    ``θ = 0`` (hanging) at rest to ``θ = π`` (upright) at rest in 10 s, with
    the least ``∫ T² dt``. The problem has several local optima, and the
    guess picks one: from opty's random guess (normal, seed 0) Hermite–Simpson
    finds 9.31395 (9.3180 at 51 nodes, 9.31396 at 201, 9.31395 at 401: its
    fourth order shows) and the midpoint rule 9.3217 at 501 nodes; opty's own
    figure, 15.64155362 with backward Euler at 501 nodes, is another (backward
    Euler's numerical damping costs effort, and below about 300 nodes leaves
    ``|T| <= 2`` short of the top: infeasible). From the default guess (a
    straight line between the ends) Hermite–Simpson stops at 15.028 (101 nodes).

    Parameters
    ----------
    nodes : int, default 101
        Collocation nodes, both ends included.
    method : str, optional
        The collocation method (default: Hermite–Simpson).
    duration : float, default 10.0
        Seconds.

    Returns
    -------
    multibody.optimize.OptimalControlProblem
        States ``theta, omega``, control ``T``.

    Examples
    --------
    >>> problem = pendulum_swing_up(nodes=51)
    >>> [str(s) for s in problem.states], [str(c) for c in problem.controls]
    (['theta(t)', 'omega(t)'], ['T(t)'])
    """
    model = pendulum_model()
    theta, omega, T, t = model.theta, model.omega, model.T, model.t
    return model.system.optimal_control({T: (-2.0, 2.0)}, duration, nodes, sm.Integral(T ** 2, t),
                                  initial={theta: 0.0, omega: 0.0},
                                  final={theta: np.pi, omega: 0.0}, method=method)


def cart_double_pendulum_model() -> SimpleNamespace:
    """opty's gallery double pendulum on a cart: angles from ``N.x``, ``-π/2`` hanging.

    Returns
    -------
    types.SimpleNamespace
        ``system`` (the constants set: ``par_map``, as opty's script names
        them), ``kane``, ``states`` ``(q1, q2, q3, u1, u2, u3)``, the push
        ``F``, ``eom`` (opty's implicit form: the kinematical equations over
        ``fr + frstar``), ``t``, and the ends of the upright problem
        (``initial``, hanging at rest; ``final``, upright at rest).

    Examples
    --------
    >>> model = cart_double_pendulum_model()
    >>> model.eom.shape, len(model.states)
    ((6, 1), 6)
    """
    N, A1, A2 = sm.symbols("N A1 A2", cls=me.ReferenceFrame)
    O, P1, P2, P3 = sm.symbols("O P1 P2 P3", cls=me.Point)
    O.set_vel(N, 0)
    q1, q2, q3, u1, u2, u3, F = me.dynamicsymbols("q1 q2 q3 u1 u2 u3 F")
    lx, m1, m2, m3, g, iZZ1, iZZ2 = sm.symbols("lx m1 m2 m3 g iZZ1 iZZ2")
    A1.orient_axis(N, q2, N.z)
    A1.set_ang_vel(N, u2 * N.z)
    A2.orient_axis(N, q3, N.z)
    A2.set_ang_vel(N, u3 * N.z)
    P1.set_pos(O, q1 * N.x)
    P1.set_vel(N, u1 * N.x)
    P2.set_pos(P1, lx * A1.x)
    P2.v2pt_theory(P1, N, A1)
    P3.set_pos(P2, lx * A2.x)
    P3.v2pt_theory(P2, N, A2)
    bodies = [me.Particle("cart", P1, m1),
              me.RigidBody("link1", P2, A1, m2, (me.inertia(A1, 0, 0, iZZ1), P2)),
              me.RigidBody("link2", P3, A2, m3, (me.inertia(A2, 0, 0, iZZ2), P3))]
    loads = [(P1, F * N.x - m1 * g * N.y), (P2, -m2 * g * N.y), (P3, -m3 * g * N.y)]
    kd = [q1.diff() - u1, q2.diff() - u2, q3.diff() - u3]
    kane = me.KanesMethod(N, q_ind=[q1, q2, q3], u_ind=[u1, u2, u3], kd_eqs=kd)
    fr, frstar = kane.kanes_equations(bodies, loads=loads)
    par_map = {lx: 2.0, m1: 1.0, m2: 1.0, m3: 1.0, g: 9.81, iZZ1: 2.0, iZZ2: 2.0}
    initial = {q1: 0.0, q2: -np.pi / 2, q3: -np.pi / 2, u1: 0.0, u2: 0.0, u3: 0.0}
    final = {q2: np.pi / 2, q3: np.pi / 2, u1: 0.0, u2: 0.0, u3: 0.0}
    return SimpleNamespace(system=System(kane, constants=par_map), kane=kane,
                           states=(q1, q2, q3, u1, u2, u3), F=F, par_map=par_map,
                           eom=sm.Matrix(kd).col_join(fr + frstar), t=me.dynamicsymbols._t,
                           initial=initial, final=final)


def cart_double_pendulum_upright(nodes: int = 150, method: str | None = "backward_euler"
                                 ) -> OptimalControlProblem:
    """opty's double pendulum on a cart, brought from hanging to upright in the least time.

    A cart (1 kg) on a rail at ``q1``, pushed by a force ``|F| <= 150`` N, carries
    two links (1 kg, 2 m, ``iZZ = 2`` kg m² about their far ends' points) at
    absolute angles ``q2, q3`` from the rail (``-π/2`` hanging, ``π/2``
    upright). From hanging at rest at ``q1 = 0`` the chain must stand upright at
    rest, the cart anywhere within ``|q1| <= 5`` m, as soon as possible: the
    objective is the duration, free in 0.5 to 5 s. opty's gallery finds a least
    time of 2.2206 s (``h = 0.0074267`` at 300 nodes with backward Euler); here,
    from the default guess, 2.1864 s at 100 nodes and 2.2044 s at 150 (backward
    Euler's damping helps: coarser grids are faster). The cart swings the links
    back and forth, bang-bang in ``F``.

    Parameters
    ----------
    nodes : int, default 150
        Collocation nodes, both ends included.
    method : str, default 'backward_euler'
        The collocation method (opty's discretization).

    Returns
    -------
    multibody.optimize.OptimalControlProblem
        States ``q1, q2, q3, u1, u2, u3``, control ``F``, free duration.

    Examples
    --------
    >>> problem = cart_double_pendulum_upright(nodes=50)
    >>> problem.free_duration, [str(c) for c in problem.controls]
    (True, ['F(t)'])
    """
    model = cart_double_pendulum_model()
    return model.system.optimal_control({model.F: (-150.0, 150.0)}, (0.5, 5.0), nodes, "time",
                                        initial=model.initial, final=model.final,
                                        bounds={model.states[0]: (-5.0, 5.0)}, method=method)


def scene(result: OptimalControlResult, simulated: bool | None = None,
          frames_per_second: float = 30) -> Any:
    """A :class:`~multibody.viz.Scene` of a catalog problem's optimal motion.

    Parameters
    ----------
    result : multibody.optimize.OptimalControlResult
        A solved :func:`pendulum_swing_up` or :func:`cart_double_pendulum_upright`.
    simulated : bool, optional
        True: the scene of the system playing the found controls
        (``result.played_system()``, sampled at ``frames_per_second``): the
        motion the controls truly make, and a page that can be live
        (``save_html(path, live=True)``: a slider re-simulates it in the
        browser with the found controls played as a table of time);
        False: the collocated states at the nodes (a page that cannot be
        live). Default: the re-integrated motion where it stays within 0.01
        of the found states at the nodes (the swing-up), else the collocated
        one (the upright cart falls over when played open loop: an unstable
        motion amplifies the discretization's error).
    frames_per_second : float, default 30
        The page's frame rate, and the re-integrated motion's samples.

    Returns
    -------
    multibody.viz.Scene
        Then ``scene.save_html('motion.html', live=scene.system is not None)``.

    Examples
    --------
    >>> problem = pendulum_swing_up(nodes=101)
    >>> result = problem.solve(np.random.default_rng(0).normal(size=problem.n_variables))
    >>> page = scene(result)                # re-integrated: within 0.004 of the found states
    >>> page.system.specifieds[problem.controls[0]]
    Tabulated(quadratic, 101 times in [0, 10])
    >>> times, states, _, _ = page.trajectory()
    >>> round(float(states[-1, 0]), 2)      # the found torque lifts it to the top: pi
    3.14
    """
    from ..viz import Scene
    from ..viz.shapes import Cube, Cylinder, Sphere
    from ..viz.visualization_frame import VisualizationFrame

    names = [str(s) for s in result.problem.states]
    if simulated is None:
        simulated = result.gap() < 1e-2
    assert result.trajectory is not None
    constants = dict(result.trajectory.constants)
    symbols = list(result.problem.states)
    by_name = {str(s): s for s in constants}
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    if names == ["theta(t)", "omega(t)"]:
        theta = symbols[0]
        d = by_name["d"]
        A = N.orientnew("A", "Axis", (theta, N.z))
        frames = [VisualizationFrame("rod", A, O.locatenew("Rc", -d / 2 * A.y),
                                     Cylinder(d, 0.03, color="silver", name="rod")),
                  VisualizationFrame("bob", A, O.locatenew("P", -d * A.y),
                                     Sphere(0.12, color="crimson", name="bob"))]
        name = "pendulum swing-up"
    elif names[:3] == ["q1(t)", "q2(t)", "q3(t)"]:
        q1, q2, q3 = symbols[:3]
        lx = by_name["lx"]
        P1 = O.locatenew("P1", q1 * N.x)
        frames = [VisualizationFrame("cart", N, P1, Cube(0.4, color="steelblue", name="cart"))]
        joint = P1
        for i, q in enumerate((q2, q3), start=1):
            # The cylinder's axis is its frame's y: turned onto the link's x.
            rod = N.orientnew(f"rod{i}", "Axis", (q - sm.pi / 2, N.z))
            frames.append(VisualizationFrame(
                f"link{i}", rod, joint.locatenew(f"C{i}", lx / 2 * rod.y),
                Cylinder(lx, 0.04, color="silver", name=f"link{i}")))
            joint = joint.locatenew(f"J{i}", lx * rod.y)
            frames.append(VisualizationFrame(f"mass{i}", rod, joint,
                                             Sphere(0.12, color="crimson", name=f"mass{i}")))
        name = "double pendulum on a cart, upright in least time"
    else:
        raise ValueError("scene() draws the catalog's pendulum_swing_up and "
                         "cart_double_pendulum_upright results, not a problem of states "
                         f"{', '.join(names)}")
    if simulated:
        # The system playing the found controls: the page's Python result is its
        # integrate(), and a live page re-simulates it with the controls as a table.
        samples = max(2, round(result.duration * frames_per_second) + 1)
        return Scene(N, O, *frames, name=name, system=result.played_system(samples),
                     frames_per_second=frames_per_second)
    return Scene(N, O, *frames, name=name, times=np.asarray(result.times),
                 states_symbols=symbols, states_trajectories=np.asarray(result.states),
                 constants=constants, frames_per_second=frames_per_second)
