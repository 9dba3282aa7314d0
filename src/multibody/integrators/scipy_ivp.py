"""Stepping a right-hand side ``f(t, x)`` with SciPy's adaptive ODE solvers.

The solver classes of :mod:`scipy.integrate` are stepped here directly (as
:func:`~scipy.integrate.solve_ivp` does inside) so that a failure reports the
time the solver reached, not the last output time before it, and so that
the explicit ones get the same stiffness test as the compiled loops (their
stages are public): with 'auto' the run goes on with SciPy's Radau where it
fires, else one :class:`StiffnessWarning` says so.
"""

from __future__ import annotations

import collections
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import IntegrationError
from .failures import describe_failure
from .notices import stiff_hint, warn_stiff
from .options import SCIPY_METHODS, IntegrationOptions
from .progress import Progress
from .stats import IntegrationStats

if TYPE_CHECKING:
    from .events import EventFunctions

__all__ = ["integrate_scipy"]

#: Index of the last stage (the one at c = 1) and the edge of the stability
#: region on the negative real axis, per explicit SciPy solver.
_STIFFNESS = {"RK45": (5, 3.25), "DOP853": (11, 6.1)}
#: The same edge for Bogacki-Shampine 3(2), which has no second stage at c = 1 for
#: the test: its failures are judged by an estimate of the spectral radius.
_RK23_EDGE = 2.5


def _spectral_radius(f: Callable, t: float, y: np.ndarray) -> float:
    """The largest ``|eigenvalue|`` of ``df/dy`` at ``(t, y)``, from forward differences.

    ``len(y) + 1`` evaluations of ``f``, made only when a run has failed: rough
    (a difference Jacobian), but enough to tell whether ``h rho`` is near a
    stability edge.
    """
    y = np.array(y, dtype=float)
    f0 = f(t, y)
    jacobian = np.empty((len(y), len(y)))
    for j in range(len(y)):
        step = np.sqrt(np.finfo(float).eps) * max(1.0, abs(y[j]))
        shifted = y.copy()
        shifted[j] += step
        jacobian[:, j] = (f(t, shifted) - f0) / step
    if not np.all(np.isfinite(jacobian)):
        return 0.0
    return float(np.abs(np.linalg.eigvals(jacobian)).max(initial=0.0))


class _StiffnessTest:
    """Hairer's stiffness test (see ``dopri.c``) on a SciPy explicit RK solver."""

    def __init__(self, name: str):
        self.stage, self.edge = _STIFFNESS[name]
        self.stiff = self.nonstiff = 0
        self.fired: tuple[float, float] | None = None

    def after_step(self, solver: Any) -> bool:
        """Whether the test has fired (now or before); call after each step."""
        if self.fired is not None:
            return True
        h = solver.t - solver.t_old
        K, s = solver.K, self.stage
        argument = solver.y_old + h * (solver.A[s, :s] @ K[:s])
        den = np.sum((solver.y - argument) ** 2)
        if den > 0.0:
            h_rho = abs(h) * np.sqrt(np.sum((K[-1] - K[s]) ** 2) / den)
            if h_rho > self.edge:
                self.nonstiff = 0
                self.stiff += 1
                if self.stiff == 15:
                    self.fired = (float(solver.t), float(h_rho))
                    return True
            else:
                self.nonstiff += 1
                if self.nonstiff == 6:
                    self.stiff = 0
        return False



def integrate_scipy(rhs: Callable[[float, np.ndarray], np.ndarray], times: np.ndarray,
                    x0: np.ndarray, options: IntegrationOptions,
                    jacobian: Callable | None = None,
                    events: EventFunctions | None = None,
                    names: tuple = (), stats: list | None = None) -> np.ndarray:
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
    names : tuple of str, optional
        The states' names, for the failure messages (default ``x[0]``, ...).
    stats : list, optional
        The run's :class:`~multibody.integrators.stats.IntegrationStats` is
        appended to it (also when the run fails): the solvers' own ``nfev``,
        ``njev`` and ``nlu``, their accepted steps, and where 'auto' switched.

    With ``options.auto``, RK45 and DOP853 go on with SciPy's Radau where
    the stiffness test fires; chosen explicitly, they warn once
    (:class:`~multibody.integrators.StiffnessWarning`).

    Returns
    -------
    numpy.ndarray
        Shape ``(len(times), len(x0))``; with a terminal event, only the rows
        of the times up to it.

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
        if stats is not None:
            stats.append(IntegrationStats((options.method,), "SciPy", 0, None, 0))
        return np.array(x0, dtype=float)[None, :]

    names = tuple(names) if len(names) == len(x0) else \
        tuple(f"x[{i}]" for i in range(len(x0)))

    def checked(t: float, x: np.ndarray) -> np.ndarray:
        xdot = rhs(t, x)
        if not np.all(np.isfinite(xdot)):
            bad = np.flatnonzero(~np.isfinite(xdot)).tolist()
            raise IntegrationError(describe_failure(
                f"the state derivative is not finite (entries {bad}) at x = {x.tolist()}",
                "nonfinite", x, x0, names), t)
        return xdot

    name = SCIPY_METHODS[options.method]
    # Imported here: scipy.integrate costs ~0.4 s, and the compiled engine's own
    # loops (the default methods) never need it.
    import scipy.integrate

    def start(solver_name: str, t0: float, y0: np.ndarray, first_step: float | None = None
              ) -> Any:
        jac: dict[str, Any] = {"jac": jacobian} if jacobian is not None and solver_name in (
            "BDF", "Radau", "LSODA") else {}
        if first_step is not None:
            jac["first_step"] = first_step
        return getattr(scipy.integrate, solver_name)(
            checked, t0, np.array(y0, dtype=float), times[-1], rtol=options.rtol,
            atol=options.atol, max_step=options.max_step, **jac)

    solver = start(name, times[0], x0)
    done = []   # the solvers finished with (the explicit one 'auto' switched from)
    switched_at = None
    began = time.perf_counter()
    test = _StiffnessTest(name) if name in _STIFFNESS else None
    states = np.empty((len(times), len(x0)))
    states[0] = x0
    reached = 1  # outputs filled so far
    limit, steps = options.step_limit, 0
    fired = None  # (t, h rho) where the stiffness test fired
    # The last step sizes (RK23's step-limit hint)
    recent: collections.deque[float] = collections.deque(maxlen=32)
    progress = Progress(times[0], times[-1], options.progress, options.method)
    tracker = None
    if events is not None:
        from .events import EventTracker

        tracker = EventTracker(events, float(times[0]), np.array(x0, dtype=float))
    try:
        while reached < len(times):
            if steps >= limit:
                hint = stiff_hint(options.method, *fired) if fired is not None else ""
                if fired is None and name == "RK23":
                    # The largest of the last steps: held by stability, they bounce
                    # below its edge (h rho from 1.4 to 4.2 in ten steps of the
                    # stiff link), so the last one alone says little.
                    h = max(recent, default=abs(solver.step_size or 0.0))
                    # rhs, not checked: a non-finite derivative off the state must not replace
                    # this error with its own (_spectral_radius gives 0.0 then)
                    h_rho = h * _spectral_radius(rhs, float(solver.t), solver.y)
                    if h_rho > 0.5 * _RK23_EDGE:   # steps held near the stability edge
                        hint = stiff_hint(options.method, float(solver.t), h_rho, since=False)
                raise IntegrationError(
                    f"more than {limit} steps were needed (the last step size was "
                    f"{solver.step_size:.3g}); pass max_steps= to allow more, or None"
                    + hint, float(solver.t))
            try:
                message = solver.step()
            except ValueError as error:
                if "infs or NaNs" not in str(error):
                    raise
                # SciPy's Radau factorising a matrix that overflowed
                raise IntegrationError(describe_failure(
                    f"SciPy's {name} met infinite or NaN values ({error})", "nonfinite",
                    solver.y, x0, names), float(solver.t)) from error
            steps += 1
            if name == "RK23":
                recent.append(abs(solver.step_size or 0.0))
            if solver.status == "failed":
                # "Required step size is less than spacing between numbers."
                raise IntegrationError(describe_failure(
                    message or "the solver failed", "underflow", solver.y, x0, names),
                    float(solver.t))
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
            progress.update(float(solver.t))
            if test is not None and test.after_step(solver):
                fired, test = test.fired, None
                if options.auto and reached < len(times):
                    done.append(solver)
                    switched_at = float(solver.t)
                    solver = start("Radau", solver.t, solver.y, first_step=solver.step_size)
            if stop is not None:  # a terminal event ended the run
                return states[:reached]
    except IntegrationError as error:
        # Nothing computed is lost: the outputs reached go with the error.
        error.with_partial(times[:reached].copy(), states[:reached].copy())
        raise
    finally:
        progress.close()
        if stats is not None:
            solvers = [*done, solver]
            stats.append(IntegrationStats(
                methods=(options.method, "Radau") if done else (options.method,),
                engine="SciPy", steps=steps, rejected=None,
                evaluations=sum(int(s.nfev) for s in solvers),
                jacobians=sum(int(getattr(s, "njev", 0)) for s in solvers),
                factorizations=sum(int(getattr(s, "nlu", 0)) for s in solvers),
                wall_time=time.perf_counter() - began, switched_at=switched_at,
                stiff_at=fired[0] if fired is not None else None))
    if fired is not None and not options.auto:
        warn_stiff(f"SciPy's {name}", fired[0], fired[1], steps)
    return states
