"""From the seed to its linear model, its modes and an LQR controller.

The seed system (a block on a spring and damper carrying a compound and a
simple pendulum, driven by a force F on the block and a torque T on the
pendulum) is linearized about its equilibrium with the pendulums hanging;
its modes are listed; an LQR gain is computed from the linear model and
closed around the nonlinear system as SymPy feedback expressions, which are
compiled with the equations.

    python examples/seed_linear_model.py
"""

import numpy as np
import sympy as sm

from multibody.models.multidof_holonomic import derive, multidof_holonomic

model = derive()
sys = multidof_holonomic(model)
F, T = model.F, model.T

# The equilibrium with no inputs: the block where its spring is relaxed, hanging pendulums.
sys.specifieds = {F: 0.0, T: 0.0}
equilibrium = sys.equilibrium(guess={"q1": 0.5, "q2": 0.1, "q3": -0.1})
print("equilibrium:", {str(s): round(v, 12) + 0.0 for s, v in equilibrium.items()})

# The linear model x' = A x + B r about it, from the compiled exact Jacobians.
lin = sys.linearize(equilibrium)
print(lin)
print("A =\n", np.array2string(lin.A, precision=4, suppress_small=True))
print("B =\n", np.array2string(lin.B, precision=4, suppress_small=True))

# Its modes: eigenvalue, frequency, damping ratio and shape by state.
modes = lin.modes()
print(modes[["eigenvalue", "frequency_hz", "damping_ratio"]].round(4).to_string())

# An LQR gain for r = -K (x - x_eq): weight the angles and the block's position.
K = lin.lqr(Q=np.diag([10.0, 100.0, 100.0, 1.0, 1.0, 1.0]), R=np.diag([0.1, 0.1]))
print("K =\n", np.array2string(K, precision=3))
closed = np.linalg.eigvals(lin.A - lin.B @ K)
print("closed-loop eigenvalues, real parts:", np.round(np.sort(closed.real), 3))

# Closed around the nonlinear system: the gains are constants of the system, and the
# feedback expressions are compiled with the equations.
gains = sm.Matrix(2, 6, lambda i, j: sm.Symbol(f"k_{i}{j}"))
deviation = sm.Matrix([s - equilibrium[s] for s in sys.states])
feedback = -gains * deviation
sys.specifieds = {F: feedback[0], T: feedback[1]}
sys.constants.update({gains[i, j]: K[i, j] for i in range(2) for j in range(6)})
sys.initial_conditions = {**equilibrium, model.q[1]: 0.5}     # push the pendulum 0.5 rad
sys.times = np.linspace(0.0, 10.0, 501)
x = sys.integrate()
print(f"largest |q2| after 5 s, from 0.5 rad: with LQR {abs(x[250:, 1]).max():.2e} rad,",
      end=" ")
sys.specifieds = {F: 0.0, T: 0.0}
for gain in gains:                      # no longer constants of the system
    del sys.constants[gain]
x = sys.integrate()
print(f"without {abs(x[250:, 1]).max():.2e} rad")
