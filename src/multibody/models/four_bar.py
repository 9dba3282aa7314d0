"""A planar four-bar linkage under gravity: the classic closed kinematic loop.

Three uniform rods, the crank (length ``a``, angle ``q1`` from the ground
link), the coupler (``b``, ``q2``) and the rocker (``c``, ``q3``), all angles
absolute from ``N.x``; the crank pivots at ``O`` and the rocker at ``Q``, a
distance ``d`` (the ground link) along ``N.x``. Closing the loop gives two
configuration constraints,

.. math::

    a \\cos q_1 + b \\cos q_2 - c \\cos q_3 - d = 0, \\qquad
    a \\sin q_1 + b \\sin q_2 - c \\sin q_3 = 0,

so ``q2, q3`` are dependent coordinates and ``u2, u3`` dependent speeds (the
velocity constraints are the loop closure's time derivative). ``d`` appears
only in the configuration constraints, not in the equations of motion: it is
still a constant of the system. With ``a = 1, b = 3, c = 2.5, d = 3`` the
crank turns fully (Grashof). A torque ``T`` drives the crank.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from ..system import System

__all__ = ["derive", "four_bar", "closed_form_angles"]


def derive() -> SimpleNamespace:
    """Kane's method for the four-bar.

    Returns
    -------
    types.SimpleNamespace
        ``q`` (q1, q2, q3), ``u`` (u1, u2, u3), the torque ``T``, the
        constants ``a, b, c, d, m_a, m_b, m_c, g``, the frames ``N, A, B, C``,
        the points ``O, Q, P1, P2, Ao, Bo, Co``, ``bodies``, ``loads`` and ``kane``.

    Examples
    --------
    >>> model = derive()
    >>> model.q
    (q1(t), q2(t), q3(t))
    """
    q1, q2, q3 = me.dynamicsymbols("q1:4")
    u1, u2, u3 = me.dynamicsymbols("u1:4")
    T = me.dynamicsymbols("T")
    a, b, c, d, ma, mb, mc, g = sm.symbols("a b c d m_a m_b m_c g")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (q1, N.z))
    B = N.orientnew("B", "Axis", (q2, N.z))
    C = N.orientnew("C", "Axis", (q3, N.z))
    A.set_ang_vel(N, u1 * N.z)
    B.set_ang_vel(N, u2 * N.z)
    C.set_ang_vel(N, u3 * N.z)
    O = me.Point("O")
    O.set_vel(N, 0)
    Q = O.locatenew("Q", d * N.x)
    Q.set_vel(N, 0)
    P1 = O.locatenew("P1", a * A.x)
    P2 = P1.locatenew("P2", b * B.x)
    Ao = O.locatenew("Ao", a / 2 * A.x)
    Bo = P1.locatenew("Bo", b / 2 * B.x)
    Co = Q.locatenew("Co", c / 2 * C.x)
    for point, base, frame in ((P1, O, A), (Ao, O, A), (P2, P1, B), (Bo, P1, B),
                               (Co, Q, C)):
        point.v2pt_theory(base, N, frame)
    closure = P2.pos_from(Q) - c * C.x
    configuration = [closure.dot(N.x), closure.dot(N.y)]
    rocker_tip = Q.locatenew("P2c", c * C.x)
    rocker_tip.v2pt_theory(Q, N, C)
    velocity = [(P2.vel(N) - rocker_tip.vel(N)).dot(N.x),
                (P2.vel(N) - rocker_tip.vel(N)).dot(N.y)]
    bodies = [me.RigidBody(name, mc_point, frame, mass,
                           (me.inertia(frame, 0, 0, mass * length ** 2 / 12), mc_point))
              for name, mc_point, frame, mass, length in (("crank", Ao, A, ma, a),
                                                          ("coupler", Bo, B, mb, b),
                                                          ("rocker", Co, C, mc, c))]
    loads = [(Ao, -ma * g * N.y), (Bo, -mb * g * N.y), (Co, -mc * g * N.y), (A, T * N.z)]
    t = me.dynamicsymbols._t
    kane = me.KanesMethod(N, [q1], [u1], kd_eqs=[q1.diff(t) - u1, q2.diff(t) - u2,
                                                   q3.diff(t) - u3],
                          q_dependent=[q2, q3], configuration_constraints=configuration,
                          u_dependent=[u2, u3], velocity_constraints=velocity)
    kane.kanes_equations(bodies, loads)
    return SimpleNamespace(q=(q1, q2, q3), u=(u1, u2, u3), T=T, a=a, b=b, c=c, d=d, m_a=ma,
                           m_b=mb, m_c=mc, g=g, N=N, A=A, B=B, C=C, O=O, Q=Q, P1=P1, P2=P2,
                           Ao=Ao, Bo=Bo, Co=Co, bodies=bodies, loads=loads, kane=kane)


#: The default lengths (m), masses (kg) and gravity.
DEFAULTS = {"a": 1.0, "b": 3.0, "c": 2.5, "d": 3.0, "m_a": 1.0, "m_b": 3.0, "m_c": 2.5,
            "g": 9.81}


def closed_form_angles(q1: float, a: float, b: float, c: float, d: float,
                       branch: int = 1) -> tuple[float, float]:
    """The coupler and rocker angles ``(q2, q3)`` for crank angle ``q1``, by the law of cosines.

    ``branch`` (+1 or -1) picks one of the two assemblies (the coupler-rocker
    joint above or below the line from the crank tip to ``Q``).

    Parameters
    ----------
    q1 : float
        The crank angle (rad).
    a, b, c, d : float
        The crank, coupler, rocker and ground link lengths.
    branch : {1, -1}, default 1
        Which assembly.

    Returns
    -------
    tuple of float
        ``(q2, q3)`` (rad).

    Examples
    --------
    The assembly :func:`four_bar` starts from (``a, b, c, d = 1, 3, 2.5, 3``):

    >>> [round(angle, 6) for angle in closed_form_angles(1.0, 1.0, 3.0, 2.5, 3.0)]
    [0.585642, 1.554646]
    """
    p1 = np.array([a * np.cos(q1), a * np.sin(q1)])
    to_q = np.array([d, 0.0]) - p1
    e = np.hypot(*to_q)
    base = np.arctan2(to_q[1], to_q[0])
    alpha = np.arccos((b ** 2 + e ** 2 - c ** 2) / (2 * b * e))
    q2 = base + branch * alpha
    p2 = p1 + b * np.array([np.cos(q2), np.sin(q2)])
    q3 = np.arctan2(p2[1], p2[0] - d)
    return float(q2), float(q3)


def four_bar(model: SimpleNamespace | None = None, q1: float = 1.0, u1: float = 0.0,
             duration: float = 10.0) -> System:
    """The four-bar released from crank angle ``q1`` (rad) with crank rate ``u1``, ``T = 0``.

    The initial conditions hold every state, the dependent ones solved with
    :meth:`~multibody.System.consistent_initial_conditions` on the assembly
    with the coupler-rocker joint above the line from the crank tip to ``Q``.
    After changing ``q1`` or ``u1``, solve again (or remove ``q2, q3, u2, u3``
    from the initial conditions and give a guess): given dependent states
    that violate the constraints are an error.

    Parameters
    ----------
    model : types.SimpleNamespace, optional
        What :func:`~multibody.models.four_bar.derive` returned, to reuse a derivation.
    q1, u1 : float
        The crank's initial angle (rad) and rate (rad/s).
    duration : float, default 10.0
        Seconds of output times.

    Returns
    -------
    multibody.System
        Ready to ``integrate()``.

    Examples
    --------
    >>> sys = four_bar()
    >>> 'd' in [str(s) for s in sys.constants_symbols]      # only in the constraints
    True
    >>> state = sys.consistent_initial_conditions(guess={'q2': 0.5, 'q3': 1.5})
    >>> round(state[sys.coordinates[1]], 6), round(state[sys.coordinates[2]], 6)
    (0.585642, 1.554646)
    """
    m = derive() if model is None else model
    constants = {getattr(m, name): value for name, value in DEFAULTS.items()}
    q = m.q
    sys = System(m.kane, constants=constants, specifieds={m.T: 0.0},
                 initial_conditions={q[0]: q1, m.u[0]: u1},
                 times=np.linspace(0.0, duration, round(50 * duration) + 1))
    # Start Newton on the upper assembly: from zero the Jacobian is singular.
    lengths = (DEFAULTS["a"], DEFAULTS["b"], DEFAULTS["c"], DEFAULTS["d"])
    guess = dict(zip(q[1:], closed_form_angles(q1, *lengths)))
    state = sys.consistent_initial_conditions(guess={k: round(v, 1) for k, v in guess.items()})
    sys.initial_conditions = dict(state)
    return sys
