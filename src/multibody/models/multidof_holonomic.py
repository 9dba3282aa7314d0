"""The seed: a block on a spring and damper carrying a compound and a simple pendulum.

Coordinates: ``q1`` the block's distance from the wall, ``q2`` the compound
pendulum's angle from vertical, ``q3`` the simple pendulum's angle from the
compound pendulum. Speeds: ``u1 = q1'``, ``u2`` the speed of the compound
pendulum's mass center along ``B.x``, ``u3 = q3'``. Gravity acts on the
pendulum and the bob, a spring ``k`` and damper ``c`` on the block, a torsion
spring ``kT`` between the pendulums, and the specified force ``F`` (on the
block) and torque ``T`` (on the compound pendulum).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from ..system import System

__all__ = ["derive", "multidof_holonomic", "seed_inputs"]


def derive(formed: bool = True) -> SimpleNamespace:
    """Derive the seed's equations with Kane's method, exactly as the seed does.

    Parameters
    ----------
    formed : bool, default True
        Call ``kanes_equations()`` as the seed does; with False the
        KanesMethod is returned unformed (``System(kane, bodies=...,
        loads=...)`` then has multibody form the equations).

    Returns
    -------
    types.SimpleNamespace
        ``q``, ``u`` (tuples of three), ``F``, ``T``, the constants ``k, c, ma,
        mb, mc, IB_bo, l, kT, g``, the frames ``N, B, C``, the points ``O, Pab,
        Bo, Pbc, Pc``, the ``bodies``, ``loads`` and the formed ``kane``.

    Examples
    --------
    >>> model = derive()
    >>> model.q, model.u
    ((q1(t), q2(t), q3(t)), (u1(t), u2(t), u3(t)))
    """
    q1, q2, q3 = me.dynamicsymbols("q1, q2, q3")
    u1, u2, u3 = me.dynamicsymbols("u1, u2, u3")
    F, T = me.dynamicsymbols("F, T")
    k, c, ma, mb, mc, IB_bo, l, kT, g = sm.symbols("k, c, m_a, m_b, m_c, I_{B_bo}, l, k_T, g")

    N = me.ReferenceFrame("N")
    B = N.orientnew("B", "Axis", (q2, N.z))
    C = B.orientnew("C", "Axis", (q3, N.z))

    O = me.Point("O")
    Pab = O.locatenew("P_{ab}", q1 * N.x)
    Bo = Pab.locatenew("B_o", -2 * l / 3 * B.y)
    Pbc = Pab.locatenew("P_{bc}", -l * B.y)
    Pc = Pbc.locatenew("P_c", -l * C.y)

    Pab.set_vel(N, Pab.pos_from(O).dt(N))
    Bo.v2pt_theory(Pab, N, B)
    Pbc.v2pt_theory(Pab, N, B)
    Pc.v2pt_theory(Pbc, N, C)

    u1_eq = sm.Eq(u1, Pab.vel(N).dot(N.x))
    u2_eq = sm.Eq(u2, Bo.vel(N).dot(B.x))
    u3_eq = sm.Eq(u3, C.ang_vel_in(B).dot(B.z))
    qdots = sm.solve([u1_eq, u2_eq, u3_eq], q1.diff(), q2.diff(), q3.diff())

    Pab.set_vel(N, Pab.vel(N).subs(qdots).simplify())
    Bo.set_vel(N, Bo.vel(N).subs(qdots).express(B).simplify())
    Pc.set_vel(N, Pc.vel(N).subs(qdots).simplify())
    B.set_ang_vel(N, B.ang_vel_in(N).subs(qdots).simplify())
    C.set_ang_vel(B, u3 * N.z)

    IB = me.inertia(B, 0, 0, IB_bo)
    loads = [(Pab, (F - k * q1 - c * qdots[q1.diff()]) * N.x),
             (Bo, -(mb * g) * N.y),
             (Pc, -(mc * g) * N.y),
             (B, (T + kT * q3) * N.z),
             (C, -kT * q3 * N.z)]
    kdes = [u1_eq.rhs - u1_eq.lhs, u2_eq.rhs - u2_eq.lhs, u3_eq.rhs - u3_eq.lhs]
    bodies = [me.Particle("block", Pab, ma),
              me.RigidBody("pendulum", Bo, B, mb, (IB, Bo)),
              me.Particle("bob", Pc, mc)]
    kane = me.KanesMethod(N, (q1, q2, q3), (u1, u2, u3), kd_eqs=kdes)
    if formed:
        kane.kanes_equations(bodies, loads=loads)
    return SimpleNamespace(q=(q1, q2, q3), u=(u1, u2, u3), F=F, T=T, k=k, c=c, ma=ma, mb=mb,
                           mc=mc, IB_bo=IB_bo, l=l, kT=kT, g=g, N=N, B=B, C=C, O=O, Pab=Pab,
                           Bo=Bo, Pbc=Pbc, Pc=Pc, bodies=bodies, loads=loads, kane=kane)


def seed_inputs(x: np.ndarray, t: float) -> np.ndarray:
    """The seed's final inputs: ``F = 5 sin(2 pi t)``, ``T = 10 cos(2 pi t)``.

    Parameters
    ----------
    x : numpy.ndarray
        The state, ignored (the ``f(x, t)`` signature of an input).
    t : float
        The time.

    Returns
    -------
    numpy.ndarray
        ``[F, T]``.

    Examples
    --------
    >>> seed_inputs(None, 0.0)
    array([ 0., 10.])
    """
    return np.array([5.0 * np.sin(2.0 * np.pi * t), 10.0 * np.cos(2.0 * np.pi * t)])


def multidof_holonomic(model: SimpleNamespace | None = None) -> System:
    """The seed system, configured as the seed configures it.

    Constants ``m_a = 1``, ``m_b = 2``, ``m_c = 1`` kg, ``g = 9.81`` m/s²,
    ``l = 2`` m, ``I_{B_bo} = 2`` kg m², ``c = 10`` kg/s, ``k = 60`` N/m,
    ``k_T = 10`` N m/rad; ``q1 = 1`` m, all else at rest; 500 times over 20 s;
    inputs :func:`~multibody.models.multidof_holonomic.seed_inputs`.

    Parameters
    ----------
    model : types.SimpleNamespace, optional
        What :func:`~multibody.models.multidof_holonomic.derive` returned, to reuse a derivation.

    Examples
    --------
    >>> sys = multidof_holonomic()
    >>> [str(s) for s in sys.states]
    ['q1(t)', 'q2(t)', 'q3(t)', 'u1(t)', 'u2(t)', 'u3(t)']
    """
    m = derive() if model is None else model
    q1, q2, q3 = m.q
    u1, u2, u3 = m.u
    return System(
        m.kane,
        constants={m.ma: 1.0, m.mb: 2.0, m.mc: 1.0, m.g: 9.81, m.l: 2.0, m.IB_bo: 2.0,
                   m.c: 10.0, m.k: 60.0, m.kT: 10.0},
        specifieds={(m.F, m.T): seed_inputs},
        initial_conditions={q1: 1.0, q2: 0.0, q3: 0.0, u1: 0.0, u2: 0.0, u3: 0.0},
        times=np.linspace(0.0, 20.0, num=500),
    )
