"""
A bouncing ball: impacts, their accumulation point, then rest
=============================================================

A ball dropped from a height ``h`` onto a rigid floor with restitution ``e``
(an :class:`~multibody.contact.Impact`): each impact reverses its speed and
multiplies it by ``e``. The impacts come ever closer, infinitely many in a
finite time, and accumulate at ``t∞ = t1 (1 + e) / (1 - e)``, where
``t1 = sqrt(2 h / g)`` is the first. multibody ends that sequence in resting
contact: once a rebound would rise less than ten times ``atol``, the contact
is held and the ball lies on the floor. The catalog's
:func:`multibody.models.bouncing_ball` is this model.
"""

# %%
# The model and its run
# ---------------------
# ``sys.contacts`` holds the floor's impact; ``integrate()`` stops at each
# impact, applies the impulse and goes on from the new state.
import matplotlib.pyplot as plt
import numpy as np

from multibody.models import bouncing_ball

h, e, g = 1.0, 0.5, 9.81
sys = bouncing_ball(height=h, restitution=e, g=g)
sys.times = np.linspace(0.0, 2.0, 801)
states = sys.integrate()
events = sys.results.events
print(events[["event", "t", "v_z"]].head(8))
print(sys.results.stats)

# %%
# The impact times against their closed forms
# -------------------------------------------
# The ball hits the floor first at ``t1 = sqrt(2 h / g)`` with speed
# ``v1 = g t1``; after the n-th impact it flies ``2 e^n v1 / g``. So the n-th
# impact (n = 1, 2, ...) is at ``t_n = t1 (1 + 2 (e + ... + e^(n-1)))
# = t1 (1 + 2 e (1 - e^(n-1)) / (1 - e))``, and they accumulate at
# ``t∞ = t1 (1 + e) / (1 - e)``.
impacts = events[events["event"] == "impact"]["t"].to_numpy()
t1 = np.sqrt(2 * h / g)
n = np.arange(1, len(impacts) + 1)
closed = t1 * (1 + 2 * e * (1 - e ** (n - 1)) / (1 - e))
t_inf = t1 * (1 + e) / (1 - e)
print(f"{len(impacts)} impacts; largest |t_n - closed form| = "
      f"{np.abs(impacts - closed).max():.2e} s")
rest = events[events["event"] == "rest"]["t"].iloc[0]
print(f"at rest from t = {rest:.5f} s; t∞ = {t_inf:.5f} s")
assert np.abs(impacts - closed).max() < 1e-6
assert abs(rest - t_inf) < 1e-3
assert np.abs(states[sys.times > rest + 1e-3, 1]).max() < 1e-6      # z stays 0

# %%
# Height against time
# -------------------
fig, ax = plt.subplots(figsize=(7, 3.5))
ax.plot(sys.times, states[:, 1], label="z (integrated)")
ax.plot(impacts, np.zeros_like(impacts), "o", ms=4, color="C3", label="impacts")
ax.axvline(t_inf, ls=":", color="k", label="t∞ = t1 (1 + e)/(1 − e)")
ax.set_xlabel("t (s)")
ax.set_ylabel("height z (m)")
ax.legend(loc="center right")
fig.tight_layout()
plt.show()
