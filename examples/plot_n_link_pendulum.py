"""
Big models: an n-link pendulum formed by multibody
==================================================

SymPy's ``kanes_equations()`` grows like n³ with the number of bodies (25 s
for a 32-link pendulum on a cart). Handed an *unformed* model (a sympy
``System`` with its bodies and loads, or a ``KanesMethod`` with ``bodies=``
and ``loads=``), multibody forms Kane's equations itself, as a straight-line
program of small expressions that grows with the number of bodies
(:mod:`multibody.formulation`). This page builds a 20-link chain on a cart
that way, and checks the formulation against SymPy's on a small chain.
"""

# %%
# Describe, form, compile, integrate
# ----------------------------------
# :func:`multibody.models.n_link_pendulum_on_cart` describes the chain with
# sympy's ``System`` (equations not formed); ``derive(n)`` returns the SymPy
# objects. Each link is a point mass at the end of a massless rod; all start
# tilted 0.1 rad.
import time

import matplotlib.pyplot as plt
import numpy as np

from multibody import System
from multibody.models.n_link_pendulum_on_cart import derive

n = 20
start = time.perf_counter()
model = derive(n)
described = time.perf_counter()
constants = {**dict.fromkeys(model.m, 1.0), **dict.fromkeys(model.l[1:], 1.0), model.g: 9.81}
sys = System(model.system, constants=constants, specifieds={model.F: 0.0},
             initial_conditions=dict.fromkeys(model.q[1:], 0.1),
             times=np.linspace(0.0, 5.0, 501))
formed = time.perf_counter()
print(f"{len(sys.states)} states; described in {described - start:.2f} s, "
      f"formed in {formed - described:.2f} s")

# %%
# The first integration generates and compiles the C.
start = time.perf_counter()
x = sys.integrate()
print(f"first integrate() over 5 s: {time.perf_counter() - start:.2f} s "
      f"(code generation and compiling included); {sys.results.stats}")

# %%
# Checked by the energy
# ---------------------
# Nothing but gravity acts, so the energy is constant, to the integration's
# accuracy. It is computed here from the states with NumPy, by hand: link
# ``i`` (angle ``q_i`` from straight down, unit length) moves its mass by
# ``u_i (cos q_i, sin q_i)`` relative to the one before, and raises it by
# ``-cos q_i``.
q, u = x[:, 1:n + 1], x[:, n + 2:]
vx = x[:, [n + 1]] + np.cumsum(u * np.cos(q), axis=1)       # the cart's speed u0 first
vy = np.cumsum(u * np.sin(q), axis=1)
height = -np.cumsum(np.cos(q), axis=1)
energy = 0.5 * x[:, n + 1] ** 2 + (0.5 * (vx**2 + vy**2) + 9.81 * height).sum(axis=1)
print(f"energy drift over 5 s: {np.abs(energy - energy[0]).max():.1e} J "
      f"(of {energy[0]:.4f} J)")

fig, (ax0, ax1) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
ax0.plot(sys.times, np.rad2deg(x[:, 1:n + 1:4]))
ax0.set_ylabel("link angles [deg]\n(every 4th link)")
ax1.plot(sys.times, energy - energy[0])
ax1.set_ylabel("E - E(0) [J]")
ax1.set_xlabel("Time [s]")
plt.show()

# %%
# Checked against SymPy's own formulation
# ---------------------------------------
# For a 3-link chain ``kanes_equations()`` is quick: ``derive(3, formed=True)``
# forms the equations with SymPy (the classic path), and both Systems
# integrate to the same motion.
small = derive(3)
classic = derive(3, formed=True)
runs = []
for m in (small, classic):
    numbers = {**dict.fromkeys(m.m, 1.0), **dict.fromkeys(m.l[1:], 1.0), m.g: 9.81}
    source = m.system if m.kane is None else m.kane
    s = System(source, constants=numbers, specifieds={m.F: 0.0},
               initial_conditions=dict.fromkeys(m.q[1:], 0.5), times=np.linspace(0, 5, 101))
    runs.append(s.integrate(rtol=1e-12, atol=1e-12))
print(f"3 links, multibody's formulation vs kanes_equations(): "
      f"{np.abs(runs[0] - runs[1]).max():.1e}")

# %%
# In 3D
# -----
# A sphere per mass; the chain's rods drawn as cylinders between them.
from IPython.display import IFrame

from multibody.viz import Scene
from multibody.viz.shapes import Cube, Cylinder, Sphere
from multibody.viz.visualization_frame import VisualizationFrame

N, points, links = model.N, model.points, model.links
frames = [VisualizationFrame("cart", N, points[0], Cube(0.6, color="steelblue", name="cart"))]
for i, (link, point) in enumerate(zip(links, points[1:]), start=1):
    middle = points[i - 1].locatenew(f"M{i}", -model.l[i] / 2 * link.y)
    frames.append(VisualizationFrame(f"rod {i}", link, middle,
                                     Cylinder(model.l[i], 0.06, color="silver",
                                              name=f"rod {i}")))
    frames.append(VisualizationFrame(f"mass {i}", link, point,
                                     Sphere(0.25, color="crimson", name=f"mass {i}")))
scene = Scene(N, model.O, *frames, system=sys)
scene.save_html("plot_n_link_pendulum_scene.html", max_frames=300, trails=[f"mass {n}"])
IFrame("plot_n_link_pendulum_scene.html", width="100%", height=480)
