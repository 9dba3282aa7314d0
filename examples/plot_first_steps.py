"""
First steps: a pendulum from SymPy to a plot
============================================

Describe a pendulum with ``sympy.physics.mechanics``, hand Kane's equations to
:class:`multibody.System`, integrate them (generated C, compiled once and cached) and
plot the result. The period of small swings is checked against ``2 pi sqrt(l / g)``.
"""

# %%
# The model: one rigid rod swinging about a pin, with gravity.
import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System
from multibody.plot import plot_states

theta, omega = me.dynamicsymbols('theta omega')
m, l, g = sm.symbols('m l g')
N = me.ReferenceFrame('N')
A = N.orientnew('A', 'Axis', (theta, N.z))
A.set_ang_vel(N, omega * N.z)
O = me.Point('O')
O.set_vel(N, 0)
P = O.locatenew('P', -l * A.y)
P.v2pt_theory(O, N, A)
bob = me.Particle('bob', P, m)
kane = me.KanesMethod(N, [theta], [omega], kd_eqs=[theta.diff() - omega])
kane.kanes_equations([bob], [(P, -m * g * N.y)])

# %%
# The System: constants, a small initial angle, output times.
sys = System(kane, constants={m: 1.0, l: 1.0, g: 9.81},
             initial_conditions={theta: 0.05}, times=np.linspace(0.0, 10.0, 1001))
x = sys.integrate()
print(sys.results.stats)

# %%
# The period from the upward zero crossings of the angle, against the small-angle law.
angle = sys.results['theta']
t = sys.times
up = np.flatnonzero((angle[:-1] < 0) & (angle[1:] >= 0))
crossings = t[up] - angle[up] * (t[up + 1] - t[up]) / (angle[up + 1] - angle[up])
period = np.diff(crossings).mean()
print(f"period {period:.5f} s, small-angle law {2 * np.pi * np.sqrt(1.0 / 9.81):.5f} s")

# %%
# Every state against time.
fig = plot_states(sys)
