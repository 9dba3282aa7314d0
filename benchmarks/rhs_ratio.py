"""rhs of the 32-link pendulum on a cart: multibody's forming vs SymPy's, in one process.

    python benchmarks/rhs_ratio.py [n]

Both engines integrate the same 10 s (defaults); one rhs evaluation is the
integration's time over its evaluations, best of 7 alternating runs (the
machine is shared: the best is the least disturbed). Takes kanes_equations()
and the classic code generation first (minutes at n = 32).
"""

import os
import sys
import time

import numpy as np

from multibody import System
from multibody.models.n_link_pendulum_on_cart import derive

n = int(sys.argv[1]) if len(sys.argv) > 1 else 32
new_model, old_model = derive(n), derive(n, formed=True)
systems = {}
for name, model, eom in (("multibody forming", new_model, new_model.system),
                         ("sympy kanes_equations", old_model, old_model.kane)):
    constants = dict.fromkeys(model.m, 1.0)
    constants.update(dict.fromkeys(model.l[1:], 1.0))
    constants[model.g] = 9.81
    systems[name] = System(eom, constants=constants, specifieds={model.F: 0.0},
                           initial_conditions=dict.fromkeys(model.q[1:], 0.1),
                           times=np.linspace(0, 10, 1001))
    systems[name].integrate()
best = {name: float("inf") for name in systems}
for _ in range(7):
    for name, s in systems.items():
        engine = next(iter(s._engines.values()))
        a = time.perf_counter()
        s.integrate()
        best[name] = min(best[name], (time.perf_counter() - a) / engine.last_stats["evaluations"])
for name, value in best.items():
    print(f"n = {n}, {name}: rhs {value * 1e6:.2f} us")
print(f"ratio sympy / multibody: {best['sympy kanes_equations'] / best['multibody forming']:.2f}"
      f" (load average {os.getloadavg()[0]:.1f})")
