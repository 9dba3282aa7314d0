"""The options of ``System.integrate()``, checked before any work starts."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["METHODS", "IntegrationOptions"]

#: Methods ``integrate()`` accepts, with what each is for.
METHODS = {
    "RK45": "Dormand-Prince 5(4), explicit, adaptive: the default for non-stiff systems",
    "DOP853": "Dormand-Prince 8(5,3), explicit, adaptive: for tight tolerances",
    "RK23": "Bogacki-Shampine 3(2), explicit, adaptive: for loose tolerances",
    "LSODA": "Adams/BDF with automatic stiffness detection (scipy)",
    "BDF": "backward differentiation formulas, implicit: for stiff systems (scipy)",
    "Radau": "implicit Runge-Kutta Radau IIA of order 5: for stiff systems (scipy)",
}


def _is_real(value) -> bool:
    """A real number (``numpy.float32`` too), but not a bool: ``rtol=True`` is a mistake."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


@dataclass(frozen=True)
class IntegrationOptions:
    """How to integrate: the method and its error control.

    Parameters
    ----------
    method : str, default 'RK45'
        One of :data:`METHODS`.
    rtol : float, default 1e-9
        Relative tolerance of the local error estimate.
    atol : float, default 1e-9
        Absolute tolerance of the local error estimate.
    max_step : float, default inf
        Largest step the integrator may take.

    The defaults keep the seed system's trajectory within 3e-7 of a tightly
    integrated reference over 20 s, as accurate as PyDy's defaults
    (``odeint`` with rtol = atol = 1.49e-8) or better.

    Examples
    --------
    >>> IntegrationOptions(method="DOP853", rtol=1e-12).atol
    1e-09
    >>> IntegrationOptions(method="euler")
    Traceback (most recent call last):
    ...
    multibody.errors.InputError: method 'euler' is not one of RK45, DOP853, RK23, LSODA, BDF, Radau
    """

    method: str = "RK45"
    rtol: float = 1e-9
    atol: float = 1e-9
    max_step: float = math.inf

    def __post_init__(self):
        if self.method not in METHODS:
            raise InputError(
                f"method {self.method!r} is not one of {', '.join(METHODS)}")
        for name in ("rtol", "atol"):
            value = getattr(self, name)
            if not (_is_real(value) and math.isfinite(value) and value > 0):
                raise InputError(f"{name} must be a positive finite number, not {value!r}")
        if not (_is_real(self.max_step) and self.max_step > 0):
            raise InputError(f"max_step must be a positive number, not {self.max_step!r}")
