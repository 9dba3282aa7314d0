"""The Carvallo-Whipple bicycle with the benchmark parameters of Meijaard et al. (2007).

Four rigid bodies: the rear wheel ``R``, the rear frame with its rider ``B``,
the front frame (fork and handlebar) ``H`` and the front wheel ``F``; knife-
edge wheels rolling without slipping on level ground. Derived here with
Kane's method, in the coordinates of Moore (2012) and with its geometry
written in the benchmark's own parameters (wheelbase ``w``, trail ``c``, steer
axis tilt ``lambda``, wheel radii, mass centres ``(x, z)`` and inertia
tensors in the upright reference configuration, z down):

- ``q1, q2``: the rear contact point on the ground (``N.x``, ``N.y``);
  ``q3`` yaw, ``q4`` roll (lean), ``q5`` pitch of the rear frame (dependent:
  both wheels touch the ground, one configuration constraint), ``q6`` the
  rear wheel's angle, ``q7`` steer, ``q8`` the front wheel's angle.
- Speeds ``u3 ... u8 = q3' ... q8'``; ``q1' = -r_R (u5 + u6) cos q3`` and
  ``q2' = -r_R (u5 + u6) sin q3`` (the rear wheel rolls). The front contact
  point does not slip: three velocity constraints (two nonholonomic, one the
  derivative of the configuration constraint), so the yaw, pitch and front
  wheel rates ``u3, u5, u8`` are dependent and the roll, rear wheel and steer
  rates ``u4, u6, u7`` independent. Forward speed ``v = -r_R u6`` when upright.
- Inputs: a roll torque ``T_roll`` on the rear frame and a steer torque
  ``T_steer`` between the rear and front frames (Meijaard's ``T_phi``,
  ``T_delta``).

Linearized upright at speed ``v`` (:meth:`~multibody.System.linearize`),
the roll and steer rows and columns of the reduced model are the benchmark's
``[[0, I], [-M^-1 (g K0 + v^2 K2), -v M^-1 C1]]`` and its eigenvalues its
Table 2; the weave speed is 4.29238253634111 m/s and the capsize speed
6.02426201538837 m/s.

References
----------
J. P. Meijaard, J. M. Papadopoulos, A. Ruina, A. L. Schwab, "Linearized
dynamics equations for the balance and steer of a bicycle: a benchmark and
review", Proc. R. Soc. A 463 (2007) 1955-1982.
J. K. Moore, "Human control of a bicycle", PhD thesis, UC Davis (2012).
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import TYPE_CHECKING

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from ..system import System

if TYPE_CHECKING:
    from ..viz import Scene

__all__ = ["BENCHMARK", "derive", "whipple_bicycle", "scene"]

#: Meijaard et al. (2007), Table 1: the benchmark bicycle (SI units, z down).
BENCHMARK = {
    "w": 1.02, "c": 0.08, "lambda": np.pi / 10, "g": 9.81,
    "r_R": 0.3, "m_R": 2.0, "I_Rxx": 0.0603, "I_Ryy": 0.12,
    "x_B": 0.3, "z_B": -0.9, "m_B": 85.0,
    "I_Bxx": 9.2, "I_Byy": 11.0, "I_Bzz": 2.8, "I_Bxz": 2.4,
    "x_H": 0.9, "z_H": -0.7, "m_H": 4.0,
    "I_Hxx": 0.05892, "I_Hyy": 0.06, "I_Hzz": 0.00708, "I_Hxz": -0.00756,
    "r_F": 0.35, "m_F": 3.0, "I_Fxx": 0.1405, "I_Fyy": 0.28,
}


def derive() -> SimpleNamespace:
    """Derive the bicycle's equations with Kane's method (about 5 s).

    Returns
    -------
    types.SimpleNamespace
        ``q`` (q1 ... q8), ``u`` (u3 ... u8), the inputs ``T_roll``,
        ``T_steer``, ``constants`` (name -> symbol, the keys of
        :data:`BENCHMARK`), the frames ``N, A, B, C, D, E, F`` (yaw, roll,
        rear frame, rear wheel, front frame, front wheel), the points
        ``O`` (origin), ``dn, do, ce, fo, fn, co, eo`` (rear contact, rear
        wheel centre, steer axis point, front wheel centre, front contact,
        rear and front frame mass centres), the ``bodies``, ``loads``, the
        configuration constraint ``holonomic``, the velocity constraints
        and the formed ``kane``.

    Examples
    --------
    Not run here (about 5 s):

    >>> model = derive()                                  # doctest: +SKIP
    >>> len(model.kane.q)                                 # doctest: +SKIP
    7
    """
    q1, q2, q3, q4, q5, q6, q7, q8 = me.dynamicsymbols("q1:9")
    u3, u4, u5, u6, u7, u8 = me.dynamicsymbols("u3:9")
    T_roll, T_steer = me.dynamicsymbols("T_roll T_steer")
    p = {name: sm.Symbol(name) for name in BENCHMARK}
    w, c, lam, g, rR, rF = (p[k] for k in ("w", "c", "lambda", "g", "r_R", "r_F"))

    # The benchmark's geometry in Moore's terms: the perpendicular distances
    # of the wheel centres to the steer axis (d1, d3) and along it (d2), and
    # the mass centres in the rear and front frames (which are pitched by the
    # steer axis tilt lambda in the upright configuration).
    d1 = sm.cos(lam) * (c + w - rR * sm.tan(lam))
    d3 = -sm.cos(lam) * (c - rF * sm.tan(lam))
    d2 = (rR + d1 * sm.sin(lam) - rF + d3 * sm.sin(lam)) / sm.cos(lam)
    xb, zb = p["x_B"], p["z_B"] + rR
    xh, zh = p["x_H"] - w, p["z_H"] + rF
    l1, l2 = xb * sm.cos(lam) - zb * sm.sin(lam), xb * sm.sin(lam) + zb * sm.cos(lam)
    l3, l4 = xh * sm.cos(lam) - zh * sm.sin(lam), xh * sm.sin(lam) + zh * sm.cos(lam)

    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (q3, N.z))     # yaw
    B = A.orientnew("B", "Axis", (q4, A.x))     # roll
    C = B.orientnew("C", "Axis", (q5, B.y))     # pitch: the rear frame
    D = C.orientnew("D", "Axis", (q6, C.y))     # rear wheel
    E = C.orientnew("E", "Axis", (q7, C.z))     # steer: the front frame
    F = E.orientnew("F", "Axis", (q8, E.y))     # front wheel
    A.set_ang_vel(N, u3 * N.z)
    B.set_ang_vel(A, u4 * A.x)
    C.set_ang_vel(B, u5 * B.y)
    D.set_ang_vel(C, u6 * C.y)
    E.set_ang_vel(C, u7 * C.z)
    F.set_ang_vel(E, u8 * E.y)

    O = me.Point("O")
    dn = O.locatenew("dn", q1 * N.x + q2 * N.y)                   # rear contact
    do = dn.locatenew("do", -rR * B.z)                           # rear wheel centre
    ce = do.locatenew("ce", d1 * C.x)                            # on the steer axis
    fo = ce.locatenew("fo", d2 * E.z + d3 * E.x)                 # front wheel centre
    fn = fo.locatenew("fn", rF * E.y.cross(A.z).cross(E.y).normalize())  # front contact
    co = do.locatenew("co", l1 * C.x + l2 * C.z)                 # rear frame mass centre
    eo = fo.locatenew("eo", l3 * E.x + l4 * E.z)                 # front frame mass centre
    holonomic = fn.pos_from(dn).dot(A.z)

    # dn is here the rear wheel's material point in contact: at rest.
    dn.set_vel(N, 0)
    do.v2pt_theory(dn, N, D)
    co.v2pt_theory(do, N, C)
    ce.v2pt_theory(do, N, C)
    fo.v2pt_theory(ce, N, E)
    eo.v2pt_theory(fo, N, E)
    fn.v2pt_theory(fo, N, F)
    velocity = [fn.vel(N).dot(A.x), fn.vel(N).dot(A.y), fn.vel(N).dot(A.z)]

    # Inertia tensors given in the upright benchmark axes: frames fixed in C
    # and E that coincide with those axes when upright (pitch = lambda).
    Cb = C.orientnew("Cb", "Axis", (-lam, C.y))
    Eb = E.orientnew("Eb", "Axis", (-lam, E.y))
    rear_wheel = me.RigidBody("rear wheel", do, D, p["m_R"],
                              (me.inertia(D, p["I_Rxx"], p["I_Ryy"], p["I_Rxx"]), do))
    rear_frame = me.RigidBody("rear frame", co, C, p["m_B"],
                              (me.inertia(Cb, p["I_Bxx"], p["I_Byy"], p["I_Bzz"], 0, 0,
                                          p["I_Bxz"]), co))
    front_frame = me.RigidBody("front frame", eo, E, p["m_H"],
                               (me.inertia(Eb, p["I_Hxx"], p["I_Hyy"], p["I_Hzz"], 0, 0,
                                           p["I_Hxz"]), eo))
    front_wheel = me.RigidBody("front wheel", fo, F, p["m_F"],
                               (me.inertia(F, p["I_Fxx"], p["I_Fyy"], p["I_Fxx"]), fo))
    bodies = [rear_wheel, rear_frame, front_frame, front_wheel]
    loads = [(co, p["m_B"] * g * N.z), (do, p["m_R"] * g * N.z),
             (eo, p["m_H"] * g * N.z), (fo, p["m_F"] * g * N.z),
             (C, T_roll * A.x - T_steer * C.z), (E, T_steer * C.z)]
    t = me.dynamicsymbols._t
    kinematics = [q1.diff(t) + rR * (u5 + u6) * sm.cos(q3),
                  q2.diff(t) + rR * (u5 + u6) * sm.sin(q3)]
    kinematics += [qi.diff(t) - ui for qi, ui in zip((q3, q4, q5, q6, q7, q8),
                                                     (u3, u4, u5, u6, u7, u8))]
    # Cramer's rule for the constraint solve: smaller expressions than LU,
    # and no divisions that are zero at the upright configuration.
    kane = me.KanesMethod(N, [q1, q2, q3, q4, q6, q7, q8], [u4, u6, u7], kd_eqs=kinematics,
                          q_dependent=[q5], configuration_constraints=[holonomic],
                          u_dependent=[u3, u5, u8], velocity_constraints=velocity,
                          constraint_solver="CRAMER")
    kane.kanes_equations(bodies, loads)
    return SimpleNamespace(q=(q1, q2, q3, q4, q5, q6, q7, q8), u=(u3, u4, u5, u6, u7, u8),
                           T_roll=T_roll, T_steer=T_steer, constants=p, N=N, A=A, B=B, C=C,
                           D=D, E=E, F=F, O=O, dn=dn, do=do, ce=ce, fo=fo, fn=fn, co=co,
                           eo=eo, bodies=bodies, loads=loads, holonomic=holonomic,
                           velocity_constraints=velocity, kane=kane, d1=d1, d2=d2, d3=d3)


def whipple_bicycle(model: SimpleNamespace | None = None, speed: float = 5.0,
                    roll_rate: float = 0.5, duration: float = 5.0) -> System:
    """The benchmark bicycle rolling upright at ``speed``, given a ``roll_rate`` push.

    The constants are :data:`BENCHMARK`, the inputs zero; the initial state
    is upright (the pitch and the dependent rates are solved from the
    constraints when integrating), rear wheel rate ``u6 = -speed / r_R``,
    roll rate ``u4 = roll_rate`` (Meijaard et al.'s nonlinear example uses
    4.6 m/s and 0.5 rad/s); ``duration`` seconds at 100 outputs per second.

    Parameters
    ----------
    model : types.SimpleNamespace, optional
        What :func:`~multibody.models.whipple_bicycle.derive` returned, to reuse a derivation.
    speed : float, default 5.0
        Forward speed (m/s).
    roll_rate : float, default 0.5
        The initial roll rate (rad/s): the push.
    duration : float, default 5.0
        Seconds of output times.

    Returns
    -------
    multibody.System
        Ready to ``integrate()``.

    Examples
    --------
    A derivation takes seconds, and the first run compiles the equations::

        >>> from multibody.models import whipple_bicycle
        >>> sys = whipple_bicycle(speed=5.0)                    # doctest: +SKIP
        >>> lin = sys.linearize({'u4': 0.0})                     # doctest: +SKIP
    """
    m = derive() if model is None else model
    q5 = m.q[4]                          # the pitch (m.q is q1..q8)
    u4, u6, u7 = m.u[1], m.u[3], m.u[4]  # roll, rear wheel and steer rates (m.u is u3..u8)
    constants = {m.constants[k]: v for k, v in BENCHMARK.items()}
    initial = {q: 0.0 for q in m.q if q is not q5}
    initial.update({u4: roll_rate, u6: -speed / BENCHMARK["r_R"], u7: 0.0})
    return System(m.kane, constants=constants,
                  specifieds={m.T_roll: 0.0, m.T_steer: 0.0},
                  initial_conditions=initial,
                  times=np.linspace(0.0, duration, round(100 * duration) + 1))


def scene(model: SimpleNamespace, system: System) -> Scene:
    """A :class:`~multibody.viz.Scene` of the bicycle: wheels, frames, rider, ground.

    The view follows the rear contact point (so the bicycle stays in view
    however far it rides) in a frame with y up (the model's z points down);
    the patch of ground drawn moves with it.

    Parameters
    ----------
    model : types.SimpleNamespace
        What :func:`derive` returns.
    system : multibody.System
        The bicycle's System (the motion shown).

    Returns
    -------
    multibody.viz.Scene
        The scene, with the system's motion.

    Examples
    --------
    Not run here (the derivation takes about 5 s):

    >>> from multibody.models.whipple_bicycle import whipple_bicycle
    >>> model = derive()                                  # doctest: +SKIP
    >>> scene(model, whipple_bicycle(model)).save_html('bicycle.html')  # doctest: +SKIP
    """
    from ..viz import Scene
    from ..viz.shapes import Cylinder, Plane, Sphere
    from ..viz.visualization_frame import VisualizationFrame

    m = model
    p = m.constants
    up = m.N.orientnew("view", "Axis", (-sm.pi / 2, m.N.x))      # y up, x forward
    rear_tube = m.C.orientnew("rear tube", "Axis", (-sm.pi / 2, m.C.z))  # y along C.x
    fork = m.E.orientnew("fork", "Axis", (sm.pi / 2, m.E.x))             # y along E.z
    frames = [
        VisualizationFrame("rear wheel", m.D, m.do,
                           Cylinder(0.03, p["r_R"], color="dimgray", name="rear wheel")),
        VisualizationFrame("front wheel", m.F, m.fo,
                           Cylinder(0.03, p["r_F"], color="dimgray", name="front wheel")),
        VisualizationFrame("rear frame", rear_tube, m.do.locatenew("mid", m.d1 / 2 * m.C.x),
                           Cylinder(m.d1, 0.025, color="crimson", name="rear frame")),
        VisualizationFrame("fork", fork, m.ce.locatenew("fork mid", m.d2 / 2 * m.E.z),
                           Cylinder(m.d2 + 0.25, 0.02, color="silver", name="fork")),
        VisualizationFrame("handlebar", m.E, m.ce.locatenew("bar", -0.25 * m.E.z),
                           Cylinder(0.5, 0.015, color="black", name="handlebar")),
        VisualizationFrame("rider", m.C, m.co, Sphere(0.2, color="steelblue", name="rider")),
        VisualizationFrame("ground", m.N, m.dn.locatenew("ground", 0.5 * m.N.x),
                           Plane(1.5, 2.5, color="honeydew", name="ground")),
    ]
    return Scene(up, m.dn, *frames, system=system, name="Whipple bicycle")
