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

    Examples
    --------
    >>> sys = newtons_cradle(n=3)
    >>> _ = sys.integrate()
    >>> list(sys.results.events['contact'][:2])   # ball 1 hits 2, which hits 3
    ['P1-P2', 'P2-P3']
    """
    model = derive_cradle(n)
    initial = {q: angle for q in model.theta[:lifted]}     # theta > 0: towards -x, away
    sys = System(model.kane, constants={model.m: 0.1, model.g: 9.81, model.l: 1.0,
                                        model.r: 0.02, model.e: restitution},
                 initial_conditions=initial, times=np.linspace(0.0, duration, 401))
    sys.contacts = model.impacts
    return sys


def derive_rimless_wheel(spokes: int = 8) -> SimpleNamespace:
    """A rimless wheel on a slope: a point mass ``m`` at the hub, ``spokes`` massless spokes.

    Coordinates: the hub's position ``x, y`` along and normal to the slope
    (the frame ``S``, tilted by ``gamma`` about ``N.z``) and the wheel's
    angle ``theta``; a moment of inertia ``I`` about the hub keeps the mass
    matrix regular. Each spoke's foot is an :class:`Impact` on the slope
    with restitution 0 (a foot that lands stays), and friction ``mu`` (it
    does not slip).
    """
    x, y, theta = me.dynamicsymbols("x y theta")
    vx, vy, w = me.dynamicsymbols("v_x v_y omega")
    m, g, l, I, gamma, mu = sm.symbols("m g l I gamma mu", positive=True)
    N = me.ReferenceFrame("N")
    S = N.orientnew("S", "Axis", (-gamma, N.z))    # x down the slope
    O = me.Point("O")
    O.set_vel(N, 0)
    hub = O.locatenew("H", x * S.x + y * S.y)
    hub.set_vel(N, vx * S.x + vy * S.y)
    W = S.orientnew("W", "Axis", (-theta, S.z))   # theta > 0 rolls down the slope
    W.set_ang_vel(N, -w * S.z)
    feet = []
    for k in range(spokes):
        angle = 2 * sm.pi * k / spokes
        spoke = sm.cos(angle) * (-W.y) + sm.sin(angle) * W.x
        foot = hub.locatenew(f"F{k}", l * spoke)
        foot.v2pt_theory(hub, N, W)
        feet.append(foot)
    body = me.RigidBody("wheel", hub, W, m, (me.inertia(W, 0, 0, I), hub))
    kane = me.KanesMethod(N, [x, y, theta], [vx, vy, w],
                          kd_eqs=[x.diff() - vx, y.diff() - vy, theta.diff() - w])
    gravity = -m * g * N.y
    kane.kanes_equations([body], [(hub, gravity)])
    impacts = [Impact(foot, plane=(O, S.y), restitution=0, friction=mu, name=f"foot{k}")
               for k, foot in enumerate(feet)]
    return SimpleNamespace(x=x, y=y, theta=theta, vx=vx, vy=vy, omega=w, m=m, g=g, l=l, I=I,
                           gamma=gamma, mu=mu, N=N, S=S, O=O, hub=hub, feet=feet, kane=kane,
                           impacts=impacts)


def rimless_wheel_steady_speed(spokes: int, slope: float, g: float = 9.81,
                               l: float = 1.0) -> float:
    """The hub's angular speed just after each impact on McGeer's limit cycle (point mass).

    With ``alpha = pi / spokes`` the half angle between spokes, each impact
    multiplies the angular speed by ``cos(2 alpha)``, and a step from
    ``-alpha`` to ``+alpha`` about the stance foot gains
    ``w² += (4 g / l) sin(alpha) sin(gamma)``; the fixed point is
    ``w² = (4 g / l) sin(alpha) sin(gamma) cos²(2 alpha) / (1 - cos²(2 alpha))``.
    """
    alpha = np.pi / spokes
    c2 = np.cos(2 * alpha) ** 2
    return float(np.sqrt(4 * g / l * np.sin(alpha) * np.sin(slope) * c2 / (1 - c2)))


def rimless_wheel(spokes: int = 8, slope: float = 0.1, speed: float = 1.5,
                  duration: float = 10.0, inertia: float = 0.0) -> System:
    """A rimless wheel walking down a slope, from one foot down at angular speed ``speed``.

    The stance foot sticks (friction 10, restitution 0): with a point mass at
    the hub (``inertia = 0``, held at 1e-9 to keep the mass matrix regular)
    the wheel settles on McGeer's limit cycle
    (:func:`rimless_wheel_steady_speed`).
    """
    model = derive_rimless_wheel(spokes)
    alpha = np.pi / spokes
    l = 1.0
    # Foot 0 on the slope, the wheel tilted back by alpha (about to vault over it).
    theta0 = -alpha
    foot0 = (l * np.sin(theta0), -l * np.cos(theta0))          # from the hub, in S
    hub = (-foot0[0], -foot0[1])
    v = (speed * l * np.cos(theta0), speed * l * np.sin(theta0))
    sys = System(model.kane, constants={model.m: 1.0, model.g: 9.81, model.l: l,
                                        model.I: max(inertia, 1e-9), model.gamma: slope,
                                        model.mu: 10.0},
                 initial_conditions={model.x: hub[0], model.y: hub[1], model.theta: theta0,
                                     model.vx: v[0], model.vy: v[1], model.omega: speed},
                 times=np.linspace(0.0, duration, 1001))
    sys.contacts = model.impacts
    return sys
