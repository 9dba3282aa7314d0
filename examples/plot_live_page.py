"""
The live page: sliders that re-simulate in the browser
======================================================

``scene.save_html(..., live=True)`` writes a page that carries the equations
of motion as JavaScript (the same common subexpressions as the generated C),
the specified inputs given as SymPy expressions, and a Dormand-Prince 5(4)
integrator. It has a slider and a number box for every constant and every
initial condition: moving one re-simulates the whole span in the browser and
updates the animation and the plot. The file is the whole thing: it works
offline, with no Python and no server.

Here a double pendulum on a cart is shaken by a force ``F = A sin(w t)``,
with the amplitude ``A`` and the frequency ``w`` as constants, so they get
sliders too.
"""

# %%
# The model and its input
# -----------------------
import matplotlib.pyplot as plt
import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System
from multibody.models.n_link_pendulum_on_cart import derive

model = derive(2)
amplitude, frequency = sm.symbols("A w")
t = me.dynamicsymbols._t
q0, q1, q2 = model.q
sys = System(model.system,
             constants={**dict.fromkeys(model.m, 1.0), **dict.fromkeys(model.l[1:], 0.5),
                        model.g: 9.81, amplitude: 5.0, frequency: 3.0},
             specifieds={model.F: amplitude * sm.sin(frequency * t)},
             initial_conditions={q1: 0.3, q2: -0.3}, times=np.linspace(0.0, 10.0, 301))
print("constants:", [str(s) for s in sys.constants_symbols])
print("states:", [str(s) for s in sys.states])

# %%
# The Python result, as the page shows it first
# ---------------------------------------------
x = sys.integrate()
fig, ax = plt.subplots(figsize=(7, 3.2))
ax.plot(sys.times, x[:, 0], label="cart $q_0$ [m]")
ax.plot(sys.times, x[:, 1:3], label=["$q_1$ [rad]", "$q_2$ [rad]"])
ax.set_xlabel("Time [s]")
ax.legend(fontsize=8)
plt.show()

# %%
# The page
# --------
# ``controls`` sets slider ranges in the model's units (radians for angles);
# the others default to a tenth to three times a constant's value, a full turn
# for an angle. Try the frequency slider near the pendulum's natural
# frequencies, or *Copy values* to get the numbers back as a Python dict.
from IPython.display import IFrame

from multibody.viz import Scene
from multibody.viz.shapes import Cube, Cylinder, Sphere
from multibody.viz.visualization_frame import VisualizationFrame

N, points, links = model.N, model.points, model.links
frames = [VisualizationFrame("cart", N, points[0], Cube(0.3, color="steelblue", name="cart"))]
for i, (link, point) in enumerate(zip(links, points[1:]), start=1):
    middle = points[i - 1].locatenew(f"M{i}", -model.l[i] / 2 * link.y)
    frames.append(VisualizationFrame(f"rod {i}", link, middle,
                                     Cylinder(model.l[i], 0.02, color="silver",
                                              name=f"rod {i}")))
    frames.append(VisualizationFrame(f"bob {i}", link, point,
                                     Sphere(0.08, color="crimson", name=f"bob {i}")))
scene = Scene(N, model.O, *frames, system=sys)
scene.save_html("plot_live_page_scene.html", live=True, trails=["bob 2"],
                controls={amplitude: (0.0, 20.0), frequency: (0.5, 10.0), q1: (-1.0, 1.0)})
IFrame("plot_live_page_scene.html", width="100%", height=560)

# %%
# Back in Python
# --------------
# *Copy values* gives a dict of names and values; ``apply_values`` puts them
# into the system (constants by symbol name, initial conditions by state name).
from multibody.viz import apply_values

apply_values(sys, {"A": 12.0, "w": 4.2, "q1": 0.0, "q2": 0.0})
print({str(s): v for s, v in sys.constants.items() if str(s) in ("A", "w")},
      {str(s): v for s, v in sys.initial_conditions.items()})
