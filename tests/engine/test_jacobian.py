"""The compiled analytic Jacobian matches central finite differences of the rhs."""

import numpy as np

from multibody.codegen.c_engine import CEngine
from multibody.models import multidof_holonomic, n_link_pendulum_on_cart


def _finite_difference(engine, t, x, p, r, step=1e-6):
    columns = []
    for j in range(len(x)):
        dx = np.zeros_like(x)
        dx[j] = step
        columns.append((engine.rhs(t, x + dx, p, r) - engine.rhs(t, x - dx, p, r)) / (2 * step))
    return np.array(columns).T


def _check(system, expressions, rng, random_arguments):
    eom = system.equations
    engine = CEngine(eom, expressions)
    for t, x, p, r in random_arguments(eom, rng, 5, 3.0):
        jac = engine.jacobian(t, x, p, r)
        fd = _finite_difference(engine, t, x, p, r)
        np.testing.assert_allclose(jac, fd, rtol=1e-6, atol=1e-6 * max(1, np.abs(fd).max()))


def test_seed_jacobian(seed_model, seed_expressions, random_arguments):
    system = multidof_holonomic(seed_model)
    index = {s: i for i, s in enumerate(system.specifieds_symbols)}
    _check(system, {index[s]: e for s, e in seed_expressions.items()},
           np.random.default_rng(4), random_arguments)


def test_n_link_jacobian(random_arguments):
    _check(n_link_pendulum_on_cart(3, joint_torques=True), {}, np.random.default_rng(5),
           random_arguments)


def test_constrained_jacobians(four_bar_model, rod_pendulum, random_arguments):
    """Constrained models: M holds the constraint rows and is not symmetric.

    The four-bar (formed by SymPy, two loop-closure constraints) and the rod
    pendulum both formed by SymPy and by multibody's own program.
    """
    from multibody.models import four_bar

    rng = np.random.default_rng(6)
    _check(four_bar(four_bar_model), {}, rng, random_arguments)
    for formed in (True, False):
        system, _ = rod_pendulum(formed=formed)
        assert bool(system.equations.program) is not formed
        _check(system, {}, rng, random_arguments)
