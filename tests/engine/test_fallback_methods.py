"""The NumPy engine takes every method name (through SciPy), with the same accuracy."""

import numpy as np
import pytest

from multibody.integrators import METHODS
from multibody.models.mass_spring_damper import closed_form, mass_spring_damper


@pytest.mark.parametrize("method", list(METHODS))
@pytest.mark.parametrize("backend", ["numpy", "c"])
def test_every_method_on_every_backend(method, backend):
    system = mass_spring_damper(c=0.3, k=5.0, x0=0.5, v0=1.0)
    system.backend = backend
    x = system.integrate(method=method, rtol=1e-10, atol=1e-10)
    exact = closed_form(system.times, 1.0, 0.3, 5.0, 0.5, 1.0)
    assert np.abs(x[:, 0] - exact).max() < 1e-7, method
