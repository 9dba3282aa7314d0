"""A planar chain of ``n`` pendulum links hanging from a cart: the scalable benchmark.

The cart (mass ``m_0``) slides along ``N.x`` at ``q_0``; link ``i`` (1..n) has
length ``l_i`` and a particle of mass ``m_i`` at its far end, and its angle
``q_i`` is measured from straight down (``-N.y``) about ``N.z``, absolute
(relative to ``N``, not to the link before). Gravity ``g`` acts along
``-N.y``. Optional inputs: a force ``F`` on the cart, and a torque ``T_i`` at
each joint (``T_1`` between cart and link 1, ``T_i`` between links ``i-1``
and ``i``, equal and opposite on the two).

The model is described with sympy's ``System`` and handed to multibody
unformed, so multibody forms the equations itself (:mod:`multibody.formulation`):
a 32-link chain goes from description to motion in seconds, where
``kanes_equations()`` alone takes about 25 s. ``derive(n, formed=True)``
forms them with SymPy instead (the classic path, for comparisons).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from ..system import System

__all__ = ["derive", "n_link_pendulum_on_cart"]


def derive(n: int, cart_force: bool = True, joint_torques: bool = False,
           formed: bool = False, v2pt: bool = True) -> SimpleNamespace:
    """The cart and ``n`` links, described (and with ``formed``, Kane's equations formed).

    Parameters
    ----------
    n : int
        Number of links, at least 1.
    cart_force : bool, default True
        Include the specified force ``F`` on the cart.
    joint_torques : bool, default False
        Include a specified torque ``T_i`` at each joint.
    formed : bool, default False
        Also form Kane's equations with SymPy (``kanes_equations()``; slow
        for big ``n``): ``kane`` is then the formed KanesMethod.
    v2pt : bool, default True
        Set each point's velocity with ``v2pt_theory``. With False the points
        are only located (``locatenew``) and their velocities are found from
        the positions when needed (SymPy's automatic ``Point.vel``; multibody
        finds them link by link): the same model, but SymPy's ``v2pt_theory``
        builds each whole velocity (O(n^2) over the chain, 2 minutes at 1000
        links) where this description takes seconds.

    Returns
    -------
    types.SimpleNamespace
        ``q, u`` (tuples of n + 1), ``m, l`` (tuples of constants; ``l[0]`` is
        unused, kept so ``l[i]`` is link ``i``'s length), ``g``, ``specifieds``,
        the frames ``N`` and ``links``, the points ``O`` and ``points`` (cart
        first), the ``bodies``, the ``loads``, ``system`` (a sympy
        ``System``, equations not formed) and ``kane`` (a formed KanesMethod
        with ``formed``, else None).

    Examples
    --------
    >>> model = derive(2)
    >>> model.q, model.kane is None          # formed=False: multibody forms them
    ((q0(t), q1(t), q2(t)), True)
    """
    if not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be a whole number of links >= 1, not {n!r}")
    q = tuple(me.dynamicsymbols(f"q0:{n + 1}"))
    u = tuple(me.dynamicsymbols(f"u0:{n + 1}"))
    m = tuple(sm.symbols(f"m0:{n + 1}"))
    lengths = tuple(sm.symbols(f"l1:{n + 1}"))
    l = (None, *lengths)
    g = sm.symbols("g")
    F = me.dynamicsymbols("F") if cart_force else None
    T = tuple(me.dynamicsymbols(f"T1:{n + 1}")) if joint_torques else ()

    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    cart = O.locatenew("P0", q[0] * N.x)
    cart.set_vel(N, u[0] * N.x)

    links, points = [], [cart]
    for i in range(1, n + 1):
        link = N.orientnew(f"A{i}", "Axis", (q[i], N.z))
        link.set_ang_vel(N, u[i] * N.z)
        point = points[-1].locatenew(f"P{i}", -lengths[i - 1] * link.y)
        if v2pt:
            point.v2pt_theory(points[-1], N, link)
        links.append(link)
        points.append(point)

    bodies = [me.Particle(f"particle{i}", p, m[i]) for i, p in enumerate(points)]
    loads = [(p, -m[i] * g * N.y) for i, p in enumerate(points)]
    if F is not None:
        loads.append((cart, F * N.x))
    for i, torque in enumerate(T, start=1):
        loads.append((links[i - 1], torque * N.z))
        if i > 1:
            loads.append((links[i - 2], -torque * N.z))
    kdes = [qi.diff() - ui for qi, ui in zip(q, u)]
    system = me.System(N, O)
    system.add_coordinates(*q)
    system.add_speeds(*u)
    system.add_kdes(*kdes)
    system.add_bodies(*bodies)
    system.add_loads(*loads)
    kane = None
    if formed:
        kane = me.KanesMethod(N, q, u, kd_eqs=kdes)
        kane.kanes_equations(bodies, loads=loads)
    specifieds = ((F,) if F is not None else ()) + T
    return SimpleNamespace(q=q, u=u, m=m, l=l, g=g, F=F, T=T, specifieds=specifieds, N=N,
                           links=links, O=O, points=points, bodies=bodies, loads=loads,
                           system=system, kane=kane)


def n_link_pendulum_on_cart(n: int, cart_force: bool = True,
                            joint_torques: bool = False) -> System:
    """A configured ``n``-link pendulum on a cart.

    Masses 1 kg, lengths 1 m, ``g = 9.81`` m/s², every link tilted 0.1 rad
    and at rest, zero inputs, 10 s at 1001 times.

    Parameters
    ----------
    n : int
        The number of links.
    cart_force : bool, default True
        A specified force on the cart.
    joint_torques : bool, default False
        A specified torque at each joint.

    Returns
    -------
    multibody.System
        Ready to ``integrate()``.

    Examples
    --------
    >>> sys = n_link_pendulum_on_cart(2)
    >>> len(sys.states), [str(s) for s in sys.specifieds_symbols]
    (6, ['F(t)'])
    """
    model = derive(n, cart_force, joint_torques)
    constants = dict.fromkeys(model.m, 1.0)
    constants.update(dict.fromkeys(model.l[1:], 1.0))
    constants[model.g] = 9.81
    return System(model.system, constants=constants,
                  specifieds=dict.fromkeys(model.specifieds, 0.0),
                  initial_conditions=dict.fromkeys(model.q[1:], 0.1),
                  times=np.linspace(0.0, 10.0, 1001))
