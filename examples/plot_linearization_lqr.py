"""
Linearization, modes and LQR
============================

The seed system (a block on a spring and damper carrying a compound and a
simple pendulum, driven by a force ``F`` and a torque ``T``) is linearized about
its equilibrium: ``x' = A x + B r``, from the compiled exact Jacobians (no
finite differences). Its modes are listed, an LQR gain is computed from the
linear model, and the gain is closed around the nonlinear system as SymPy
feedback expressions, compiled with the equations.
"""

# %%
# Equilibrium and linear model
# ----------------------------
import matplotlib.pyplot as plt
import numpy as np
import sympy as sm

from multibody.models.multidof_holonomic import derive, multidof_holonomic

model = derive()
sys = multidof_holonomic(model)
F, T = model.F, model.T
sys.specifieds = {F: 0.0, T: 0.0}
equilibrium = sys.equilibrium(guess={"q1": 0.5, "q2": 0.1, "q3": -0.1})
print({str(s): round(v, 9) + 0.0 for s, v in equilibrium.items()})
lin = sys.linearize(equilibrium)
print(lin)

# %%
# Checked against SymPy
# ---------------------
# At an equilibrium (where the forcing vanishes) ``A = M^-1 df/dx`` and
# ``B = M^-1 df/dr``, with SymPy's own mass matrix ``M`` and forcing ``f`` of
# the formed ``KanesMethod``, lambdified and differentiated by complex steps
# (exact to round-off: no difference of nearby values is taken).
kane = model.kane
states, inputs = list(sys.states), [F, T]
M_of = sm.lambdify([states], kane.mass_matrix_full.subs(sys.constants))
f_of = sm.lambdify([states + inputs], kane.forcing_full.subs(sys.constants))
x_eq = np.array([equilibrium[s] for s in states] + [0.0, 0.0], dtype=complex)
h = 1e-30
jacobian = np.column_stack([f_of(x_eq + 1j * h * e).imag.ravel() / h
                            for e in np.eye(len(x_eq))])
M = M_of(x_eq[:6].real)
A_sympy = np.linalg.solve(M, jacobian[:, :6])
B_sympy = np.linalg.solve(M, jacobian[:, 6:])
print(f"A from SymPy: {np.abs(A_sympy - lin.A).max():.1e} off; "
      f"B: {np.abs(B_sympy - lin.B).max():.1e} off")

# %%
# Modes
# -----
# Each eigenvalue with its frequency, damping ratio and shape (by state).
modes = lin.modes()
print(modes[["eigenvalue", "frequency_hz", "damping_ratio"]].round(4).to_string())

# %%
# An LQR controller, closed around the nonlinear system
# -----------------------------------------------------
# ``r = -K (x - x_eq)``. The gains become constants of the system and the
# feedback SymPy expressions of the states, compiled with the equations.
K = lin.lqr(Q=np.diag([10.0, 100.0, 100.0, 1.0, 1.0, 1.0]), R=np.diag([0.1, 0.1]))
closed = np.linalg.eigvals(lin.A - lin.B @ K)
print("closed-loop eigenvalues, real parts:", np.round(np.sort(closed.real), 3))

gains = sm.Matrix(2, 6, lambda i, j: sm.Symbol(f"k_{i}{j}"))
deviation = sm.Matrix([s - equilibrium[s] for s in sys.states])
feedback = -gains * deviation
sys.specifieds = {F: feedback[0], T: feedback[1]}
sys.constants.update({gains[i, j]: K[i, j] for i in range(2) for j in range(6)})
push = 0.05
sys.initial_conditions = {**equilibrium, model.q[1]: push}      # the pendulum pushed 0.05 rad
sys.times = np.linspace(0.0, 10.0, 501)
controlled = sys.integrate()

# %%
# For a small push the nonlinear closed loop follows the linear prediction
# ``expm((A - B K) t) x0``; the difference is of second order in the push.
from scipy.linalg import expm

x0 = np.array([sys.initial_conditions[s] - equilibrium[s] for s in sys.states])
step = expm((lin.A - lin.B @ K) * (sys.times[1] - sys.times[0]))   # evenly spaced times
predicted = [x0]
for _ in sys.times[1:]:
    predicted.append(step @ predicted[-1])
predicted = np.array(predicted)
print(f"nonlinear vs linear closed loop: {np.abs(controlled - predicted).max():.1e} "
      f"(push {push} rad, push squared {push**2:.1e})")

sys.specifieds = {F: 0.0, T: 0.0}
for gain in gains:                        # no longer constants of the system
    del sys.constants[gain]
free = sys.integrate()

fig, ax = plt.subplots(figsize=(7, 3.5))
ax.plot(sys.times, np.rad2deg(free[:, 1]), label="$q_2$, no control")
ax.plot(sys.times, np.rad2deg(controlled[:, 1]), label="$q_2$, LQR")
ax.plot(sys.times, np.rad2deg(predicted[:, 1]), "k:", label="$q_2$, linear prediction")
ax.set_xlabel("Time [s]")
ax.set_ylabel("Angle [deg]")
ax.legend()
plt.show()
