"""
The seed system, ported from PyDy
=================================

PyDy's *multidof-holonomic* example, with ``pydy`` replaced by ``multibody``:
a block on a spring and damper carrying a compound pendulum, with a simple
pendulum hanging from it. Kane's method forms the equations of motion;
:class:`multibody.System` simulates them with generated, compiled C; the
viewer draws the motion in 3D.

The whole PyDy document, ported line by line, is ``examples/multidof_holonomic.py``
in the repository (its trajectories are tested against PyDy's to 1e-6). This
page is the same system with the steps explained.
"""

# %%
# Describe the mechanism with SymPy
# ---------------------------------
# Three coordinates: the block's position ``q1``, the compound pendulum's angle
# ``q2`` and the simple pendulum's angle ``q3`` relative to it. ``F`` (a force on
# the block) and ``T`` (a torque on the compound pendulum) are specified inputs.
import matplotlib.pyplot as plt
import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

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

# %%
# The generalized speeds and the kinematical differential equations, as PyDy's
# document defines them (``u2`` is the velocity of the pendulum's mass centre
# along ``B.x``, not an angular rate).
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

# %%
# Bodies and loads: a spring ``k`` and damper ``c`` on the block, gravity, and a
# torsion spring ``k_T`` between the two pendulums.
IB = me.inertia(B, 0, 0, IB_bo)
block = me.Particle("block", Pab, ma)
pendulum = me.RigidBody("pendulum", Bo, B, mb, (IB, Bo))
bob = me.Particle("bob", Pc, mc)
bodies = [block, pendulum, bob]
loads = [(Pab, (F - k * q1 - c * qdots[q1.diff()]) * N.x),
         (Bo, -mb * g * N.y),
         (Pc, -mc * g * N.y),
         (B, (T + kT * q3) * N.z),
         (C, -kT * q3 * N.z)]
kdes = [u1_eq.rhs - u1_eq.lhs, u2_eq.rhs - u2_eq.lhs, u3_eq.rhs - u3_eq.lhs]

kane = me.KanesMethod(N, (q1, q2, q3), (u1, u2, u3), kd_eqs=kdes)
fr, frstar = kane.kanes_equations(bodies, loads=loads)

# %%
# Simulate
# --------
# ``System`` takes the formed ``KanesMethod``. Every constant needs a value (PyDy
# would silently use 1.0 for a forgotten one; here it is an error naming it).
# States not given start at zero.
from multibody import System

sys = System(kane)
sys.constants = {ma: 1.0, mb: 2.0, mc: 1.0, g: 9.81, l: 2.0, IB_bo: 2.0,
                 c: 10.0, k: 60.0, kT: 10.0}
sys.times = np.linspace(0.0, 20.0, num=500)
sys.initial_conditions = {q1: 1.0}


def sin_f_t(x, t):
    """The seed's inputs: F = 5 sin(2 pi t), T = 10 cos(2 pi t)."""
    return np.array([5.0 * np.sin(2.0 * np.pi * t), 10.0 * np.cos(2.0 * np.pi * t)])


sys.specifieds = {(F, T): sin_f_t}
x = sys.integrate()
print(sys.states)
print(x.shape, sys.results.stats)

# %%
# Check against an independent integration
# ----------------------------------------
# SymPy's own mass matrix and forcing, lambdified and integrated by SciPy's
# ``solve_ivp`` at tight tolerances, give the same trajectory: multibody's
# generated C, its input tracing and its integrator are not what produced this
# reference.
from scipy.integrate import solve_ivp

numbers = dict(sys.constants)
M = sm.lambdify([sys.states], kane.mass_matrix_full.subs(numbers))
f = sm.lambdify([sys.states, [F, T]], kane.forcing_full.subs(numbers))
reference = solve_ivp(lambda t, s: np.linalg.solve(M(s), f(s, sin_f_t(s, t))).ravel(),
                      (0.0, 20.0), [1.0, 0, 0, 0, 0, 0], t_eval=sys.times,
                      rtol=1e-12, atol=1e-12, method="DOP853").y.T
print(f"largest difference from SymPy + solve_ivp: {np.abs(x - reference).max():.1e}")

# %%
# Plot
# ----
fig, axes = plt.subplots(2, 1, sharex=True)
axes[0].plot(sys.times, x[:, 0])
axes[0].set_ylabel("$q_1$ [m]")
axes[1].plot(sys.times, np.rad2deg(x[:, 1:3]))
axes[1].legend(["$q_2$", "$q_3$"])
axes[1].set_xlabel("Time [s]")
axes[1].set_ylabel("Angle [deg]")
plt.show()

# %%
# Animate in 3D
# -------------
# PyDy's shapes and visualization frames, unchanged. The page below is one
# self-contained HTML file: it plays offline (drag to orbit, space to pause).
from IPython.display import IFrame

from multibody.viz import Scene
from multibody.viz.shapes import Cube, Cylinder, Plane, Sphere
from multibody.viz.visualization_frame import VisualizationFrame

v1 = VisualizationFrame("block", N, Pab, Cube(0.25, color="azure", name="block"))
v2 = VisualizationFrame("cpendulum", B, Pab.locatenew("Bc", -l / 2 * B.y),
                        Plane(l, l / 4, color="mediumpurple", name="cpendulum"))
v3 = VisualizationFrame("spendulum", C, Pbc.locatenew("Cc", -l / 2 * C.y),
                        Cylinder(l, 0.02, color="azure", name="spendulum"))
v4 = VisualizationFrame("bob", C, Pc, Sphere(0.2, color="mediumpurple", name="bob"))
scene = Scene(N, O, v1, v2, v3, v4, system=sys)
scene.save_html("plot_seed_pydy_port_scene.html", axes_arrow_length=1.0, trails=["bob"])
IFrame("plot_seed_pydy_port_scene.html", width="100%", height=480)
