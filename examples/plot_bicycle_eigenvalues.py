"""
The Whipple bicycle: eigenvalues against speed
==============================================

The Carvallo-Whipple bicycle with the benchmark parameters of Meijaard et al.
(2007), derived with Kane's method (:mod:`multibody.models.whipple_bicycle`:
knife-edge wheels rolling without slip, one configuration and three velocity
constraints). Linearized upright at each speed, its roll and steer block is
the benchmark's ``[[0, I], [-M^-1 (g K0 + v^2 K2), -v M^-1 C1]]``; its
eigenvalues against speed show the self-stable range between the weave and
capsize speeds.

J. P. Meijaard, J. M. Papadopoulos, A. Ruina, A. L. Schwab, "Linearized
dynamics equations for the balance and steer of a bicycle: a benchmark and
review", Proc. R. Soc. A 463 (2007) 1955-1982.
"""

# %%
# Derive and linearize
# --------------------
# ``lean_steer_matrix(system, v)`` linearizes the constrained model upright at
# speed ``v`` (the pitch solved from the configuration constraint, the
# dependent rates from the velocity constraints) and takes the rows and
# columns of roll ``q4``, steer ``q7`` and their rates.
import matplotlib.pyplot as plt
import numpy as np

from multibody.demos import lean_steer_matrix, weave_and_capsize_speeds
from multibody.models.whipple_bicycle import derive, whipple_bicycle

model = derive()
bicycle = whipple_bicycle(model, speed=5.0)
print(bicycle.states)

# %%
# Against the published matrices
# ------------------------------
# The paper's equation (A 21): ``M q'' + v C1 q' + (g K0 + v^2 K2) q = f`` with
# ``q = [roll, steer]``, its coefficient matrices as the paper prints them.
M = np.array([[80.81722, 2.31941332208709], [2.31941332208709, 0.29784188199686]])
C1 = np.array([[0.0, 33.86641391492494], [-0.85035641456978, 1.68540397397560]])
K0 = np.array([[-80.95, -2.59951685249872], [-2.59951685249872, -0.80329488458618]])
K2 = np.array([[0.0, 76.59734589573222], [0.0, 2.65431523794604]])


def benchmark(v, g=9.81):
    inverse = np.linalg.inv(M)
    return np.block([[np.zeros((2, 2)), np.eye(2)],
                     [-inverse @ (g * K0 + v**2 * K2), -v * inverse @ C1]])


speeds = np.linspace(0.0, 10.0, 101)
matrices = [lean_steer_matrix(bicycle, v) for v in speeds]
print(f"largest difference from the benchmark's A over 0..10 m/s: "
      f"{max(np.abs(a - benchmark(v)).max() for a, v in zip(matrices, speeds)):.1e}")

# Table 2 of the paper at 5 m/s: weave pair, capsize, castering.
table_2 = np.sort_complex([-0.77534188219585 + 4.46486771378823j,
                           -0.77534188219585 - 4.46486771378823j,
                           -0.32286642900409, -14.07838969279822])
ours = np.sort_complex(np.linalg.eigvals(matrices[50]))
print(f"eigenvalues at 5 m/s: {np.round(ours, 6)}; Table 2: {np.abs(ours - table_2).max():.1e} off")

# %%
# The weave and capsize speeds
# ----------------------------
# By Brent's method on smooth functions of the speed: the weave pair's real
# part, and ``det A`` (the capsize eigenvalue passes through zero).
v_weave, v_capsize = weave_and_capsize_speeds(bicycle)
print(f"weave speed   {v_weave:.14f} m/s (Meijaard et al. 2007: 4.29238253634111)")
print(f"capsize speed {v_capsize:.14f} m/s (Meijaard et al. 2007: 6.02426201538837)")

# %%
# The figure of the paper
# -----------------------
# :func:`multibody.plot.plot_eigenvalues` draws the real parts (dots) and the
# imaginary parts (crosses), and shades the speeds where every real part is
# negative: the self-stable range.
from multibody.plot import plot_eigenvalues

fig = plot_eigenvalues(speeds, [np.linalg.eigvals(a) for a in matrices],
                       parameter="speed v [m/s]")
ax = fig.axes[0]
for v, label in ((v_weave, "weave"), (v_capsize, "capsize")):
    ax.axvline(v, color="0.3", linestyle=":", linewidth=1)
    ax.annotate(f"{label} {v:.3f}", (v, 9.5), rotation=90, va="top", ha="right", fontsize=8)
ax.set_ylim(-10, 10)
ax.set_title("Benchmark bicycle, upright: eigenvalues against speed")
plt.show()

# %%
# Self-stable at 5 m/s
# --------------------
# The nonlinear model, pushed in roll (0.5 rad/s) at 5 m/s: inside the stable
# range the lean and steer oscillations decay with no rider control.
bicycle.times = np.linspace(0.0, 5.0, 151)
bicycle.integrate()
r = bicycle.results
print(f"largest constraint residual {r.constraint_residuals.abs().max().max():.1e}; "
      f"largest roll {np.abs(r['q4']).max():.2e} rad, over the last second "
      f"{np.abs(r['q4'][-31:]).max():.2e} rad")
fig, ax = plt.subplots(figsize=(7, 3.2))
ax.plot(r.times, np.rad2deg(r["q4"]), label="roll $q_4$")
ax.plot(r.times, np.rad2deg(r["q7"]), label="steer $q_7$")
ax.set_xlabel("Time [s]")
ax.set_ylabel("Angle [deg]")
ax.legend()
plt.show()

# %%
# The same run in 3D (the view follows the rear contact point).
from IPython.display import IFrame

from multibody.models.whipple_bicycle import scene

scene(model, bicycle).save_html("plot_bicycle_eigenvalues_scene.html", plot=["q4", "q7"])
IFrame("plot_bicycle_eigenvalues_scene.html", width="100%", height=480)
