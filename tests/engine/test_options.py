"""IntegrationOptions: which numbers are accepted."""

import numpy as np
import pytest

from multibody.errors import InputError
from multibody.integrators import IntegrationOptions


@pytest.mark.parametrize("value", [1e-6, 1, np.float32(1e-6), np.float64(1e-6), np.int64(1)])
def test_real_numbers_are_accepted(value):
    options = IntegrationOptions("RK45", rtol=value, atol=value, max_step=value)
    assert options.rtol == value


@pytest.mark.parametrize("value", [True, False, np.bool_(True), "1e-6", None, 0.0, -1.0,
                                   float("nan"), 1j])
def test_bools_and_others_are_refused(value):
    for name in ("rtol", "atol", "max_step"):
        with pytest.raises(InputError, match=name):
            IntegrationOptions("RK45", **{name: value})
