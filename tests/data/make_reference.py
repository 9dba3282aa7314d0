"""Regenerate ``pydy_seed.npz``: PyDy's trajectories of the seed, the test oracle.

Run from the repository root with PyDy installed (it is in the ``test`` extra)::

    .venv/bin/python tests/data/make_reference.py

The model is the seed's (derived by ``multibody.models.multidof_holonomic.derive``,
the seed's SymPy code), integrated by PyDy's own ``System`` (``odeint``) for each of the seed's four
ways of giving the specified inputs and for the ``q1 = 5`` variant. Times are
the seed's: 500 values over 20 s.

Each case is integrated with ``rtol = atol = 1e-12``: with its defaults
(1.49e-8) PyDy's own error on the ``q1 = 5`` variant is 3.3e-6, so its default
output could not serve as a 1e-6 oracle. The seed's own case is also stored
at PyDy's defaults (``pydy_defaults``), to compare accuracy with.
"""

from pathlib import Path

import numpy as np
from pydy.system import System

from multibody.models.multidof_holonomic import derive

# Only the SymPy derivation is shared with multibody (it is the seed's code);
# the numbers come from PyDy. The port test checks the seed's own derivation,
# line for line in examples/, against these trajectories too.
m = derive()
kane, q1, q2, q3 = m.kane, *m.q
u1, u2, u3 = m.u
F, T = m.F, m.T
k, c, ma, mb, mc, IB_bo, l, kT, g = m.k, m.c, m.ma, m.mb, m.mc, m.IB_bo, m.l, m.kT, m.g


def sin_f(x, t):
    return 1.0 * np.sin(2 * np.pi * t)


def sin_f_t(x, t):
    return np.array([5.0 * np.sin(2.0 * np.pi * t), 10.0 * np.cos(2.0 * np.pi * t)])


CASES = {
    "constants": {F: 0.0, T: 1.0},
    "array": {(F, T): np.array([0.0, 1.0])},
    "function_per_symbol": {F: sin_f, T: 1.0},
    "function_for_tuple": {(F, T): sin_f_t},
}


def run(specifieds, q1_initial=1.0, **tolerances):
    sys = System(kane)
    sys.constants = {ma: 1.0, mb: 2.0, mc: 1.0, g: 9.81, l: 2.0, IB_bo: 2.0, c: 10.0,
                     k: 60.0, kT: 10.0}
    sys.times = np.linspace(0.0, 20.0, num=500)
    sys.initial_conditions = {q1: q1_initial, q2: 0.0, q3: 0.0, u1: 0.0, u2: 0.0, u3: 0.0}
    sys.specifieds = specifieds
    assert list(sys.states) == [q1, q2, q3, u1, u2, u3]
    return sys.times, sys.integrate(**tolerances)


if __name__ == "__main__":
    data = {}
    tight = {"rtol": 1e-12, "atol": 1e-12}
    for name, specifieds in CASES.items():
        data["times"], data[name] = run(specifieds, **tight)
    _, data["function_for_tuple_q1_5"] = run(CASES["function_for_tuple"], 5.0, **tight)
    _, data["pydy_defaults"] = run(CASES["function_for_tuple"])
    out = Path(__file__).with_name("pydy_seed.npz")
    np.savez_compressed(out, **data)
    print(f"wrote {out} ({out.stat().st_size} bytes): {', '.join(data)}")
