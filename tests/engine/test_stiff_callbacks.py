"""Stiff methods with state-dependent callbacks: the Jacobian must see the feedback."""

import numpy as np
import pytest

from multibody.models import multidof_holonomic


def _feedback_run(seed_model, backend, method):
    """The seed with a stiff feedback force F = -1e3 q1 - 1e4 u1 given as a callback."""
    calls = []

    def inputs(x, t):
        calls.append(t)
        return np.array([-1e3 * x[0] - 1e4 * x[3], 0.0])

    system = multidof_holonomic(seed_model)
    system.times = np.linspace(0.0, 2.0, 21)
    system.specifieds = {(seed_model.F, seed_model.T): inputs}
    system.trace_inputs = False  # keep it a callback (not traced into an expression)
    system.backend = backend
    return system.integrate(method=method, rtol=1e-8, atol=1e-8), len(calls)


@pytest.mark.parametrize("method", ["BDF", "Radau", "LSODA"])
def test_feedback_callback_with_stiff_method(seed_model, method):
    """The compiled Jacobian holds the inputs fixed: with F = -k x it missed
    the stiff feedback, Newton stalled and BDF needed ~100 times the
    evaluations (48 000 against 460). Same answer and work as the NumPy
    engine, whose Jacobian is by finite differences."""
    reference, _ = _feedback_run(seed_model, "numpy", "Radau")
    states, calls = _feedback_run(seed_model, "c", method)
    _, numpy_calls = _feedback_run(seed_model, "numpy", method)
    np.testing.assert_allclose(states, reference, atol=1e-5)
    assert calls <= 2 * numpy_calls
