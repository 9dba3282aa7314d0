"""Failed integrations and failing callbacks: the right exception, at the right time."""

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System
from multibody.codegen.c_engine import CEngine
from multibody.equations import EquationsOfMotion
from multibody.errors import IntegrationError
from multibody.inputs import InputPlan
from multibody.integrators import IntegrationOptions
from multibody.integrators.run import run
from multibody.models import multidof_holonomic


@pytest.fixture(scope="module")
def blow_up():
    """q' = u, u' = u**2 from u(0) = 1: u = 1/(1 - t) is infinite at t = 1."""
    q, u = me.dynamicsymbols("q u")
    eom = EquationsOfMotion((q,), (u,), sm.Matrix([u]), sm.Matrix([[1]]), sm.Matrix([u**2]))
    return CEngine(eom, {})


@pytest.mark.parametrize("method", ["RK45", "DOP853", "RK23", "BDF"])
def test_finite_time_blow_up(blow_up, method):
    plan = InputPlan((), np.zeros(0))
    with pytest.raises(IntegrationError) as info:
        run(blow_up, np.linspace(0.0, 2.0, 21), np.array([0.0, 1.0]), np.zeros(0), plan,
            IntegrationOptions(method))
    assert abs(info.value.time - 1.0) < 1e-3


def test_callback_returning_nan(seed_model):
    def inputs(x, t):
        return np.array([np.nan if t > 0.5 else 1.0, 0.0])

    system = multidof_holonomic(seed_model)
    system.times = np.linspace(0.0, 2.0, 41)
    system.specifieds = {(seed_model.F, seed_model.T): inputs}
    for method in ("RK45", "DOP853", "Radau"):
        with pytest.raises(IntegrationError) as info:
            system.integrate(method=method)
        assert abs(info.value.time - 0.5) < 0.05, method
        assert "not finite" in str(info.value) and "returned [nan, 0.0]" in str(info.value)


class Boom(Exception):
    pass


@pytest.mark.parametrize("method", ["RK45", "DOP853", "LSODA"])
def test_callback_exception_propagates(seed_model, method):
    def inputs(x, t):
        if t > 0.3:
            raise Boom(f"at {t}")
        return np.zeros(2)

    system = multidof_holonomic(seed_model)
    system.times = np.linspace(0.0, 1.0, 11)
    system.specifieds = {(seed_model.F, seed_model.T): inputs}
    with pytest.raises(IntegrationError, match=r"for F, T raised Boom\('at 0\.3") as info:
        system.integrate(method=method)
    assert isinstance(info.value.__cause__, Boom)
    assert info.value.time > 0.3
    if method != "LSODA":  # LSODA's trial evaluations may reach further ahead
        assert info.value.time < 0.31


@pytest.mark.parametrize("backend, method", [("c", "RK45"), ("c", "DOP853"), ("c", "BDF"),
                                             ("numpy", "RK45"), ("numpy", "BDF")])
def test_callback_wrong_shape_mid_run(seed_model, backend, method):
    """Checked fine at the start, wrong later: a failure of this integration,
    the same IntegrationError on both engines, with the time and the input."""
    def inputs(x, t):
        return np.zeros(2 if t < 0.2 else 3)

    system = multidof_holonomic(seed_model)
    system.times = np.linspace(0.0, 1.0, 11)
    system.specifieds = {(seed_model.F, seed_model.T): inputs}
    system.trace_inputs = False
    system.backend = backend
    with pytest.raises(IntegrationError, match=r"for F, T returned shape \(3,\); "
                                               r"expected 2 values") as info:
        system.integrate(method=method)
    assert 0.2 <= info.value.time < 0.3


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_callback_going_non_finite_mid_run(seed_model, backend):
    def inputs(x, t):
        return np.array([np.inf if t > 0.5 else 1.0, 0.0])

    system = multidof_holonomic(seed_model)
    system.times = np.linspace(0.0, 1.0, 11)
    system.specifieds = {(seed_model.F, seed_model.T): inputs}
    system.trace_inputs = False
    system.backend = backend
    with pytest.raises(IntegrationError, match=r"F, T returned \[inf, 0.0\]") as info:
        system.integrate()
    assert abs(info.value.time - 0.5) < 0.05


@pytest.mark.parametrize("method", ["RK45", "DOP853"])
def test_too_small_tolerance_fails_cleanly_at_the_start(seed_model, method):
    """rtol = atol = 1e-300 cannot be met by any step: the C loops shrink the
    step until it underflows and say so, at the initial time (no hang, no
    garbage returned)."""
    system = multidof_holonomic(seed_model)
    system.times = np.linspace(0.0, 0.1, 3)
    system.backend = "c"
    with pytest.raises(IntegrationError, match="step size became too small") as info:
        system.integrate(method=method, rtol=1e-300, atol=1e-300)
    assert info.value.time == 0.0


def test_unknown_backend(seed_model):
    with pytest.raises(ValueError, match="backend 'fortran' is not one of"):
        System(seed_model.kane, backend="fortran")


@pytest.mark.parametrize("backend", ["c", "numpy"])
@pytest.mark.parametrize("method", ["auto", "RK45", "Radau", "BDF"])
def test_too_many_steps(seed_model, backend, method):
    system = multidof_holonomic(seed_model)
    system.times = np.linspace(0.0, 5.0, 11)
    system.backend = backend
    with pytest.raises(IntegrationError, match=r"more than 50 steps .*step size was") as info:
        system.integrate(method=method, max_steps=50)
    assert 0.0 < info.value.time < 5.0
