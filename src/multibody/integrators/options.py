"""The options of ``System.integrate()``, checked before any work starts."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["METHODS", "TIGHT_RTOL", "IntegrationOptions"]

#: Below this rtol, 'auto' takes DOP853: at such tolerances its order 8 needs
#: far fewer evaluations than Dormand-Prince 5(4) (seed at 1e-9: 0.83 ms against
#: 1.28 ms, as accurate; 32-link pendulum: 48 ms against 93 ms, 6x more accurate).
TIGHT_RTOL = 1e-7

#: Methods ``integrate()`` accepts, with what each is for.
METHODS = {
    "auto": "DOP853 when rtol < 1e-7 (the default 1e-9 is), else RK45",
    "RK45": "Dormand-Prince 5(4), explicit, adaptive: for moderate tolerances",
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
    method : str, default 'auto'
        One of :data:`METHODS`. 'auto' is resolved here, so ``method`` always
        names the method that runs: 'DOP853' for ``rtol < 1e-7``, else 'RK45'.
    rtol : float, default 1e-9
        Relative tolerance of the local error estimate.
    atol : float, default 1e-9
        Absolute tolerance of the local error estimate.
    max_step : float, default inf
        Largest step the integrator may take.

    The defaults keep the seed system's trajectory within 1.1e-8 of a tightly
    integrated reference over 20 s (``benchmarks/accuracy.py``); PyDy's
    defaults (``odeint`` with rtol = atol = 1.49e-8) are 3.0e-7 away.

    Examples
    --------
    >>> IntegrationOptions().method, IntegrationOptions(rtol=1e-6).method
    ('DOP853', 'RK45')
    >>> IntegrationOptions(method="euler")
    Traceback (most recent call last):
    ...
    multibody.errors.InputError: method 'euler' is not one of auto, RK45, DOP853, RK23, LSODA, BDF, Radau
    """

    method: str = "auto"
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
        if self.method == "auto":
            object.__setattr__(self, "method", "DOP853" if self.rtol < TIGHT_RTOL else "RK45")
        if not (_is_real(self.max_step) and self.max_step > 0):
            raise InputError(f"max_step must be a positive number, not {self.max_step!r}")
