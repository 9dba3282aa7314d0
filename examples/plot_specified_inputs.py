"""
Specified inputs in every form
==============================

A specified input is a ``dynamicsymbols`` symbol in the equations (a force, a
torque) whose value you give: a number, an array for a tuple of inputs, a
function ``f(x, t)`` of the state vector and time, or a SymPy expression of
time, the states and constants. This page drives a mass on a spring and damper,
``m x'' + c x' + k x = F(t)``, with each form and checks each motion against
its closed form.
"""

# %%
# The model
# ---------
# :func:`multibody.models.mass_spring_damper` returns a configured
# :class:`~multibody.System`; its module's ``derive()`` gives the SymPy symbols.
import matplotlib.pyplot as plt
import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System
from multibody.models.mass_spring_damper import closed_form, derive

model = derive()
x, v, F = model.x, model.v, model.F
m, c, k = 1.0, 0.4, 4.0
sys = System(model.kane, constants={model.m: m, model.c: c, model.k: k},
             initial_conditions={x: 0.0, v: 0.0}, times=np.linspace(0.0, 15.0, 301))
t = sys.times


def driven(F0, w, x0=0.0, v0=0.0):
    """The closed form of ``m x'' + c x' + k x = F0 cos(w t)``: steady state plus transient."""
    D = (k - m * w**2) ** 2 + (c * w) ** 2
    a, b = F0 * (k - m * w**2) / D, F0 * c * w / D       # x_p = a cos(w t) + b sin(w t)
    return a * np.cos(w * t) + b * np.sin(w * t) + closed_form(t, m, c, k, x0 - a, v0 - b * w)


# %%
# A number
# --------
# A constant force ``F0`` is the driven case at ``w = 0``: the mass settles at
# the static deflection ``F0 / k``.
sys.specifieds = {F: 2.0}
constant = sys.integrate()[:, 0]
print(f"constant force: {np.abs(constant - driven(2.0, 0.0)).max():.1e} from the closed form")

# %%
# A function ``f(x, t)``
# ----------------------
# ``x`` is the state vector in ``sys.states`` order. A function of plain NumPy
# math like this one is traced into a SymPy expression and compiled with the
# equations (checked against the function's own values first).
sys.specifieds = {F: lambda state, time: 2.0 * np.cos(1.5 * time)}
function = sys.integrate()[:, 0]
print(f"f(x, t) = 2 cos(1.5 t): {np.abs(function - driven(2.0, 1.5)).max():.1e} "
      "from the closed form")

# %%
# A SymPy expression of time
# --------------------------
# ``dynamicsymbols._t`` is the time. The numbers in it (2.0 and 1.5) are runtime
# parameters of the compiled code: changing them recompiles nothing.
time = me.dynamicsymbols._t
sys.specifieds = {F: 2.0 * sm.cos(1.5 * time)}
expression = sys.integrate()[:, 0]
print(f"SymPy 2 cos(1.5 t): {np.abs(expression - driven(2.0, 1.5)).max():.1e} "
      f"from the closed form, {np.abs(expression - function).max():.1e} from the function")

# %%
# A SymPy expression of the states, with a gain
# ---------------------------------------------
# A feedback ``F = -k_p x`` adds to the spring: the motion is the free
# oscillator's with stiffness ``k + k_p``. ``k_p`` becomes a constant of the
# system, so it needs a value like a mass does.
k_p = sm.Symbol("k_p")
sys.specifieds = {F: -k_p * x}
sys.constants[k_p] = 5.0
sys.initial_conditions = {x: 1.0, v: 0.0}
feedback = sys.integrate()[:, 0]
print(f"F = -k_p x: {np.abs(feedback - closed_form(t, m, c, k + 5.0, 1.0, 0.0)).max():.1e} "
      "from the free oscillator with k + k_p")
del sys.constants[k_p]

# %%
# An array for a tuple of inputs
# ------------------------------
# With several inputs, a tuple key takes one array (or one function returning
# an array) for all of them at once. The seed system has two, the force ``F``
# and the torque ``T``: the forms below are the same inputs, and give the same
# motion to round-off.
from multibody.models.multidof_holonomic import derive as derive_seed
from multibody.models.multidof_holonomic import multidof_holonomic

seed = derive_seed()
s = multidof_holonomic(seed)
s.specifieds = {seed.F: 0.0, seed.T: 1.0}
per_symbol = s.integrate()
s.specifieds = {(seed.F, seed.T): np.array([0.0, 1.0])}
as_array = s.integrate()
print(f"numbers per symbol vs one array: {np.abs(per_symbol - as_array).max():.1e}")
s.specifieds = {(seed.F, seed.T): lambda state, time: np.array([5 * np.sin(2 * np.pi * time),
                                                                 10 * np.cos(2 * np.pi * time)])}
as_function = s.integrate()
s.specifieds = {seed.F: 5 * sm.sin(2 * sm.pi * time), seed.T: 10 * sm.cos(2 * sm.pi * time)}
as_sympy = s.integrate()
print(f"one f(x, t) for (F, T) vs two SymPy expressions: "
      f"{np.abs(as_function - as_sympy).max():.1e}")

# %%
# The motions
# -----------
fig, ax = plt.subplots(figsize=(7, 3.5))
ax.plot(t, constant, label="F = 2 (settles at F/k = 0.5)")
ax.plot(t, expression, label="F = 2 cos(1.5 t)")
ax.plot(t, feedback, label="F = -k_p x, from x = 1")
ax.plot(t, driven(2.0, 1.5), "k:", lw=1, label="closed forms")
ax.plot(t, closed_form(t, m, c, k + 5.0, 1.0, 0.0), "k:", lw=1)
ax.plot(t, driven(2.0, 0.0), "k:", lw=1)
ax.set_xlabel("Time [s]")
ax.set_ylabel("x [m]")
ax.legend(fontsize=8, loc="lower right")
plt.show()
