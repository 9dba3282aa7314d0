"""The C Dormand-Prince loops: max_step, non-finite end points, dense output, odd times."""


import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody.codegen.c_engine import CEngine
from multibody.equations import EquationsOfMotion
from multibody.errors import IntegrationError
from multibody.inputs import InputPlan
from multibody.integrators import IntegrationOptions
from multibody.integrators.run import run
from multibody.models import multidof_holonomic


@pytest.fixture(scope="module")
def drift():
    """q' = u, u' = 0: no error at all, so every step is as long as max_step allows."""
    q, u = me.dynamicsymbols("q u")
    eom = EquationsOfMotion((q,), (u,), sm.Matrix([u]), sm.Matrix([[1]]), sm.Matrix([0]))
    return CEngine(eom, {})


@pytest.mark.parametrize("method", ["RK45", "DOP853"])
def test_max_step_is_never_exceeded(drift, method):
    """The last step used to be stretched by up to 1% to land on the end,
    past max_step. Ends swept over a window of max_step so that one of them
    falls in that 1%."""
    max_step = 0.1
    plan = InputPlan((), np.zeros(0))
    options = IntegrationOptions(method, 1e-6, 1e-6, max_step)
    for t_end in np.linspace(1.0, 1.1, 201):
        run(drift, np.array([0.0, t_end]), np.array([0.0, 1.0]), np.zeros(0), plan,
            options)
        stats = drift.last_stats
        assert stats["largest_step"] <= max_step, t_end
        assert stats["steps"] - stats["rejected"] >= np.ceil(t_end / max_step - 1e-12), t_end


def _seed(seed_model, inputs, times):
    system = multidof_holonomic(seed_model)
    system.times = times
    system.specifieds = {(seed_model.F, seed_model.T): inputs}
    system.trace_inputs = False  # the callback itself must run in the loop
    system.backend = "c"
    return system


def _nan_on_call(number):
    """Seed inputs that are NaN at the ``number``-th evaluation only (1-based)."""
    calls = []

    def inputs(x, t):
        calls.append(t)
        if len(calls) == 1:
            return np.zeros(2)   # the check before the run
        value = np.array([5.0 * np.sin(2 * np.pi * t), 10.0 * np.cos(2 * np.pi * t)])
        return value * np.nan if len(calls) == number else value
    return inputs, calls


@pytest.mark.parametrize("which", ["end point", "dense stage"])
def test_dop853_rejects_a_step_whose_end_is_not_finite(seed_model, which):
    """DOP853 evaluates f at the end of an accepted step (and three more
    stages for dense output): a NaN there used to end the run; now the step
    is rejected and retried smaller, as for the other stages.

    Evaluation order: the check of the inputs before the run, then in C
    f(t0), one for the initial step, 11 stages, the end point (15th) and the
    dense stages (16th-18th)."""
    times = np.linspace(0.0, 1.0, 201)  # an output inside the first step
    reference_inputs, calls = _nan_on_call(0)
    reference = _seed(seed_model, reference_inputs, times).integrate(method="DOP853")
    assert calls[13] == calls[14] > 0, "the first step was not accepted: test is moot"
    number = 15 if which == "end point" else 16
    inputs, _ = _nan_on_call(number)
    system = _seed(seed_model, inputs, times)
    states = system.integrate(method="DOP853")
    np.testing.assert_allclose(states, reference, atol=1e-6)


def test_unknown_method_is_reported_even_for_one_time(drift):
    import ctypes

    from multibody.integrators.c_runtime import RunControl, _Run

    one, x0, x_end, out = np.zeros(1), np.zeros(2), np.zeros(2), np.zeros((1, 2))
    address = lambda a: a.ctypes.data
    run = _Run(method=7, n_times=1, times=address(one), x0=address(x0), p=address(one),
               r=address(one), rtol=1e-6, atol=1e-6, max_step=1.0, max_steps=10,
               control=ctypes.pointer(RunControl()), out=address(out), x_end=address(x_end))
    assert drift._lib.mb_integrate(ctypes.byref(run)) == 6


def _seed_system(seed_model, times, backend):
    system = multidof_holonomic(seed_model)  # its own inputs: functions of time
    system.times = times
    system.backend = backend
    return system


@pytest.mark.parametrize("method", ["RK45", "DOP853"])
def test_dense_output_with_many_outputs_per_step(seed_model, method):
    """Loose tolerance, 4001 outputs over 4 s: many outputs fall in each step
    and come from the continuous extension. Its error must be of the size of
    SciPy's own solver at the same tolerance (against a tight reference)."""
    times = np.linspace(0.0, 4.0, 4001)
    reference = _seed_system(seed_model, times, "numpy").integrate(
        method="DOP853", rtol=1e-13, atol=1e-13)
    c_system = _seed_system(seed_model, times, "c")
    ours = c_system.integrate(method=method, rtol=1e-6, atol=1e-6)
    engine = next(iter(c_system._engines.values()))
    accepted = engine.last_stats["steps"] - engine.last_stats["rejected"]
    assert len(times) > 5 * accepted  # several outputs per step
    scipy = _seed_system(seed_model, times, "numpy").integrate(method=method, rtol=1e-6,
                                                                atol=1e-6)
    scipy_error = np.abs(scipy - reference).max()
    assert np.abs(ours - reference).max() <= 5 * scipy_error + 1e-9


@pytest.mark.parametrize("start", [-2.7, 7.25])  # not whole periods of the inputs
@pytest.mark.parametrize("method", ["RK45", "DOP853"])
def test_times_starting_away_from_zero(seed_model, start, method):
    """The inputs depend on time, so starting elsewhere than 0 matters; the
    C loops must agree with a tight SciPy reference from any start, negative too."""
    times = np.linspace(start, start + 2.0, 41)
    reference = _seed_system(seed_model, times, "numpy").integrate(
        method="DOP853", rtol=1e-13, atol=1e-13)
    ours = _seed_system(seed_model, times, "c").integrate(method=method)
    np.testing.assert_allclose(ours, reference, atol=1e-6)
    shifted = _seed_system(seed_model, times - start, "numpy").integrate(method="DOP853")
    assert np.abs(shifted - reference).max() > 1e-3  # the start time did matter


@pytest.mark.parametrize("method", ["RK45", "DOP853"])
def test_an_overflowing_state_is_not_accepted(drift, method):
    """q' = u with q and u near the largest double: q overflows within 0.1 s
    while every derivative stays finite. The scaled error of a step to
    q = inf is 0 (err / inf), so such a step used to be accepted and inf
    returned as a result; now it is rejected, and the run fails."""
    plan = InputPlan((), np.zeros(0))
    with pytest.raises(IntegrationError, match="not finite") as info:
        run(drift, np.array([0.0, 1.0]), np.array([1.7e308, 1e308]), np.zeros(0), plan,
            IntegrationOptions(method))
    assert 0.0 <= info.value.time < 0.1
