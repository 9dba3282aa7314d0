"""
Compliant contact: a block slides to rest, a ball rests on the floor
====================================================================

A compliant :class:`~multibody.contact.Contact` lets the bodies overlap a
little and pushes them apart with a force that grows with the overlap
(Hunt & Crossley's ``δⁿ (k + c δ')``), with regularized Coulomb friction
along the surface. Its forces are generalized forces of the model, compiled
with the equations. Two closed forms check it: a block sliding at ``v0`` on a
floor with friction ``μ`` stops after ``v0² / (2 μ g)``, and a ball resting
on a Hertzian floor (``k δ^1.5``) sinks in by ``(m g / k)^(1/n)``.
"""

# %%
# A block that slides to rest
# ---------------------------
# The catalog's :func:`multibody.models.sliding_block`: a point mass on the
# floor ``y = 0``, started at its resting penetration and sliding at 2 m/s.
import matplotlib.pyplot as plt

from multibody.models import resting_ball, sliding_block
from multibody.models.resting_ball import resting_penetration
from multibody.models.sliding_block import coulomb_distance, regularized_distance

m, g, mu, v0, slip = 1.0, 9.81, 0.5, 2.0, 1e-3
block = sliding_block(m=m, g=g, mu=mu, v0=v0, slip_speed=slip)
x = block.integrate()
print(block.results.stats)
coulomb = coulomb_distance(v0, mu, g)
print(f"stopped after {x[-1, 0]:.6f} m; Coulomb's v0²/(2μg) = {coulomb:.6f} m, "
      f"the regularized law's {regularized_distance(v0, mu, g, slip):.6f} m")
print(f"normal force at the end {block.results['floor_normal_force'][-1]:.4f} N (m g = {m * g})")
assert abs(x[-1, 0] - coulomb) < 1e-3

# %%
# The default integrator starts explicit and switches to Radau by itself when
# the block sticks and the contact makes the problem stiff.
fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 6))
t = block.times
axes[0].plot(t, x[:, 0])
axes[0].axhline(coulomb, ls=":", color="k", label="v0²/(2μg)")
axes[0].set_ylabel("x (m)")
axes[0].legend()
axes[1].plot(t, x[:, 2])
axes[1].axvline(v0 / (mu * g), ls=":", color="k", label="t = v0/(μg)")
axes[1].set_ylabel("vx (m/s)")
axes[1].legend()
axes[2].plot(t, block.results["floor_friction_force"])
axes[2].set_ylabel("friction (N)")
axes[2].set_xlabel("t (s)")
fig.tight_layout()

# %%
# A ball that comes to rest on a Hertzian floor
# ---------------------------------------------
# :func:`multibody.models.resting_ball`: a 0.1 kg ball of radius 2 cm dropped
# from 10 cm on ``k δ^1.5`` with damping. It bounces, loses energy at each
# contact and rests where the floor carries its weight, ``k δⁿ = m g``.
ball = resting_ball()
ball.integrate()
delta = ball.results["floor_penetration"]
expected = resting_penetration(0.1, 9.81, 1e5, 1.5)
print(f"resting penetration {delta[-1]:.6e} m; (mg/k)^(1/n) = {expected:.6e} m")
assert abs(delta[-1] / expected - 1) < 1e-6

fig, ax = plt.subplots(figsize=(7, 3))
ax.plot(ball.times, 1e3 * delta, label="penetration δ")
ax.axhline(1e3 * expected, ls=":", color="k", label="(mg/k)^(1/n)")
ax.set_ylim(-1, 2)
ax.set_xlabel("t (s)")
ax.set_ylabel("penetration (mm)")
ax.legend()
fig.tight_layout()
plt.show()
