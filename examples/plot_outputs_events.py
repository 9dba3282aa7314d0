"""
Outputs and events
==================

Outputs are named SymPy expressions evaluated along every trajectory (an
energy, a position, a power), compiled with the equations. Events are zero
crossings of an expression, located during the integration; a terminal event
ends the run. A pendulum released from 2.5 rad shows both: its energy stays
constant, and the times it passes the bottom are its period, which has a
closed form in the complete elliptic integral ``K``.
"""

# %%
# A pendulum, and its outputs
# ---------------------------
# :mod:`multibody.outputs` builds the usual expressions from the SymPy model.
import matplotlib.pyplot as plt
import numpy as np
import sympy as sm
import sympy.physics.mechanics as me
from scipy.special import ellipk

from multibody import Event, System
from multibody.outputs import gravitational_potential_energy, kinetic_energy, position

theta, omega = me.dynamicsymbols("theta omega")
m, l, g = sm.symbols("m l g")
N = me.ReferenceFrame("N")
A = N.orientnew("A", "Axis", (theta, N.z))
A.set_ang_vel(N, omega * N.z)
O = me.Point("O")
O.set_vel(N, 0)
P = O.locatenew("P", -l * A.y)
P.v2pt_theory(O, N, A)
bob = me.Particle("bob", P, m)
kane = me.KanesMethod(N, [theta], [omega], kd_eqs=[theta.diff() - omega])
kane.kanes_equations([bob], [(P, -m * g * N.y)])

theta0 = 2.5
sys = System(kane, constants={m: 1.0, l: 1.0, g: 9.81},
             initial_conditions={theta: theta0, omega: 0.0},
             times=np.linspace(0.0, 10.0, 1001))
sys.outputs["energy"] = kinetic_energy(N, bob) + gravitational_potential_energy(-g * N.y, O, bob)
sys.outputs.update(position(P, O, N, "bob"))          # bob_x, bob_y, bob_z
print(list(sys.outputs))

# %%
# Events: the bottom of the swing
# -------------------------------
# ``Event(theta, direction=1)`` is every crossing of ``theta = 0`` upwards.
sys.integrate(events=[Event(theta, direction=1, name="bottom, moving right")])
events = sys.results.events
print(events[["event", "t"]])

# %%
# Checked against the closed forms
# --------------------------------
# The period of a pendulum of amplitude ``theta0`` is
# ``4 sqrt(l/g) K(sin^2(theta0/2))`` (``K`` in SciPy's parameter convention).
# The energy is exactly conserved: its drift is the integration error.
period = 4 * np.sqrt(1.0 / 9.81) * ellipk(np.sin(theta0 / 2) ** 2)
measured = np.diff(events["t"].to_numpy())
print(f"period: closed form {period:.10f} s, from the events {measured.mean():.10f} s "
      f"(largest difference {np.abs(measured - period).max():.1e} s)")
energy = sys.results["energy"]
print(f"energy drift over 10 s: {np.abs(energy - energy[0]).max():.1e} J "
      f"of {abs(energy[0]):.3f} J")

# %%
# A terminal event
# ----------------
# ``omega`` crosses zero upwards at the far turning point, half a period after
# the release (the initial time is never reported). The run stops there.
sys.integrate(events=[Event(omega, direction=1, terminal=True, name="turning point")])
print(sys.results.message)
stop = sys.results.events["t"].iloc[0]
print(f"half period: closed form {period / 2:.10f} s, event {stop:.10f} s")

# %%
# The outputs along the run
# -------------------------
sys.integrate()
r = sys.results
fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(8, 3.5))
ax0.plot(r["bob_x"], r["bob_y"])
ax0.set_aspect("equal")
ax0.set_xlabel("bob_x [m]")
ax0.set_ylabel("bob_y [m]")
ax0.set_title("The bob's path (an output)")
ax1.plot(r.times, r["energy"] - r["energy"][0])
for time in events["t"]:
    ax1.axvline(time, color="0.7", lw=0.8)
ax1.set_xlabel("Time [s]")
ax1.set_ylabel("E - E(0) [J]")
ax1.set_title("Energy drift; events in grey")
fig.tight_layout()
plt.show()
