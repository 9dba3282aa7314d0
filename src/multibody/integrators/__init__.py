"""Integrating the equations of motion: options and the drivers that step them.

:class:`IntegrationOptions` holds and checks ``method``, ``rtol``, ``atol`` and
``max_step``; :func:`integrate_scipy` steps any right-hand side with
:func:`scipy.integrate.solve_ivp` and reports failures as
:class:`~multibody.errors.IntegrationError`.
"""

from .options import METHODS, IntegrationOptions
from .scipy_ivp import integrate_scipy

__all__ = ["METHODS", "IntegrationOptions", "integrate_scipy"]
