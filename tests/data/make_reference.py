"""Regenerate ``pydy_seed.npz``: PyDy's trajectories of the seed, the test oracle.

Run from the repository root with PyDy installed (it is in the ``test`` extra)::

    .venv/bin/python tests/data/make_reference.py

The model is derived here straight from the seed document's code (not from
``multibody.models``), and integrated by PyDy's own ``System`` (``odeint``) for each of the seed's four
ways of giving the specified inputs and for the ``q1 = 5`` variant. Times are
the seed's: 500 values over 20 s.

Each case is integrated with ``rtol = atol = 1e-12``: with its defaults
(1.49e-8) PyDy's own error on the ``q1 = 5`` variant is 3.3e-6, so its default
output could not serve as a 1e-6 oracle. The seed's own case is also stored
at PyDy's defaults (``pydy_defaults``), to compare accuracy with.
"""

from pathlib import Path

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me
from pydy.system import System

q1, q2, q3 = me.dynamicsymbols('q1, q2, q3')
u1, u2, u3 = me.dynamicsymbols('u1, u2, u3')
F, T = me.dynamicsymbols('F, T')
k, c, ma, mb, mc, IB_bo, l, kT, g = sm.symbols('k, c, m_a, m_b, m_c, I_{B_bo}, l, k_T, g')
N = me.ReferenceFrame('N')
B = N.orientnew('B', 'Axis', (q2, N.z))
C = B.orientnew('C', 'Axis', (q3, N.z))
O = me.Point('O')
Pab = O.locatenew('P_{ab}', q1 * N.x)
Bo = Pab.locatenew('B_o', - 2 * l / 3 * B.y)
Pbc = Pab.locatenew('P_{bc}', -l * B.y)
Pc = Pbc.locatenew('P_c', -l * C.y)
Pab.set_vel(N, Pab.pos_from(O).dt(N))
Bo.v2pt_theory(Pab, N, B)
Pbc.v2pt_theory(Pab, N, B)
Pc.v2pt_theory(Pbc, N, C)
u1_eq = sm.Eq(u1, Pab.vel(N).dot(N.x))
u2_eq = sm.Eq(u2, Bo.vel(N).dot(B.x))
u3_eq = sm.Eq(u3, C.ang_vel_in(B).dot(B.z))
qdots = sm.solve([u1_eq, u2_eq, u3_eq], q1.diff(), q2.diff(), q3.diff())
Pab.set_vel(N, Pab.vel(N).subs(qdots).simplify())
Bo.set_vel(N, Bo.vel(N).subs(qdots).express(B).simplify())
Pc.set_vel(N, Pc.vel(N).subs(qdots).simplify())
B.set_ang_vel(N, B.ang_vel_in(N).subs(qdots).simplify())
C.set_ang_vel(B, u3 * N.z)
IB = me.inertia(B, 0, 0, IB_bo)
Rab = (F - k*q1 - c*qdots[q1.diff()]) * N.x
Rbo = -(mb*g)*N.y
Rc = -(mc*g)*N.y
TB = (T + kT*q3)*N.z
TC = -kT*q3*N.z
kdes = [u1_eq.rhs - u1_eq.lhs, u2_eq.rhs - u2_eq.lhs, u3_eq.rhs - u3_eq.lhs]
block = me.Particle('block', Pab, ma)
pendulum = me.RigidBody('pendulum', Bo, B, mb, (IB, Bo))
bob = me.Particle('bob', Pc, mc)
loads = [(Pab, Rab), (Bo, Rbo), (Pc, Rc), (B, TB), (C, TC)]
kane = me.KanesMethod(N, (q1, q2, q3), (u1, u2, u3), kd_eqs=kdes)
fr, frstar = kane.kanes_equations([block, pendulum, bob], loads=loads)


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
