"""
Kane, Lagrange or joints: three ways to the same motion
=======================================================

:class:`multibody.System` takes the equations of motion however SymPy forms
them: a ``KanesMethod``, a ``LagrangesMethod``, or sympy's own ``System``
built from bodies and joints (formed with ``form_eoms()``, or left unformed
for multibody to form). A double pendulum of two uniform rods, described the
three ways, moves the same, and keeps its energy.
"""

# %%
# The rods
# --------
# Both hang from pins; ``q1`` and ``q2`` are absolute angles from straight
# down.
import matplotlib.pyplot as plt
import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System

q1, q2, u1, u2 = me.dynamicsymbols("q1 q2 u1 u2")
m, l, g = sm.symbols("m l g")
constants = {m: 1.0, l: 1.0, g: 9.81}
times = np.linspace(0.0, 10.0, 501)
start = {q1: 1.2, q2: -0.4}


def rods(speeds):
    """Frames, points and rigid bodies, the angular rates given as ``speeds``."""
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (q1, N.z))
    B = N.orientnew("B", "Axis", (q2, N.z))
    A.set_ang_vel(N, speeds[0] * N.z)
    B.set_ang_vel(N, speeds[1] * N.z)
    O = me.Point("O")
    O.set_vel(N, 0)
    Ao = O.locatenew("Ao", -l / 2 * A.y)
    P = O.locatenew("P", -l * A.y)
    Bo = P.locatenew("Bo", -l / 2 * B.y)
    for point, base, frame in ((Ao, O, A), (P, O, A), (Bo, P, B)):
        point.v2pt_theory(base, N, frame)
    bodies = [me.RigidBody(name, centre, frame, m,
                           (me.inertia(frame, 0, 0, m * l**2 / 12), centre))
              for name, centre, frame in (("rod A", Ao, A), ("rod B", Bo, B))]
    return N, O, bodies


# %%
# 1. Kane's method
# ----------------
N, O, bodies = rods((u1, u2))
gravity = [(body.masscenter, -m * g * N.y) for body in bodies]
kane = me.KanesMethod(N, [q1, q2], [u1, u2], kd_eqs=[q1.diff() - u1, q2.diff() - u2])
kane.kanes_equations(bodies, gravity)
by_kane = System(kane, constants=constants, initial_conditions=start, times=times)

# %%
# 2. Lagrange's method
# --------------------
# The speeds are the ``q'`` themselves (named ``q1_d``, ``q2_d`` in results).
N_l, O_l, bodies_l = rods((q1.diff(), q2.diff()))
for body in bodies_l:
    body.potential_energy = m * g * body.masscenter.pos_from(O_l).dot(N_l.y)
lagrange = me.LagrangesMethod(me.Lagrangian(N_l, *bodies_l), [q1, q2])
lagrange.form_lagranges_equations()
by_lagrange = System(lagrange, constants=constants, initial_conditions=start, times=times)
print(by_lagrange.states)

# %%
# 3. sympy's ``System`` from pin joints, unformed
# -----------------------------------------------
# Joints make the frames, points and kinematic equations; multibody forms
# Kane's equations itself (as it does for big models).
ground = me.RigidBody("ground")
rod_a = me.RigidBody("rod A", mass=m)
rod_b = me.RigidBody("rod B", mass=m)
for rod in (rod_a, rod_b):
    rod.central_inertia = me.inertia(rod.frame, 0, 0, m * l**2 / 12)
pin_a = me.PinJoint("pin A", ground, rod_a, coordinates=q1, speeds=u1,
                    child_point=l / 2 * rod_a.frame.y, joint_axis=ground.frame.z)
# The second pin's angle is relative to rod A: its coordinate is q2 - q1.
q21, u21 = me.dynamicsymbols("q21 u21")
pin_b = me.PinJoint("pin B", rod_a, rod_b, coordinates=q21, speeds=u21,
                    parent_point=-l / 2 * rod_a.frame.y, child_point=l / 2 * rod_b.frame.y,
                    joint_axis=rod_a.frame.z)
system = me.System.from_newtonian(ground)
system.add_joints(pin_a, pin_b)
system.apply_uniform_gravity(-g * ground.frame.y)
by_joints = System(system, constants=constants, initial_conditions={q1: 1.2, q21: -1.6},
                   times=times)
print(by_joints.states)

# %%
# The same motion
# ---------------
tight = {"rtol": 1e-12, "atol": 1e-12}
x_kane = by_kane.integrate(**tight)
x_lagrange = by_lagrange.integrate(**tight)
x_joints = by_joints.integrate(**tight)
angles_joints = np.column_stack([x_joints[:, 0], x_joints[:, 0] + x_joints[:, 1]])
print(f"Lagrange vs Kane: {np.abs(x_lagrange[:, :2] - x_kane[:, :2]).max():.1e} rad; "
      f"joints vs Kane: {np.abs(angles_joints - x_kane[:, :2]).max():.1e} rad")

# %%
# And the energy, computed here by hand from the angles and rates (each rod's
# centre speed from the pins, plus its spin), stays what it was.
a, b, da, db = x_kane.T
vx = np.column_stack([0.5 * da * np.cos(a), da * np.cos(a) + 0.5 * db * np.cos(b)])
vy = np.column_stack([0.5 * da * np.sin(a), da * np.sin(a) + 0.5 * db * np.sin(b)])
height = np.column_stack([-0.5 * np.cos(a), -np.cos(a) - 0.5 * np.cos(b)])
energy = (0.5 * (vx**2 + vy**2).sum(axis=1) + (da**2 + db**2) / 24
          + 9.81 * height.sum(axis=1))
print(f"energy drift over 10 s: {np.abs(energy - energy[0]).max():.1e} J")

fig, ax = plt.subplots(figsize=(7, 3.5))
ax.plot(times, x_kane[:, :2], lw=3, alpha=0.4, label=["$q_1$ Kane", "$q_2$ Kane"])
ax.plot(times, x_lagrange[:, :2], "--", label=["$q_1$ Lagrange", "$q_2$ Lagrange"])
ax.plot(times, angles_joints, ":", color="k", label=["joints", None])
ax.set_xlabel("Time [s]")
ax.set_ylabel("Angle [rad]")
ax.legend(fontsize=8, ncol=3)
plt.show()
