"""
Trajectory optimization: a pendulum swing-up
============================================

:meth:`multibody.System.optimal_control` finds the inputs that drive a model
best, by direct collocation on its implicit equations (``M(q) u' = f`` and
``q' = k(q, u)``, never inverting ``M``), with the constraints, their sparse
Jacobian and the exact Hessian of the Lagrangian generated as C and handed to
IPOPT. opty's gallery problem: a pendulum, its torque limited to 2 N m (too
weak to lift it in one go, ``m g d = 9.81`` N m), brought from hanging at rest
to upright at rest in 10 s with the least ``integral of T^2``.
"""

# %%
# The model and the problem
# -------------------------
import matplotlib.pyplot as plt
import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System

theta, omega, T = me.dynamicsymbols("theta omega T")      # T: the torque to find
m, g, d, I = sm.symbols("m g d I")
N = me.ReferenceFrame("N")
A = N.orientnew("A", "Axis", (theta, N.z))
A.set_ang_vel(N, omega * N.z)
O = me.Point("O")
O.set_vel(N, 0)
P = O.locatenew("P", -d * A.y)
P.v2pt_theory(O, N, A)
bob = me.RigidBody("bob", P, A, m, (me.inertia(A, 0, 0, I - m * d**2), P))
kane = me.KanesMethod(N, [theta], [omega], kd_eqs=[theta.diff() - omega])
kane.kanes_equations([bob], [(P, -m * g * N.y), (A, T * N.z)])
sys = System(kane, constants={m: 1.0, g: 9.81, d: 1.0, I: 1.0})

t = me.dynamicsymbols._t
problem = sys.optimal_control({T: (-2, 2)}, 10.0, 101, sm.Integral(T**2, t),
                              initial={theta: 0, omega: 0}, final={theta: np.pi, omega: 0})
print(problem.n_variables, "variables")

# %%
# Solve
# -----
# From opty's random guess (normal, seed 0), with the default Hermite-Simpson
# scheme.
result = problem.solve(np.random.default_rng(0).normal(size=problem.n_variables))
print(result.success, result.iterations, f"objective {result.objective:.6f}")

# %%
# Checked by simulation
# ---------------------
# The torque found, played into ``integrate()`` (the true motion it makes),
# ends close to upright at rest: the gap is the discretization's error.
simulated = result.simulate()
gap = np.abs(simulated.states[-1] - [np.pi, 0]).max()
print(f"re-integrated, the end misses upright at rest by {gap:.1e}")

fig, (ax0, ax1) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
ax0.plot(result.times, np.rad2deg(result.states[:, 0]), "o", ms=3, label="collocated")
ax0.plot(simulated.times, np.rad2deg(simulated.states[:, 0]), label="re-integrated")
ax0.axhline(180, color="0.6", ls=":")
ax0.set_ylabel(r"$\theta$ [deg]")
ax0.legend()
ax1.plot(result.times, result.controls[T])
ax1.set_ylabel("T [N m]")
ax1.set_xlabel("Time [s]")
plt.show()

# %%
# Against opty's published optimum
# --------------------------------
# opty's gallery solves the same problem with backward Euler at 501 nodes and
# reports an objective of 15.64155362: another local optimum (backward Euler's
# numerical damping costs effort). The catalog has the problem ready-made.
from multibody.models.problems import SWING_UP_OPTIMUM, pendulum_swing_up

opty_like = pendulum_swing_up(nodes=501, method="backward_euler")
found = opty_like.solve(np.random.default_rng(0).normal(size=opty_like.n_variables))
print(f"backward Euler, 501 nodes: {found.objective:.8f}; opty: {SWING_UP_OPTIMUM} "
      f"({abs(found.objective / SWING_UP_OPTIMUM - 1):.0e} relative: IPOPT's tolerance)")

# %%
# The optimal motion in 3D
# ------------------------
from IPython.display import IFrame

from multibody.models.problems import scene

scene(result).save_html("plot_swing_up_scene.html")
IFrame("plot_swing_up_scene.html", width="100%", height=480)
