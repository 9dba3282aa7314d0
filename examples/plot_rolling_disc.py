"""
A nonholonomic system: the rolling disc
=======================================

A thin disc rolling without slipping on level ground: its orientation (yaw
``q1``, lean ``q2``, spin ``q3``) and its contact point (``q4``, ``q5``) are the
coordinates, the body rates ``u1, u2, u3`` the independent speeds, and the
contact point's velocity ``u4, u5`` dependent speeds fixed by the rolling
constraint (velocity constraints that no coordinate can replace). Rolling
upright, the disc is stable above a critical spin rate, the classic
``omega^2 > g / (3 r)`` for a thin uniform disc, and unstable below it.
"""

# %%
# Kane's method with dependent speeds
# -----------------------------------
import matplotlib.pyplot as plt
import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from multibody import Event, System

q1, q2, q3, q4, q5 = me.dynamicsymbols("q1:6")
u1, u2, u3, u4, u5 = me.dynamicsymbols("u1:6")
m, r, g = sm.symbols("m r g")

N = me.ReferenceFrame("N")
Y = N.orientnew("Y", "Axis", (q1, N.z))            # yaw
L = Y.orientnew("L", "Axis", (q2, Y.x))            # lean
R = L.orientnew("R", "Axis", (q3, L.y))            # spin about the axle L.y
w_from_qdots = R.ang_vel_in(N)
R.set_ang_vel(N, u1 * L.x + u2 * L.y + u3 * L.z)
kdes = ([me.dot(R.ang_vel_in(N) - w_from_qdots, unit) for unit in L]
        + [q4.diff() - u4, q5.diff() - u5])
qdots = sm.solve(kdes, [q.diff() for q in (q1, q2, q3, q4, q5)])

O = me.Point("O")
O.set_vel(N, 0)
contact = O.locatenew("C", q4 * N.x + q5 * N.y)   # the contact point on the ground
contact.set_vel(N, u4 * N.x + u5 * N.y)
centre = contact.locatenew("D", r * L.z)
centre.set_vel(N, contact.vel(N) + me.cross(L.ang_vel_in(N).subs(qdots), r * L.z))

# The disc's material point at the contact does not move: two velocity constraints.
slip = centre.vel(N) + me.cross(R.ang_vel_in(N), -r * L.z)
disc = me.RigidBody("disc", centre, R, m,
                    (me.inertia(L, m * r**2 / 4, m * r**2 / 2, m * r**2 / 4), centre))
kane = me.KanesMethod(N, [q1, q2, q3, q4, q5], [u1, u2, u3], kd_eqs=kdes,
                      u_dependent=[u4, u5],
                      velocity_constraints=[slip.dot(N.x), slip.dot(N.y)])
kane.kanes_equations([disc], [(centre, -m * g * N.z)])
sys = System(kane, constants={m: 1.0, r: 0.5, g: 9.81}, times=np.linspace(0.0, 6.0, 601))

# %%
# Linearized upright, against the closed form
# -------------------------------------------
# Upright, spinning at ``omega`` about the axle, the lean obeys
# ``(A + m r^2) phi'' = (m g r - omega^2 C (C + m r^2) / A) phi`` with the
# disc's moments ``A = m r^2 / 4`` (about a diameter) and ``C = m r^2 / 2``
# (about the axle): lean eigenvalues ``+-lambda`` real (it falls) below
# ``omega_c = sqrt(g / (3 r))``, imaginary (it wobbles and stays up) above.
# The other eigenvalues are zero (yaw, spin and position are ignorable).
mass, radius, gravity = 1.0, 0.5, 9.81
A, C = mass * radius**2 / 4, mass * radius**2 / 2
spins = np.linspace(0.5, 6.0, 56)
models = [sys.linearize({q1: 0, q2: 0, q3: 0, q4: 0, q5: 0, u1: 0, u2: w, u3: 0})
          for w in spins]
closed = [(mass * gravity * radius - w**2 * C * (C + mass * radius**2) / A)
          / (A + mass * radius**2) for w in spins]
computed = [max(lin.eigenvalues() ** 2, key=abs).real for lin in models]
print(f"lean eigenvalue squared, largest difference from the closed form: "
      f"{np.abs(np.subtract(computed, closed)).max():.1e} 1/s^2")
omega_c = np.sqrt(gravity / (3 * radius))
print(f"critical spin: closed form {omega_c:.6f} rad/s; the computed lambda^2 changes sign "
      f"between {spins[np.flatnonzero(np.diff(np.sign(computed)))[0]]:.1f} and "
      f"{spins[np.flatnonzero(np.diff(np.sign(computed)))[0] + 1]:.1f} rad/s")

from multibody.plot import plot_eigenvalues

fig = plot_eigenvalues(spins, models, parameter="spin rate $u_2$ [rad/s]")
fig.axes[0].axvline(omega_c, color="0.3", ls=":")
fig.axes[0].set_title("Rolling disc upright: eigenvalues against spin rate")
plt.show()

# %%
# The nonlinear motion, above and below the critical spin
# -------------------------------------------------------
# Given a small lean (0.05 rad), the disc spinning at 4 rad/s wobbles and rolls
# on nearly upright. At 1.5 rad/s upright rolling is unstable: the lean grows
# until the disc, turning as it leans, swings through large angles (an event
# marks each time it passes 30 degrees). The dependent speeds are solved from
# the constraints at the start.
past_30 = Event(q2 - 30 * sm.pi / 180, direction=1, name="lean past 30 deg")
fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(9, 3.5))
for spin in (4.0, 1.5):
    sys.initial_conditions = {q2: 0.05, u2: spin}
    sys.integrate(events=[past_30])
    res = sys.results
    print(f"spin {spin} rad/s: largest lean {np.rad2deg(np.abs(res['q2']).max()):.1f} deg, "
          f"past 30 deg at t = {np.round(res.events['t'].to_numpy(), 3)} s; largest "
          f"constraint residual {res.constraint_residuals.abs().max().max():.1e}")
    ax0.plot(res.times, np.rad2deg(res["q2"]), label=f"spin {spin} rad/s")
    ax1.plot(res["q4"], res["q5"], label=f"spin {spin} rad/s")
ax0.axhline(30, color="0.6", ls=":")
ax0.set_xlabel("Time [s]")
ax0.set_ylabel("lean $q_2$ [deg]")
ax0.legend()
ax1.set_aspect("equal", adjustable="datalim")
ax1.set_xlabel("contact x [m]")
ax1.set_ylabel("contact y [m]")
fig.tight_layout()
plt.show()

# %%
# In 3D
# -----
# A cylinder lies along its frame's y axis, here the axle. The view follows the
# disc as it rolls away.
from IPython.display import IFrame

from multibody.viz import Scene
from multibody.viz.shapes import Cylinder, Plane
from multibody.viz.visualization_frame import VisualizationFrame

sys.initial_conditions = {q2: 0.05, u2: 4.0}
scene = Scene(N, O,
              VisualizationFrame("disc", R, centre,
                                 Cylinder(0.1, r, color="goldenrod", name="disc")),
              VisualizationFrame("ground", N, contact,
                                 Plane(2.5, 2.5, color="honeydew", name="ground")),
              system=sys, up=N.z)
scene.save_html("plot_rolling_disc_scene.html", max_frames=300, trails=["disc"], view="follow")
IFrame("plot_rolling_disc_scene.html", width="100%", height=480)
