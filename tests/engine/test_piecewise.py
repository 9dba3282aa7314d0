"""Piecewise, relations and the functions SymPy writes with them, in the C engine.

The constant hoisting once replaced the conditions of a ``Piecewise`` (and
its ``(0, True)`` pair) by symbols, and ``Piecewise`` raised TypeError, so
any such input or equation crashed the C engine.
"""

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody.codegen.hoist import hoist_constants
from multibody.models import multidof_holonomic


def test_hoisting_keeps_piecewise_conditions():
    x, a, b = sm.symbols("x a b", real=True)
    expr = sm.Piecewise((a * b * x, x > a + b), (a * b, True)) + sm.Max(x, a * b)
    (hoisted,), constants = hoist_constants([expr], {x})
    assert hoisted.has(sm.Piecewise) and constants
    values = {x: 0.3, a: 0.1, b: 0.7}
    for values[x] in (0.3, 1.5):
        k = {s: e.xreplace(values) for s, e in constants.items()}
        assert float(hoisted.xreplace(k).xreplace(values)) == pytest.approx(
            float(expr.xreplace(values)), rel=1e-14)


def _inputs(m, t):
    """Input expressions using Piecewise, Max, Min, Abs, sign and Heaviside of
    states, constants and time (substituted into the equations)."""
    q1, q2, q3 = m.q
    u1 = m.u[0]
    force = (sm.Piecewise((m.k * (q1 - m.l), q1 > m.l), (-m.k * q1 / 2, q1 < -m.l),
                          (0, True))
             + sm.Max(u1, m.c * q2, 0) - sm.Abs(q3) * sm.sign(u1)
             + 3 * sm.Heaviside(t - 1))
    torque = sm.Min(q2, m.l) + sm.Piecewise((1, t > 0.5), (0, True)) * sm.Heaviside(q3)
    return {m.F: force, m.T: torque}


def test_piecewise_rhs_matches_numpy(seed_model, assert_c_matches_numpy):
    system = multidof_holonomic(seed_model)
    index = {s: i for i, s in enumerate(system.specifieds_symbols)}
    t = me.dynamicsymbols._t
    expressions = {index[s]: e for s, e in _inputs(seed_model, t).items()}
    assert_c_matches_numpy(system, expressions, np.random.default_rng(11), n_points=40,
                           t_max=2.0)


@pytest.mark.parametrize("method", ["RK45", "DOP853", "BDF"])
def test_piecewise_input_integrates_like_numpy(seed_model, method):
    t = me.dynamicsymbols._t
    m = seed_model
    results = []
    for backend in ("c", "numpy"):
        system = multidof_holonomic(m)
        system.times = np.linspace(0.0, 2.0, 41)
        system.specifieds = {m.F: sm.Piecewise((1, t > 1), (0, True)),
                             m.T: sm.Max(m.q[2], 0) + sm.Abs(m.u[0])}
        system.backend = backend
        results.append(np.asarray(system.integrate(method=method, rtol=1e-10, atol=1e-10)))
    np.testing.assert_allclose(results[0], results[1], atol=1e-6)
