"""Integrating the equations of motion: options and the drivers that step them.

:class:`IntegrationOptions` holds and checks ``method``, ``rtol``, ``atol`` and
``max_step``; :func:`integrate_scipy` steps any right-hand side with SciPy's
solver classes (``scipy.integrate.RK45``, ``BDF``, ...; stepped directly, not
through ``solve_ivp``, to report the time a failure happened) and reports
failures as :class:`~multibody.errors.IntegrationError`. The compiled engine's
own RK45 and DOP853 loops are in ``dopri.c``.
"""

from .options import METHODS, IntegrationOptions
from .scipy_ivp import integrate_scipy

__all__ = ["METHODS", "IntegrationOptions", "integrate_scipy"]
