"""Stepping a right-hand side ``f(t, x)`` with SciPy's adaptive ODE solvers.

The solver classes of :mod:`scipy.integrate` are stepped here directly (as
:func:`~scipy.integrate.solve_ivp` does inside) so that a failure reports the
time the solver reached, not the last output time before it.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..errors import IntegrationError
from .options import IntegrationOptions

__all__ = ["integrate_scipy"]



def integrate_scipy(rhs: Callable[[float, np.ndarray], np.ndarray], times: np.ndarray,
                    x0: np.ndarray, options: IntegrationOptions,
                    jacobian: Callable | None = None, events=None) -> np.ndarray:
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
    events : multibody.events.EventRun, optional
        Event functions, located on each step's dense output
        (:class:`~multibody.integrators.events.EventTracker`); a terminal one
        ends the run.

    Returns
    -------
    numpy.ndarray
        Shape ``(len(times), len(x0))``; with a terminal event, only the rows
        of the times up to it.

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

    def checked(t, x):
        xdot = rhs(t, x)
        if not np.all(np.isfinite(xdot)):
            bad = np.flatnonzero(~np.isfinite(xdot)).tolist()
            raise IntegrationError(
                f"the state derivative is not finite (entries {bad}) at x = {x.tolist()}", t)
        return xdot

    extra = {}
    if jacobian is not None and options.method in ("BDF", "Radau", "LSODA"):
        extra["jac"] = jacobian
    # Imported here: scipy.integrate costs ~0.4 s, and the compiled engine's own
    # loops (the default methods) never need it.
    import scipy.integrate

    solver = getattr(scipy.integrate, options.method)(checked, times[0], np.array(x0, dtype=float),
                                      times[-1], rtol=options.rtol, atol=options.atol,
                                      max_step=options.max_step, **extra)
    states = np.empty((len(times), len(x0)))
    states[0] = x0
    reached = 1  # outputs filled so far
    tracker = None
    if events is not None:
        from .events import EventTracker

        tracker = EventTracker(events, float(times[0]), np.array(x0, dtype=float))
    try:
        while reached < len(times):
            message = solver.step()
            if solver.status == "failed":
                raise IntegrationError(message or "the solver failed", float(solver.t))
            reach, stop = solver.t, None
            if tracker is not None:
                stop = tracker.step(float(solver.t_old), float(solver.t), solver.y,
                                    solver.dense_output)
                if stop is not None:
                    reach = stop
            # Every output time the last step passed is read off its dense output.
            passed = int(np.searchsorted(times, reach, side="right"))
            if passed > reached:
                states[reached:passed] = solver.dense_output()(times[reached:passed]).T
                reached = passed
            if stop is not None:  # a terminal event ended the run
                return states[:reached]
    except IntegrationError as error:
        # Nothing computed is lost: the outputs reached go with the error.
        raise error.with_partial(times[:reached].copy(), states[:reached].copy())
    return states
