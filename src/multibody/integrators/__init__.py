"""Integrating the equations of motion: options and the drivers that step them.

:class:`IntegrationOptions` holds and checks ``method``, ``rtol``, ``atol`` and
``max_step``; :func:`integrate_scipy` steps any right-hand side with SciPy's
solver classes (``scipy.integrate.RK45``, ``BDF``, ...; stepped directly, not
through ``solve_ivp``, to report the time a failure happened) and reports
failures as :class:`~multibody.errors.IntegrationError`. The compiled engine's
own loops are C: ``loop.c`` (what they share: the run description, the stop
flag and progress), ``dopri.c`` (RK45, DOP853), ``radau.c`` (Radau IIA) and
``driver.c`` (``mb_integrate``); :mod:`.tableaux` prints their coefficients.
What a run did is an :class:`IntegrationStats` (``sys.results.stats``).
"""

from .notices import StiffnessWarning
from .options import DEFAULT_MAX_STEPS, METHODS, IntegrationOptions
from .scipy_ivp import integrate_scipy
from .stats import IntegrationStats

__all__ = ["DEFAULT_MAX_STEPS", "METHODS", "IntegrationOptions", "IntegrationStats",
           "StiffnessWarning", "integrate_scipy"]
