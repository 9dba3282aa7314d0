"""Driving :func:`scipy.integrate.solve_ivp` with a right-hand side ``f(t, x)``."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import IntegrationError
from .options import IntegrationOptions

__all__ = ["integrate_scipy"]


def integrate_scipy(rhs: Callable[[float, np.ndarray], np.ndarray], times: np.ndarray,
                    x0: np.ndarray, options: IntegrationOptions,
                    jacobian: Callable | None = None) -> np.ndarray:
    """States at ``times`` from ``x0`` at ``times[0]``.

    Parameters
    ----------
    rhs : callable
        ``rhs(t, x) -> dx/dt``.
    times : numpy.ndarray
        Strictly increasing output times; the first is the initial time.
    x0 : numpy.ndarray
        Initial state.
    options : IntegrationOptions
        Method and tolerances.
    jacobian : callable, optional
        ``jacobian(t, x) -> d(dx/dt)/dx`` for the implicit methods.

    Returns
    -------
    numpy.ndarray
        Shape ``(len(times), len(x0))``.

    Raises
    ------
    IntegrationError
        If the step size collapses, the derivative stops being finite, or the
        integrator otherwise fails; it says at what time.

    Examples
    --------
    >>> import numpy as np
    >>> x = integrate_scipy(lambda t, x: -x, np.linspace(0, 1, 3), np.ones(1),
    ...                     IntegrationOptions())
    >>> bool(abs(x[-1, 0] - np.exp(-1)) < 1e-8)
    True
    """
    if len(times) == 1:
        return np.array(x0, dtype=float)[None, :]

    # With t_eval, solution.t ends at the last *output* time; the solver may
    # have got much further before failing, so remember how far it went.
    reached = [float(times[0])]

    def checked(t, x):
        reached[0] = max(reached[0], float(t))
        xdot = rhs(t, x)
        if not np.all(np.isfinite(xdot)):
            bad = np.flatnonzero(~np.isfinite(xdot)).tolist()
            raise IntegrationError(
                f"the state derivative is not finite (entries {bad}) at x = {x.tolist()}", t)
        return xdot

    extra = {}
    if jacobian is not None and options.method in ("BDF", "Radau", "LSODA"):
        extra["jac"] = jacobian
    solution = solve_ivp(checked, (times[0], times[-1]), x0, method=options.method,
                         t_eval=times, rtol=options.rtol, atol=options.atol,
                         max_step=options.max_step, **extra)
    if solution.status != 0:
        stopped = float(solution.t[-1]) if solution.t.size else float(times[0])
        raise IntegrationError(solution.message, max(stopped, reached[0]))
    return solution.y.T.copy()
