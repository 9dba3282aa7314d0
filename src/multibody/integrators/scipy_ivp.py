"""Stepping a right-hand side ``f(t, x)`` with SciPy's adaptive ODE solvers.

The solver classes of :mod:`scipy.integrate` are stepped here directly (as
:func:`~scipy.integrate.solve_ivp` does inside) so that a failure reports the
time the solver reached, not the last output time before it.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..errors import IntegrationError
from .options import SCIPY_METHODS, IntegrationOptions
from .progress import Progress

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
        If the step size collapses, the derivative stops being finite, more
        than ``options.max_steps`` steps are needed, or the integrator
        otherwise fails; it says at what time.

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

    def checked(t, x):
        xdot = rhs(t, x)
        if not np.all(np.isfinite(xdot)):
            bad = np.flatnonzero(~np.isfinite(xdot)).tolist()
            raise IntegrationError(
                f"the state derivative is not finite (entries {bad}) at x = {x.tolist()}", t)
        return xdot

    extra = {}
    name = SCIPY_METHODS[options.method]
    if jacobian is not None and name in ("BDF", "Radau", "LSODA"):
        extra["jac"] = jacobian
    # Imported here: scipy.integrate costs ~0.4 s, and the compiled engine's own
    # loops (the default methods) never need it.
    import scipy.integrate

    solver = getattr(scipy.integrate, name)(checked, times[0], np.array(x0, dtype=float),
                                            times[-1], rtol=options.rtol, atol=options.atol,
                                            max_step=options.max_step, **extra)
    states = np.empty((len(times), len(x0)))
    states[0] = x0
    reached = 1  # outputs filled so far
    limit, steps = options.step_limit, 0
    progress = Progress(times[0], times[-1], options.progress, options.method)
    try:
        while reached < len(times):
            if steps >= limit:
                raise IntegrationError(
                    f"more than {limit} steps were needed (the last step size was "
                    f"{solver.step_size:.3g}); pass max_steps= to allow more, or None",
                    float(solver.t))
            message = solver.step()
            steps += 1
            if solver.status == "failed":
                raise IntegrationError(message or "the solver failed", float(solver.t))
            # Every output time the last step passed is read off its dense output.
            passed = int(np.searchsorted(times, solver.t, side="right"))
            if passed > reached:
                states[reached:passed] = solver.dense_output()(times[reached:passed]).T
                reached = passed
            progress.update(float(solver.t))
    finally:
        progress.close()
    return states
