"""
Identification: constants from measured motion
==============================================

:meth:`multibody.System.identify` fits constants (and, where asked, initial
states) to measured states or outputs by single shooting: SciPy's
``least_squares`` on the compiled integrator, on a copy of the system. Here
the seed system's spring, damper and torsion-spring constants are recovered
from 200 noisy samples of its motion, with standard errors from the
Jacobian at the optimum.
"""

# %%
# Synthetic measurements
# ----------------------
# The seed system with its true constants ``k = 60``, ``c = 10``, ``k_T = 10``,
# sampled 200 times over 20 s, with noise of standard deviation 0.01 added to
# every state.
import matplotlib.pyplot as plt
import numpy as np

from multibody.models import multidof_holonomic

sys = multidof_holonomic()
t = np.linspace(0.0, 20.0, 200)
sys.times = t
truth = sys.integrate()
rng = np.random.default_rng(0)
measured = truth + rng.normal(0.0, 0.01, truth.shape)

# %%
# Fit
# ---
# Bounds for each unknown, and a guess away from the truth.
fit = sys.identify({"k": (1, 200), "c": (0.1, 50), "k_T": (0.1, 50)}, measured, t,
                   guess={"k": 50, "c": 8, "k_T": 8})
print(fit.success, f"{fit.iterations} iterations, {fit.evaluations} integrations, "
      f"{fit.wall_time:.2f} s")
true = {"k": 60.0, "c": 10.0, "k_T": 10.0}
for symbol, value in fit.constants.items():
    error = fit.standard_errors[symbol]
    name = str(symbol)
    print(f"{name:>4} = {value:.4f} +- {error:.4f}  (true {true[name]:g}: "
          f"{abs(value - true[name]) / error:.1f} standard errors away)")
print(f"sigma of the residuals {fit.sigma:.4f} (the noise added: 0.01)")

# %%
# The estimates lie within a few standard errors of the truth, and the
# residuals' spread is the noise's: the model explains everything else.
fig, (ax0, ax1) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
ax0.plot(t, measured[:, 1], ".", ms=3, label="measured $q_2$")
ax0.plot(fit.trajectory.times, fit.trajectory["q2"], label="fitted model")
ax0.set_ylabel("$q_2$ [rad]")
ax0.legend()
ax1.plot(t, fit.residuals["q2"], ".", ms=3)
ax1.set_ylabel("residual [rad]")
ax1.set_xlabel("Time [s]")
plt.show()
