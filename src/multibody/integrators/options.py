"""The options of ``System.integrate()``, checked before any work starts."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["METHODS", "SCIPY_METHODS", "TIGHT_RTOL", "DEFAULT_MAX_STEPS", "IntegrationOptions"]

#: Below this rtol, 'auto' takes DOP853: at such tolerances its order 8 needs
#: far fewer evaluations than Dormand-Prince 5(4) (seed at 1e-9: 0.83 ms against
#: 1.28 ms, as accurate; 32-link pendulum: 48 ms against 93 ms, 6x more accurate).
TIGHT_RTOL = 1e-7

#: Attempted steps a run may take by default: a run that cannot finish (the
#: seed with negative damping, c = -50, ground through 50 million in 70 s)
#: fails in about a second instead (1.0 to 1.7 s measured, shared machine);
#: the seed itself takes 335. Long runs pass a larger max_steps, or None.
DEFAULT_MAX_STEPS = 200_000

#: Methods ``integrate()`` accepts, with what each is for.
METHODS = {
    "auto": "DOP853 when rtol < 1e-7 (the default 1e-9 is), else RK45; switches to Radau "
            "when the stiffness test fires",
    "RK45": "Dormand-Prince 5(4), explicit, adaptive: for moderate tolerances",
    "DOP853": "Dormand-Prince 8(5,3), explicit, adaptive, dense output checked: for tight "
              "tolerances",
    "Radau": "Radau IIA of order 5, implicit (analytic Jacobian, LU): for stiff systems",
    "RK23": "Bogacki-Shampine 3(2), explicit, adaptive: for loose tolerances (SciPy)",
    "LSODA": "Adams/BDF with automatic stiffness detection (SciPy)",
    "BDF": "backward differentiation formulas, implicit: for stiff systems (SciPy)",
    "scipy-Radau": "SciPy's Radau IIA (stepped from Python)",
}

#: The SciPy solver class behind each method name, where SciPy steps it
#: (always on the NumPy engine; RK23, LSODA, BDF and scipy-Radau on any).
SCIPY_METHODS = {"RK45": "RK45", "DOP853": "DOP853", "Radau": "Radau", "RK23": "RK23",
                 "LSODA": "LSODA", "BDF": "BDF", "scipy-Radau": "Radau"}


def _is_real(value: object) -> bool:
    """A real number (``numpy.float32`` too), but not a bool: ``rtol=True`` is a mistake."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


@dataclass(frozen=True)
class IntegrationOptions:
    """How to integrate: the method, its error control, and the run's limits.

    Parameters
    ----------
    method : str, default 'auto'
        One of :data:`METHODS`. 'auto' is resolved here: ``method`` names the
        method that starts ('DOP853' for ``rtol < 1e-7``, else 'RK45') and
        ``auto`` is True, which lets the compiled engine switch to 'Radau'
        when the problem turns out stiff.
    rtol : float, default 1e-9
        Relative tolerance of the local error estimate.
    atol : float, default 1e-9
        Absolute tolerance of the local error estimate.
    max_step : float, default inf
        Largest step the integrator may take.
    max_steps : int or None, default :data:`DEFAULT_MAX_STEPS` (200 000)
        Attempted steps allowed before the run fails with
        :class:`~multibody.errors.IntegrationError`; None for no limit.
    progress : bool, default True
        Show a progress bar (tqdm) for runs that take more than about a
        second; False for none.

    The defaults keep every model with an exact answer in
    ``benchmarks/problems.py`` at least as close to it as PyDy's defaults
    (``odeint`` with rtol = atol = 1.49e-8) at every output time
    (``benchmarks/work_precision.py``).

    Examples
    --------
    >>> IntegrationOptions().method, IntegrationOptions().auto, IntegrationOptions(rtol=1e-6).method
    ('DOP853', True, 'RK45')
    >>> IntegrationOptions(method="euler")  # doctest: +NORMALIZE_WHITESPACE
    Traceback (most recent call last):
    ...
    multibody.errors.InputError: method 'euler' is not one of auto, RK45, DOP853, Radau, RK23,
    LSODA, BDF, scipy-Radau
    """

    method: str = "auto"
    rtol: float = 1e-9
    atol: float = 1e-9
    max_step: float = math.inf
    max_steps: int | None = DEFAULT_MAX_STEPS
    progress: bool = True
    auto: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.method, str) or self.method not in METHODS:
            raise InputError(
                f"method {self.method!r} is not one of {', '.join(METHODS)}")
        for name in ("rtol", "atol"):
            value = getattr(self, name)
            if not (_is_real(value) and math.isfinite(value) and value > 0):
                raise InputError(f"{name} must be a positive finite number, not {value!r}")
        if self.method == "auto":
            object.__setattr__(self, "method", "DOP853" if self.rtol < TIGHT_RTOL else "RK45")
            object.__setattr__(self, "auto", True)
        if not (_is_real(self.max_step) and self.max_step > 0):
            raise InputError(f"max_step must be a positive number, not {self.max_step!r}")
        steps = self.max_steps
        if steps is not None and not (isinstance(steps, numbers.Integral)
                                      and not isinstance(steps, (bool, np.bool_)) and steps > 0):
            raise InputError(f"max_steps must be a positive whole number or None, not {steps!r}")
        if not isinstance(self.progress, (bool, np.bool_)):
            raise InputError(f"progress must be True or False, not {self.progress!r}")

    @property
    def step_limit(self) -> int:
        """``max_steps`` as a number (None: effectively none)."""
        return 2**62 if self.max_steps is None else int(self.max_steps)
