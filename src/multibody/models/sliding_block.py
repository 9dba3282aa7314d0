"""A block sliding to rest on a compliant floor with friction: Coulomb's stopping distance.

A point mass ``m`` in the vertical plane (``x`` along the floor, ``y`` up,
speeds ``vx, vy``) under gravity ``g``, on the floor ``y = 0`` through a
compliant :class:`~multibody.contact.Contact` (stiffness ``k``, damping
``c``, friction ``mu``, slip speed ``v_s``). Started at its resting
penetration ``m g / k`` with speed ``v0`` along the floor, it stops after
``v0² / (2 mu g)`` at ``t = v0 / (mu g)`` and stays (Coulomb), within the
regularization's error: the regularized law ``mu F_n v / sqrt(v² + v_s²)``
stops it after exactly :func:`regularized_distance`.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from ..contact import Contact
from ..system import System

__all__ = ["derive", "sliding_block", "coulomb_distance", "regularized_distance"]


def derive() -> SimpleNamespace:
    """Kane's method for the block, and its floor contact (all constants symbols).

    Returns
    -------
    types.SimpleNamespace
        ``x, y, vx, vy``, the constants ``m, g, k, c, mu, v_s``, the frame
        ``N``, the points ``O`` (on the floor) and ``P`` (the block),
        ``kane`` and ``contact``.
    """
    x, y, vx, vy = me.dynamicsymbols("x y vx vy")
    m, g, k, c, mu, v_s = sm.symbols("m g k c mu v_s")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", x * N.x + y * N.y)
    P.set_vel(N, vx * N.x + vy * N.y)
    kane = me.KanesMethod(N, [x, y], [vx, vy], kd_eqs=[x.diff() - vx, y.diff() - vy])
    kane.kanes_equations([me.Particle("block", P, m)], [(P, -m * g * N.y)])
    contact = Contact(P, plane=(O, N.y), stiffness=k, damping=c, friction=mu,
                      slip_speed=v_s, name="floor")
    return SimpleNamespace(x=x, y=y, vx=vx, vy=vy, m=m, g=g, k=k, c=c, mu=mu, v_s=v_s,
                           N=N, O=O, P=P, kane=kane, contact=contact)


def sliding_block(m: float = 1.0, g: float = 9.81, mu: float = 0.5, v0: float = 2.0,
                  k: float = 1e5, c: float = 1e4, slip_speed: float = 1e-3,
                  duration: float | None = None) -> System:
    """A configured sliding block, started at rest on the floor vertically, ``v0`` along it.

    Over ``duration`` (default twice the stopping time ``v0 / (mu g)``) at 401
    times. Its outputs include ``floor_penetration``, ``floor_normal_force``
    and ``floor_friction_force``.

    Examples
    --------
    >>> sys = sliding_block()
    >>> x = sys.integrate(method='Radau')
    >>> d = coulomb_distance(2.0, 0.5, 9.81)          # 0.4077 m
    >>> bool(abs(x[-1, 0] - d) < 1e-3), bool(abs(x[-1, 2]) < 1e-6)
    (True, True)
    """
    model = derive()
    sys = System(model.kane, initial_conditions={model.x: 0.0, model.y: -m * g / k,
                                                 model.vx: v0, model.vy: 0.0})
    sys.contacts = [model.contact]
    sys.constants = {model.m: m, model.g: g, model.k: k, model.c: c, model.mu: mu,
                     model.v_s: slip_speed}
    end = 2.0 * v0 / (mu * g) if duration is None else duration
    sys.times = np.linspace(0.0, end, 401)
    return sys


def coulomb_distance(v0: float, mu: float, g: float) -> float:
    """``v0² / (2 mu g)``: how far Coulomb friction lets a block at ``v0`` slide."""
    return v0**2 / (2.0 * mu * g)


def regularized_distance(v0: float, mu: float, g: float, slip_speed: float) -> float:
    """How far the regularized friction ``mu m g v / sqrt(v² + v_s²)`` lets it slide.

    ``(1 / (mu g)) ∫₀^v0 sqrt(v² + v_s²) dv``, which exceeds
    :func:`coulomb_distance` by about ``v_s² (1 + 2 ln(2 v0 / v_s)) / (4 mu g)``.
    """
    a = slip_speed
    return (v0 * np.hypot(v0, a) + a**2 * np.arcsinh(v0 / a)) / (2.0 * mu * g)
