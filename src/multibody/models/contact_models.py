"""Models with rigid impacts: a bouncing ball, Newton's cradle and the rimless wheel.

Each sets ``sys.contacts`` (:class:`multibody.contact.Impact`) on a System
of ``sympy.physics.mechanics``; the restitution (and friction) are constants
of the System, so a sweep or ``sys.constants`` can change them.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from ..contact import Impact
from ..system import System

__all__ = ["bouncing_ball", "derive_ball", "derive_cradle", "derive_rimless_wheel",
           "newtons_cradle", "rimless_wheel", "rimless_wheel_steady_speed"]


def derive_ball() -> SimpleNamespace:
    """A point mass over a floor: coordinates ``x, z``, speeds ``vx, vz``, gravity ``-g N.z``.

    Returns
    -------
    types.SimpleNamespace
        ``x, z, vx, vz, m, g, e, mu``, the frame ``N``, the points ``O, P``,
        ``kane`` and the floor's ``impact``.
    """
    x, z, vx, vz = me.dynamicsymbols("x z v_x v_z")
    m, g, e, mu = sm.symbols("m g e mu", nonnegative=True)
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", x * N.x + z * N.z)
    P.set_vel(N, vx * N.x + vz * N.z)
    kane = me.KanesMethod(N, [x, z], [vx, vz], kd_eqs=[x.diff() - vx, z.diff() - vz])
    kane.kanes_equations([me.Particle("ball", P, m)], [(P, -m * g * N.z)])
    impact = Impact(P, plane=(O, N.z), restitution=e, friction=mu, name="floor")
    return SimpleNamespace(x=x, z=z, vx=vx, vz=vz, m=m, g=g, e=e, mu=mu, N=N, O=O, P=P,
                           kane=kane, impact=impact)


def bouncing_ball(height: float = 1.0, restitution: float = 0.5, friction: float = 0.0,
                  vx0: float = 0.0, g: float = 9.81, duration: float = 3.0) -> System:
    """A ball dropped from ``height`` onto a floor, bouncing until it rests (Zeno).

    Its impacts come at ``t1 = sqrt(2 h / g)``, then after flights of
    ``2 e^n v1 / g``; they accumulate at ``t1 (1 + e) / (1 - e)``, where the
    ball comes to rest on the floor.

    Parameters
    ----------
    height : float, default 1.0
        The drop height (m).
    restitution : float, default 0.5
        The floor's coefficient ``e``.
    friction : float, default 0.0
        The floor's Coulomb coefficient.
    vx0 : float, default 0.0
        The ball's horizontal speed at the start (m/s).
    g : float, default 9.81
        Gravity (m/s²).
    duration : float, default 3.0
        The span of the 301 output times (s).

    Returns
    -------
    multibody.System
        With its constants, initial conditions, times and contacts set.

    Examples
    --------
    >>> sys = bouncing_ball(height=1.0, restitution=0.5)
    >>> _ = sys.integrate()
    >>> events = sys.results.events
    >>> round(float(events['t'].iloc[0]), 9)            # sqrt(2 / 9.81)
    0.451523641
    >>> events['event'].iloc[-1]                        # resting on the floor from there
    'rest'
    """
    model = derive_ball()
    sys = System(model.kane, constants={model.m: 1.0, model.g: g, model.e: restitution,
                                        model.mu: friction},
                 initial_conditions={model.z: height, model.vx: vx0},
                 times=np.linspace(0.0, duration, 301))
    sys.contacts = [model.impact]
    return sys


def derive_cradle(n: int = 5) -> SimpleNamespace:
    """``n`` pendulums in a row, each a sphere of radius ``r`` on a string ``l``, touching.

    Pendulum ``i`` hangs from ``(2 r i, 0, 0)`` at angle ``theta_i`` from
    the vertical (in the x-z plane); neighbours are an :class:`Impact` of
    two spheres (``distance = 2 r``).
    """
    if n < 2:
        raise ValueError(f"Newton's cradle needs at least 2 balls, not {n}")
    theta = me.dynamicsymbols(f"theta1:{n + 1}")
    omega = me.dynamicsymbols(f"omega1:{n + 1}")
    m, g, l, r, e = sm.symbols("m g l r e", positive=True)
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    balls, particles, loads = [], [], []
    for i in range(n):
        pivot = O.locatenew(f"A{i + 1}", 2 * r * i * N.x)
        pivot.set_vel(N, 0)
        frame = N.orientnew(f"B{i + 1}", "Axis", (theta[i], N.y))
        frame.set_ang_vel(N, omega[i] * N.y)
        ball = pivot.locatenew(f"P{i + 1}", -l * frame.z)
        ball.v2pt_theory(pivot, N, frame)
        balls.append(ball)
        particles.append(me.Particle(f"ball{i + 1}", ball, m))
        loads.append((ball, -m * g * N.z))
    kane = me.KanesMethod(N, list(theta), list(omega),
                          kd_eqs=[q.diff() - w for q, w in zip(theta, omega)])
    kane.kanes_equations(particles, loads)
    impacts = [Impact((balls[i], balls[i + 1]), distance=2 * r, restitution=e)
               for i in range(n - 1)]
    return SimpleNamespace(theta=theta, omega=omega, m=m, g=g, l=l, r=r, e=e, N=N, O=O,
                           balls=balls, kane=kane, impacts=impacts)


def newtons_cradle(n: int = 5, lifted: int = 1, angle: float = 0.5, restitution: float = 1.0,
                   duration: float = 4.0) -> System:
    """Newton's cradle: the first ``lifted`` balls released from ``angle`` (rad).

    With ``e = 1`` and equal masses each impact passes the speed along the
    row: as many balls leave at the far end, with the speed that came in.

    Parameters
    ----------
    n : int, default 5
        How many balls, at least 2.
    lifted : int, default 1
        How many balls are pulled back at the start.
    angle : float, default 0.5
        Their angle from the vertical (rad).
    restitution : float, default 1.0
        The coefficient ``e`` between neighbours.
    duration : float, default 4.0
        The span of the 401 output times (s).

    Returns
    -------
    multibody.System
        With its constants, initial conditions, times and contacts set.

    Raises
    ------
    ValueError
        For fewer than 2 balls.

    Examples
    --------
    >>> sys = newtons_cradle(n=3)
    >>> _ = sys.integrate()
    >>> list(sys.results.events['contact'][:2])   # ball 1 hits 2, which hits 3
    ['P1-P2', 'P2-P3']
    """
    model = derive_cradle(n)
    initial = dict.fromkeys(model.theta[:lifted], angle)     # theta > 0: towards -x, away
    sys = System(model.kane, constants={model.m: 0.1, model.g: 9.81, model.l: 1.0,
                                        model.r: 0.02, model.e: restitution},
                 initial_conditions=initial, times=np.linspace(0.0, duration, 401))
    sys.contacts = model.impacts
    return sys


def derive_rimless_wheel(spokes: int = 8, slope: float = 0.1) -> SimpleNamespace:
    """A rimless wheel on a slope: a mass ``m`` at the hub, ``spokes`` massless spokes ``l``.

    Coordinates: the hub's position ``x, y`` along and normal to the slope
    (the frame ``S``, tilted down by ``slope`` rad from ``N``; ``x`` runs
    downhill) and the wheel's angle ``theta`` (positive rolling downhill),
    with the moment of inertia ``I`` about the hub. Each spoke's foot is an
    :class:`Impact` on the slope with restitution 0 (a foot that lands
    stays) and friction ``mu`` (it sticks). The slope is a number: a
    resting foot's friction needs the plane's directions in numbers.
    """
    if spokes < 3:
        raise ValueError(f"a rimless wheel needs at least 3 spokes, not {spokes}")
    x, y, theta = me.dynamicsymbols("x y theta")
    vx, vy, w = me.dynamicsymbols("v_x v_y omega")
    m, g, l, I, mu = sm.symbols("m g l I mu", positive=True)
    N = me.ReferenceFrame("N")
    S = N.orientnew("S", "Axis", (-sm.Float(slope), N.z))
    O = me.Point("O")
    O.set_vel(N, 0)
    hub = O.locatenew("H", x * S.x + y * S.y)
    hub.set_vel(N, vx * S.x + vy * S.y)
    W = S.orientnew("W", "Axis", (-theta, S.z))
    W.set_ang_vel(N, -w * S.z)
    feet = []
    for k in range(spokes):
        angle = 2 * sm.pi * k / spokes
        foot = hub.locatenew(f"F{k}", l * (sm.cos(angle) * -W.y + sm.sin(angle) * W.x))
        foot.v2pt_theory(hub, N, W)
        feet.append(foot)
    body = me.RigidBody("wheel", hub, W, m, (me.inertia(W, 0, 0, I), hub))
    kane = me.KanesMethod(N, [x, y, theta], [vx, vy, w],
                          kd_eqs=[x.diff() - vx, y.diff() - vy, theta.diff() - w])
    kane.kanes_equations([body], [(hub, -m * g * N.y)])
    impacts = [Impact(foot, plane=(O, S.y), restitution=0, friction=mu, name=f"foot{k}")
               for k, foot in enumerate(feet)]
    return SimpleNamespace(x=x, y=y, theta=theta, vx=vx, vy=vy, omega=w, m=m, g=g, l=l, I=I,
                           mu=mu, N=N, S=S, O=O, hub=hub, feet=feet, W=W, kane=kane,
                           impacts=impacts)


def rimless_wheel_steady_speed(spokes: int, slope: float, g: float = 9.81, l: float = 1.0,
                               inertia: float = 0.0, m: float = 1.0) -> float:
    """The wheel's angular speed just after each impact on its limit cycle (McGeer 1990).

    With ``alpha = pi / spokes`` and ``k = I / (m l²)``, an impact keeps the
    angular momentum about the new foot: ``w⁺ = r w⁻``, ``r = (cos 2 alpha +
    k) / (1 + k)``; a step from ``-alpha`` to ``alpha`` about the stance foot
    gains ``w² += beta = 4 g sin(alpha) sin(slope) / (l (1 + k))``. The fixed
    point: ``w⁺² = r² beta / (1 - r²)``.
    """
    alpha = np.pi / spokes
    k = inertia / (m * l**2)
    r = (np.cos(2 * alpha) + k) / (1 + k)
    beta = 4 * g * np.sin(alpha) * np.sin(slope) / (l * (1 + k))
    return float(np.sqrt(r**2 * beta / (1 - r**2)))


def rimless_wheel(spokes: int = 8, slope: float = 0.1, speed: float = 1.5,
                  duration: float = 10.0, inertia: float = 0.01) -> System:
    """A rimless wheel walking down a slope, from one foot down at angular speed ``speed``.

    Foot 0 is on the slope, the hub behind it by half the angle between
    spokes (an impact just made), pivoting about it. The stance foot sticks
    (friction 10, restitution 0); the wheel settles on McGeer's limit cycle
    (:func:`rimless_wheel_steady_speed`).

    Parameters
    ----------
    spokes : int, default 8
        How many spokes (of length 1 m).
    slope : float, default 0.1
        The slope's angle (rad).
    speed : float, default 1.5
        The wheel's angular speed at the start (rad/s).
    duration : float, default 10.0
        The span of the 1001 output times (s).
    inertia : float, default 0.01
        The wheel's moment of inertia about the hub (kg m²; the hub's mass is 1 kg).

    Returns
    -------
    multibody.System
        With its constants, initial conditions, times and contacts set.

    Examples
    --------
    >>> sys = rimless_wheel(spokes=6, duration=2.0)
    >>> len(sys.contacts), sys.states[:3]
    (6, [x(t), y(t), theta(t)])
    """
    model = derive_rimless_wheel(spokes, slope)
    alpha = np.pi / spokes
    values = {model.m: 1.0, model.g: 9.81, model.l: 1.0, model.I: inertia, model.mu: 10.0}
    # Hub where foot 0 touches at theta = -alpha, moving so that the foot stands still.
    theta0 = -alpha
    foot = model.feet[0].pos_from(model.hub).express(model.S)
    at = {model.theta: theta0, **values}
    r = [float(foot.dot(model.S.x).subs(at)), float(foot.dot(model.S.y).subs(at))]
    # v_foot = v_hub + omega x r = 0, with the wheel's angular velocity -w S.z.
    v_hub = (-speed * r[1], speed * r[0])
    sys = System(model.kane, constants=values,
                 initial_conditions={model.x: -r[0], model.y: -r[1], model.theta: theta0,
                                     model.vx: v_hub[0], model.vy: v_hub[1],
                                     model.omega: speed},
                 times=np.linspace(0.0, duration, 1001))
    sys.contacts = model.impacts
    return sys
