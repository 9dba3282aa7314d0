"""A ball dropped on a compliant floor that comes to rest at the penetration (m g / k)^(1/n).

The ball's centre ``P`` (height ``y``, speed ``v``) under gravity, on the
floor ``y = 0`` through a :class:`~multibody.contact.Contact` of radius
``r``: Hertz's ``exponent=1.5`` by default, with Hunt–Crossley damping. It
bounces, loses energy to the damping at each contact, and rests where the
floor carries its weight: ``k δⁿ = m g``.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from ..contact import Contact
from ..system import System

__all__ = ["derive", "resting_ball", "resting_penetration"]


def derive(exponent: float = 1.5) -> SimpleNamespace:
    """Kane's method for the ball, and its floor contact (constants are symbols).

    Returns
    -------
    types.SimpleNamespace
        ``y, v``, the constants ``m, g, r, k, c``, the frame ``N``, the points
        ``O`` (on the floor) and ``P`` (the centre), ``kane`` and ``contact``.
    """
    y, v = me.dynamicsymbols("y v")
    m, g, r, k, c = sm.symbols("m g r k c")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", y * N.y)
    P.set_vel(N, v * N.y)
    kane = me.KanesMethod(N, [y], [v], kd_eqs=[y.diff() - v])
    kane.kanes_equations([me.Particle("ball", P, m)], [(P, -m * g * N.y)])
    contact = Contact(P, plane=(O, N.y), radius=r, stiffness=k, damping=c,
                      exponent=exponent, name="floor")
    return SimpleNamespace(y=y, v=v, m=m, g=g, r=r, k=k, c=c, N=N, O=O, P=P, kane=kane,
                           contact=contact)


def resting_ball(m: float = 0.1, g: float = 9.81, r: float = 0.02, k: float = 1e5,
                 c: float = 2e5, exponent: float = 1.5, height: float = 0.1,
                 duration: float = 3.0) -> System:
    """A configured ball dropped from ``height`` (of its lowest point), over ``duration``.

    Examples
    --------
    >>> sys = resting_ball()
    >>> _ = sys.integrate()
    >>> delta = sys.results['floor_penetration'][-1]
    >>> bool(abs(delta / resting_penetration(0.1, 9.81, 1e5, 1.5) - 1) < 1e-6)
    True
    """
    model = derive(exponent)
    sys = System(model.kane, initial_conditions={model.y: r + height, model.v: 0.0})
    sys.contacts = [model.contact]
    sys.constants = {model.m: m, model.g: g, model.r: r, model.k: k, model.c: c}
    sys.times = np.linspace(0.0, duration, 401)
    return sys


def resting_penetration(m: float, g: float, k: float, exponent: float) -> float:
    """``(m g / k)^(1/n)``: where the floor's ``k δⁿ`` carries the weight."""
    return (m * g / k) ** (1.0 / exponent)
