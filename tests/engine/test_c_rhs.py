"""The generated C agrees with the NumPy engine's right-hand side."""

import numpy as np
import pytest

from multibody.codegen.c_engine import CEngine
from multibody.codegen.numpy_engine import NumpyEngine
from multibody.integrators.run import run
from multibody.models import multidof_holonomic, n_link_pendulum_on_cart


def test_seed_rhs(seed_model, assert_c_matches_numpy):
    assert_c_matches_numpy(multidof_holonomic(seed_model), {}, np.random.default_rng(0))


def test_seed_rhs_with_input_expressions(seed_model, seed_expressions, assert_c_matches_numpy):
    system = multidof_holonomic(seed_model)
    index = {s: i for i, s in enumerate(system.specifieds_symbols)}
    expressions = {index[s]: e for s, e in seed_expressions.items()}
    assert_c_matches_numpy(system, expressions, np.random.default_rng(1))


def test_n_link_rhs_with_joint_torques(assert_c_matches_numpy):
    assert_c_matches_numpy(n_link_pendulum_on_cart(3, joint_torques=True), {},
                           np.random.default_rng(2))


def test_system_rhs_uses_c(seed_model):
    system = multidof_holonomic(seed_model)
    x = np.linspace(0.1, 0.6, 6)
    assert np.allclose(system.rhs(x, 0.3),
                       multidof_holonomic(seed_model).rhs(x, 0.3), rtol=1e-12)
    assert type(system._prepare()[4]).__name__ == "CEngine"


def test_indefinite_mass_matrix_falls_back_to_lu():
    # A symmetric M that is not positive definite: Cholesky fails, LU solves.
    import sympy as sm
    import sympy.physics.mechanics as me

    from multibody.equations import EquationsOfMotion

    q1, q2, u1, u2 = me.dynamicsymbols("q1 q2 u1 u2")
    a = sm.symbols("a")
    eom = EquationsOfMotion((q1, q2), (u1, u2), sm.Matrix([u1, u2]),
                            sm.Matrix([[a, 1], [1, -1]]), sm.Matrix([q1, q2]))
    c, numpy = CEngine(eom, {}), NumpyEngine(eom, {})
    x = np.array([1.0, 2.0, 0.0, 0.0])
    np.testing.assert_allclose(c.rhs(0, x, np.array([0.5]), np.zeros(0)),
                               numpy.rhs(0, x, np.array([0.5]), np.zeros(0)), rtol=1e-13)
    singular = c.rhs(0, x, np.array([-1.0]), np.zeros(0))  # det M = 0
    assert np.all(np.isnan(singular[2:])) and np.all(singular[:2] == 0.0)


def test_wrong_sizes_are_refused_before_c_reads_them():
    """C reads as many values as the model has: a short vector (or a length-1
    one NumPy would broadcast) must be refused, not read past its end."""
    from multibody.inputs import InputPlan
    from multibody.integrators import IntegrationOptions
    from multibody.models import mass_spring_damper

    eom = mass_spring_damper().equations
    engine = CEngine(eom, {})
    x, p, r = np.array([1.0, 0.0]), np.array([0.0, 4.0, 1.0]), np.zeros(1)
    for bad in ((x[:1], p, r), (x, p[:1], r), (x, np.ones(5), r), (x, p, np.zeros(2)),
                (x, p, np.zeros(0))):
        with pytest.raises(ValueError, match="must have shape"):
            engine.rhs(0.0, *bad)
        with pytest.raises(ValueError, match="must have shape"):
            engine.jacobian(0.0, *bad)
    times = np.linspace(0.0, 1.0, 3)
    options = IntegrationOptions()
    with pytest.raises(ValueError, match="x must have shape"):
        run(engine, times, x[:1], p, InputPlan(("F",), np.zeros(1)), options)
    with pytest.raises(ValueError, match="p must have shape"):
        run(engine, times, x, p[:2], InputPlan(("F",), np.zeros(1)), options)
    with pytest.raises(ValueError, match="r must have shape"):
        run(engine, times, x, p, InputPlan((), np.zeros(0)), options)
    np.testing.assert_allclose(engine.rhs(0.0, x, p, r), [0.0, -4.0])


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_mod_is_pythons_for_negative_arguments(backend):
    """SymPy's Mod(t, b) has the sign of b (Python's %); C's fmod that of t."""
    import sympy as sm
    import sympy.physics.mechanics as me

    from multibody import System

    t = me.dynamicsymbols._t
    x, v, F, G = me.dynamicsymbols("x v F G")
    N = me.ReferenceFrame("N")
    P = me.Point("O").locatenew("P", x * N.x)
    P.set_vel(N, v * N.x)
    kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
    kane.kanes_equations([me.Particle("p", P, 1)], [(P, (F + 10 * G) * N.x)])
    sys = System(kane, specifieds={F: sm.Mod(t, 2), G: sm.Mod(t - 0.5, -3)}, backend=backend,
                 times=[0.0, 1.0])
    for time in (-5.25, -1.0, -0.5, 0.0, 0.75, 3.5):
        expected = time % 2.0 + 10 * ((time - 0.5) % -3.0)
        assert sys.rhs(np.zeros(2), time)[1] == pytest.approx(expected, abs=1e-12)
