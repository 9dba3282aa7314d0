"""A hanging chain of ``n`` rigid links in 3D, each joint spherical-like.

Link ``i`` (1..n) hangs from the far end of link ``i - 1`` (link 1 from the
fixed point ``O``); its orientation relative to the inertial frame ``N`` is
three successive body-fixed rotations ``q_i1`` (about x), ``q_i2`` (about
the new y), ``q_i3`` (about the new z), and its generalized speeds
``u_i1, u_i2, u_i3`` are the components of its angular velocity in its own
frame (so the kinematics ``q' = B(q)^-1 u`` are not trivial). The link has
length ``l_i`` along ``-A_i.y``, mass ``m_i`` at ``(d, -l_i/2, 0)`` in its
frame (``d`` off the axis) and a full central inertia with products
(``Ixx_i ... Izx_i``). Gravity ``g`` acts along ``-N.y``, and a specified
torque ``T_i`` can act about ``A_i.z`` between link ``i - 1`` and link ``i``.

The model is handed to multibody unformed (a sympy ``System``), so
multibody forms the equations (:mod:`multibody.formulation`).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from ..system import System

__all__ = ["derive", "chain_3d"]


def derive(n: int, joint_torques: bool = False, formed: bool = False) -> SimpleNamespace:
    """The chain of ``n`` links (with ``formed``, Kane's equations formed by SymPy).

    Parameters
    ----------
    n : int
        How many links.
    joint_torques : bool, default False
        A specified torque ``T_i`` at each joint, about link ``i``'s z axis.
    formed : bool, default False
        Form Kane's equations with SymPy (slow for big ``n``); else
        multibody forms them when a System is made.

    Returns
    -------
    types.SimpleNamespace
        ``q, u`` (tuples of ``3 n``: link 1's three, then link 2's, ...),
        ``m, l`` and ``inertia`` (per link: ``(Ixx, Iyy, Izz, Ixy, Iyz, Izx)``),
        ``d, g``, ``T``, the frames ``N`` and ``links``, the points ``O``,
        ``joints`` (the far end of each link) and ``centers``, the ``bodies``,
        the ``loads``, ``system`` (sympy ``System``, not formed) and ``kane``
        (formed with ``formed``, else None).

    Examples
    --------
    >>> derive(1).q
    (q1_1(t), q1_2(t), q1_3(t))
    """
    if not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be a whole number of links >= 1, not {n!r}")
    q = tuple(me.dynamicsymbols(f"q{i}_1:4") for i in range(1, n + 1))
    u = tuple(me.dynamicsymbols(f"u{i}_1:4") for i in range(1, n + 1))
    m = tuple(sm.symbols(f"m1:{n + 1}"))
    l = tuple(sm.symbols(f"l1:{n + 1}"))
    inertia = tuple(sm.symbols(f"Ixx{i} Iyy{i} Izz{i} Ixy{i} Iyz{i} Izx{i}")
                    for i in range(1, n + 1))
    d, g = sm.symbols("d g")
    T = tuple(me.dynamicsymbols(f"T1:{n + 1}")) if joint_torques else ()

    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    links, joints, centers, bodies, loads, kdes = [], [O], [], [], [], []
    for i in range(n):
        A = N.orientnew(f"A{i + 1}", "Body", q[i], "XYZ")
        w = A.ang_vel_in(N)
        kdes += [w.dot(A.x) - u[i][0], w.dot(A.y) - u[i][1], w.dot(A.z) - u[i][2]]
        A.set_ang_vel(N, u[i][0] * A.x + u[i][1] * A.y + u[i][2] * A.z)
        G = joints[-1].locatenew(f"G{i + 1}", d * A.x - l[i] / 2 * A.y)
        G.v2pt_theory(joints[-1], N, A)
        P = joints[-1].locatenew(f"P{i + 1}", -l[i] * A.y)
        P.v2pt_theory(joints[-1], N, A)
        ixx, iyy, izz, ixy, iyz, izx = inertia[i]
        body = me.RigidBody(f"link{i + 1}", G, A, m[i],
                            (me.inertia(A, ixx, iyy, izz, ixy, iyz, izx), G))
        links.append(A)
        joints.append(P)
        centers.append(G)
        bodies.append(body)
        loads.append((G, -m[i] * g * N.y))
    for i, torque in enumerate(T):
        loads.append((links[i], torque * links[i].z))
        if i > 0:
            loads.append((links[i - 1], -torque * links[i].z))
    q_flat = [x for qi in q for x in qi]
    u_flat = [x for ui in u for x in ui]
    system = me.System(N, O)
    system.add_coordinates(*q_flat)
    system.add_speeds(*u_flat)
    system.add_kdes(*kdes)
    system.add_bodies(*bodies)
    system.add_loads(*loads)
    kane = None
    if formed:
        kane = me.KanesMethod(N, q_flat, u_flat, kd_eqs=kdes)
        kane.kanes_equations(bodies, loads=loads)
    return SimpleNamespace(q=tuple(q_flat), u=tuple(u_flat), m=m, l=l, inertia=inertia, d=d,
                           g=g, T=T, N=N, links=links, O=O, joints=joints[1:],
                           centers=centers, bodies=bodies, loads=loads, system=system,
                           kane=kane)


def chain_3d(n: int, joint_torques: bool = False) -> System:
    """A configured chain of ``n`` links.

    Masses 1 kg, lengths 1 m, ``d = 0.05`` m, central inertias
    ``diag(0.09, 0.02, 0.09)`` kg m² with products ``0.004, 0.003, 0.002``,
    ``g = 9.81`` m/s²; every link starts at ``q = (0.1, 0.2, 0.3)`` rad, at
    rest; zero torques; 10 s at 1001 times.

    Parameters
    ----------
    n : int
        The number of links.
    joint_torques : bool, default False
        A specified torque ``T_i`` at each joint, about link ``i``'s z axis.

    Returns
    -------
    multibody.System
        Ready to ``integrate()``.

    Examples
    --------
    >>> sys = chain_3d(2)
    >>> len(sys.states), sys.integrate().shape
    (12, (1001, 12))
    """
    model = derive(n, joint_torques)
    constants = {model.g: 9.81, model.d: 0.05}
    for mi, li, (ixx, iyy, izz, ixy, iyz, izx) in zip(model.m, model.l, model.inertia):
        constants.update({mi: 1.0, li: 1.0, ixx: 0.09, iyy: 0.02, izz: 0.09, ixy: 0.004,
                          iyz: 0.003, izx: 0.002})
    ic: dict[sm.Basic, float] = {}
    for i in range(n):
        ic.update(zip(model.q[3 * i:3 * i + 3], (0.1, 0.2, 0.3)))
    return System(model.system, constants=constants,
                  specifieds=dict.fromkeys(model.T, 0.0), initial_conditions=ic,
                  times=np.linspace(0.0, 10.0, 1001))
