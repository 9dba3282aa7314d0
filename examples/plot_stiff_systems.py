"""
Stiff systems: Radau, BDF and stiffness detection
=================================================

A light mass on a stiff, damped link to a heavier mass on a soft spring: one
slow mode (1 rad/s) and one fast, strongly damped one (eigenvalues near
``-5e4 +- 8.7e4 i``). An explicit method must take steps of about 3e-5 s for
stability long after the fast mode has died out; an implicit one steps over
it. The default ``method='auto'`` starts explicit, detects the stiffness
(Hairer's test) and goes on with the compiled Radau IIA. The system is linear,
so the exact solution is known: ``x(t) = expm(A t) x0``.
"""

# %%
# The model
# ---------
import warnings

import matplotlib.pyplot as plt
import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System
from multibody.integrators import StiffnessWarning

x1, x2, v1, v2 = me.dynamicsymbols("x1 x2 v1 v2")
m1, m2, k1, k2, c2 = sm.symbols("m1 m2 k1 k2 c2")
N = me.ReferenceFrame("N")
O = me.Point("O")
O.set_vel(N, 0)
P1 = O.locatenew("P1", x1 * N.x)
P1.set_vel(N, v1 * N.x)
P2 = O.locatenew("P2", x2 * N.x)
P2.set_vel(N, v2 * N.x)
link = k2 * (x2 - x1) + c2 * (v2 - v1)
kane = me.KanesMethod(N, [x1, x2], [v1, v2], kd_eqs=[x1.diff() - v1, x2.diff() - v2])
kane.kanes_equations([me.Particle("p1", P1, m1), me.Particle("p2", P2, m2)],
                     [(P1, (-k1 * x1 + link) * N.x), (P2, -link * N.x)])

numbers = {m1: 1.0, m2: 0.01, k1: 1.0, k2: 1e8, c2: 1e3}
x0 = np.array([1.0, 1.001, 0.0, 0.0])             # the link stretched by 1 mm, at rest
sys = System(kane, constants=numbers, initial_conditions=dict(zip([x1, x2, v1, v2], x0)),
             times=np.linspace(0.0, 3.0, 301))

# %%
# The exact solution
# ------------------
# ``A`` written out by hand from Newton's law (not from the model above), and
# ``expm(A t) x0`` from its eigen-decomposition in 30-digit arithmetic
# (mpmath): in doubles, the fast mode's eigenvalues of size 1e5 cost digits.
import mpmath

A = [[0, 0, 1, 0], [0, 0, 0, 1],
     [-1 - 1e8, 1e8, -1e3, 1e3],
     [1e8 / 0.01, -1e8 / 0.01, 1e3 / 0.01, -1e3 / 0.01]]
print("eigenvalues:", np.round(np.linalg.eigvals(np.array(A)), 3))
with mpmath.workdps(30):
    mass2 = mpmath.mpf("0.01")
    A_mp = mpmath.matrix([[0, 0, 1, 0], [0, 0, 0, 1],
                          [-1 - mpmath.mpf(1e8), 1e8, -1e3, 1e3],
                          [1e8 / mass2, -1e8 / mass2, 1e3 / mass2, -1e3 / mass2]])
    E, V = mpmath.eig(A_mp)
    coefficients = mpmath.lu_solve(V, mpmath.matrix([1, mpmath.mpf("1.001"), 0, 0]))
    exact = np.array([[float(mpmath.re(sum(V[i, j] * coefficients[j]
                                           * mpmath.exp(E[j] * mpmath.mpf(t))
                                           for j in range(4))))
                       for i in range(4)] for t in sys.times])

# %%
# Four methods
# ------------
# An explicit method chosen by name keeps going, and warns once that the
# problem looks stiff. ``'BDF'`` is SciPy's, stepped from Python with the
# compiled right-hand side and Jacobian.
rows = []
for method in ("DOP853", "auto", "Radau", "BDF"):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", StiffnessWarning)
        x = sys.integrate(method=method, progress=False)
    stats = sys.results.stats          # wall_time: the loop alone, no compiling
    error = np.abs(x - exact).max(axis=0)[:2].max()  # the positions
    rows.append((method, stats.steps, stats.evaluations, stats.wall_time, error))
    print(f"{method:>6}: {stats}; positions {error:.1e} m from the exact solution")
    for warning in caught:
        if issubclass(warning.category, StiffnessWarning):
            print("        StiffnessWarning:", str(warning.message).split(";")[0])

# %%
# The explicit method's step size is held by stability for the whole run; the
# implicit ones take few steps once the fast mode has decayed. (The first
# implicit run also compiles the generated Jacobian, once; the times below are
# the integration loops' own.)
fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(9, 3.5))
ax0.plot(sys.times, exact[:, 0], label="$x_1$")
ax0.plot(sys.times, 1e3 * (exact[:, 1] - exact[:, 0]), label="link stretch [mm]")
ax0.set_xlabel("Time [s]")
ax0.legend()
names = [row[0] for row in rows]
ax1.bar(names, [row[1] for row in rows])
ax1.set_yscale("log")
ax1.set_ylabel("accepted steps")
for i, row in enumerate(rows):
    ax1.annotate(f"{row[3] * 1e3:.3g} ms", (i, row[1]), ha="center", va="bottom", fontsize=8)
ax1.set_title("steps, and the loop's time", fontsize=10)
fig.tight_layout()
plt.show()
