"""
Parameter sweeps and Monte Carlo to xarray
==========================================

:meth:`multibody.System.sweep` integrates a system once per set of values,
in compiled C from a thread pool, and returns an :class:`xarray.Dataset`:
one variable per state (dims ``run`` and ``time``), the swept values as
coordinates on ``run``. A grid over two parameters unstacks into one dimension
per parameter; samples drawn with NumPy make a Monte Carlo.
"""

# %%
# A grid, checked against the closed form
# ---------------------------------------
# A mass on a spring and damper, swept over 8 stiffnesses and 4 dampings (32
# runs, every pair). Each run's motion is the free damped oscillator's closed
# form.
import matplotlib.pyplot as plt
import numpy as np

from multibody.models import mass_spring_damper
from multibody.models.mass_spring_damper import closed_form

sys = mass_spring_damper()                  # m = 1, x0 = 1, 10 s at 201 times
ds = sys.sweep({"k": np.linspace(1.0, 8.0, 8), "c": [0.1, 0.3, 0.6, 1.0]})
print(ds)

error = max(np.abs(ds["x"].isel(run=i).values
                   - closed_form(ds["time"].values, 1.0, float(ds["c"][i]), float(ds["k"][i]),
                                 1.0, 0.0)).max()
            for i in range(ds.sizes["run"]))
print(f"largest difference from the closed form over the 32 runs: {error:.1e}")

# %%
# Unstacked: one dimension per parameter
# --------------------------------------
# ``ds.attrs['parameters']`` names the swept coordinates; ``set_index`` and
# ``unstack`` turn ``run`` into ``k`` and ``c``. The RMS displacement over the
# run, against both:
grid = ds.set_index(run=ds.attrs["parameters"]).unstack("run")
rms = np.sqrt((grid["x"] ** 2).mean("time"))
print(rms.dims, rms.shape)
fig, ax = plt.subplots(figsize=(6, 3.5))
rms.plot.line(x="k", hue="c", ax=ax, marker="o")
ax.set_title("RMS of x over 10 s")
plt.show()

# %%
# A Monte Carlo of the seed system
# --------------------------------
# 500 samples of the two masses and the spring stiffness of the seed system,
# zipped (``grid=False``): the spread of the compound pendulum's angle over
# time. Every run reports its status.
from multibody.models import multidof_holonomic

seed = multidof_holonomic()
rng = np.random.default_rng(0)
n = 500
samples = {"m_a": rng.normal(1.0, 0.1, n), "m_b": rng.normal(2.0, 0.2, n),
           "k": rng.normal(60.0, 6.0, n)}
mc = seed.sweep(samples, grid=False)
print(set(mc["status"].values))

# %%
# A run of the sweep is the run ``integrate()`` makes with its values (the same
# compiled model and options):
seed.constants.update({"m_a": samples["m_a"][7], "m_b": samples["m_b"][7],
                       "k": samples["k"][7]})
alone = seed.integrate()
print(f"run 7 vs integrate(): {np.abs(mc['q2'].isel(run=7).values - alone[:, 1]).max():.1e}")

q2 = np.rad2deg(mc["q2"])
low, high = q2.quantile([0.05, 0.95], dim="run")
fig, ax = plt.subplots(figsize=(7, 3.2))
ax.fill_between(mc["time"], low, high, alpha=0.35, label="5 to 95 % of the runs")
ax.plot(mc["time"], q2.median("run"), label="median")
ax.set_xlabel("Time [s]")
ax.set_ylabel("$q_2$ [deg]")
ax.set_title(f"Seed system, {n} samples of $m_a$, $m_b$ and $k$")
ax.legend(loc="upper right")
plt.show()
