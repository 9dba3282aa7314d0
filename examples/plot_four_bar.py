"""
A closed loop: the four-bar linkage
===================================

A crank, a coupler and a rocker pinned to the ground at two points: closing
the loop gives two configuration constraints, so two of the three angles are
dependent coordinates and two of the three rates dependent speeds
(:mod:`multibody.models.four_bar`). multibody solves the dependent states at
the start, integrates the constrained equations and reports how far the
motion drifts from the constraints.
"""

# %%
# Assemble the linkage
# --------------------
# Only the crank's angle and rate are given; ``consistent_initial_conditions``
# solves the coupler and rocker angles (Newton, from a guess that picks the
# assembly) and their rates.
import matplotlib.pyplot as plt
import numpy as np

from multibody.models.four_bar import DEFAULTS, closed_form_angles, derive, four_bar

model = derive()
sys = four_bar(model)                      # released from rest at q1 = 1 rad, T = 0
sys.initial_conditions = {"q1": 2.0, "u1": 1.5}
state = sys.consistent_initial_conditions(guess={"q2": 0.3, "q3": 1.8})
print({str(s): round(value, 6) for s, value in state.items()})
a, b, c, d = (DEFAULTS[name] for name in "abcd")
print("law of cosines:", np.round(closed_form_angles(2.0, a, b, c, d), 6))

# %%
# Integrate, and check against the geometry
# -----------------------------------------
# At every output time the coupler and rocker angles must be those the law of
# cosines gives for the crank angle: the integration enforces only the
# constraints' time derivatives, so the residuals show its error.
sys.initial_conditions = state
sys.integrate()
r = sys.results
geometry = np.array([closed_form_angles(q1, a, b, c, d) for q1 in r["q1"]])
# The crank turns fully (Grashof): compare the angles modulo a turn.
wrapped = np.angle(np.exp(1j * (np.column_stack([r["q2"], r["q3"]]) - geometry)))
print(f"largest difference from the law of cosines: {np.abs(wrapped).max():.1e} rad")
print(f"largest constraint residual: {r.constraint_residuals.abs().max().max():.1e}")

# %%
# The energy is conserved (gravity only, no torque): an output checks it.
from multibody.outputs import gravitational_potential_energy, kinetic_energy

sys.outputs["energy"] = (kinetic_energy(model.N, *model.bodies)
                         + gravitational_potential_energy(-model.g * model.N.y, model.O,
                                                          *model.bodies))
sys.integrate()
energy = sys.results["energy"]
print(f"energy drift over 10 s: {np.abs(energy - energy[0]).max():.1e} J")

fig, (ax0, ax1) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
for name in ("q1", "q2", "q3"):
    ax0.plot(r.times, np.rad2deg(np.unwrap(r[name])), label=name)
ax0.set_ylabel("Angle [deg]")
ax0.legend()
ax1.semilogy(r.times, r.constraint_residuals.abs().to_numpy() + 1e-17)
ax1.set_ylabel("|constraint residual|")
ax1.set_xlabel("Time [s]")
plt.show()

# %%
# In 3D
# -----
# Cylinders lie along their frame's y axis: each rod's frame is its body frame
# turned a quarter turn so that y runs along the rod.
import sympy as sm
from IPython.display import IFrame

from multibody.viz import Scene
from multibody.viz.shapes import Cylinder, Sphere
from multibody.viz.visualization_frame import VisualizationFrame

frames = []
for name, frame, centre, length, colour in (("crank", model.A, model.Ao, model.a, "crimson"),
                                            ("coupler", model.B, model.Bo, model.b, "steelblue"),
                                            ("rocker", model.C, model.Co, model.c, "orange")):
    along = frame.orientnew(f"{name} rod", "Axis", (-sm.pi / 2, frame.z))
    frames.append(VisualizationFrame(name, along, centre,
                                     Cylinder(length, 0.05, color=colour, name=name)))
for name, point in (("O", model.O), ("Q", model.Q), ("P1", model.P1), ("P2", model.P2)):
    frames.append(VisualizationFrame(f"pin {name}", model.N, point,
                                     Sphere(0.08, color="dimgray", name=f"pin {name}")))
scene = Scene(model.N, model.O, *frames, system=sys)
scene.save_html("plot_four_bar_scene.html", max_frames=300)
IFrame("plot_four_bar_scene.html", width="100%", height=480)
