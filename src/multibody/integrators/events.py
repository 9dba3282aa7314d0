"""Locating event functions' zero crossings on a SciPy solver's steps.

The same rules as the compiled loop (``dopri.c``), so every method reports
the same events: after each accepted step ``t -> t_new`` the event functions
are evaluated at its end; an event whose function changed sign since the last
nonzero value it had (in the direction asked for: +1 increasing, -1
decreasing, 0 both) has its zero located on the step's dense output by
Brent's method (:func:`scipy.optimize.brentq`, to a few ulps of ``t``). A
zero at the initial time is not reported, and a function that touches zero
exactly is reported once. The signs are read at the step's ends and at
:data:`SAMPLES` points inside it (on the dense output), so a function that
crosses zero and comes back within one step is seen (between samples it
would not be, nor a tangential touch).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

__all__ = ["EventTracker", "EventFunctions", "SAMPLES"]

#: Interior points of each step where the events are sampled (as MB_EVENT_SAMPLES
#: in the compiled loop, integrators/loop.c).
SAMPLES = 3


class EventFunctions(Protocol):
    """What :class:`EventTracker` needs of a run's events (:class:`multibody.events.EventRun`)."""

    direction: np.ndarray
    terminal: np.ndarray

    def values(self, t: float, x: np.ndarray) -> np.ndarray:
        """Every event function at ``(t, x)``."""

    def record(self, which: int, t: float, x: np.ndarray) -> None:
        """Keep one event found."""


class EventTracker:
    """Follows the event functions of ``run`` along a run from ``(t0, x0)``.

    Parameters
    ----------
    run : EventFunctions
        With ``values(t, x) -> g``, ``direction`` and ``terminal`` (one entry
        per event) and ``record(which, t, x)``
        (:class:`multibody.events.EventRun`).
    t0 : float
    x0 : numpy.ndarray
    """

    def __init__(self, run: EventFunctions, t0: float, x0: np.ndarray) -> None:
        self.run = run
        self.g_old = np.array(run.values(t0, x0), dtype=float)
        self.sign = np.sign(np.nan_to_num(self.g_old, nan=0.0)).astype(int)

    def step(self, t: float, t_new: float, x_new: np.ndarray,
             dense: Callable[[], Callable[[float], np.ndarray]]) -> float | None:
        """Report the events in ``(t, t_new]``; the time of a terminal one, else None.

        ``dense()`` returns the step's interpolant ``s -> x(s)`` (where the
        events are sampled inside the step).
        """
        from scipy.optimize import brentq

        run = self.run
        g_new = np.array(run.values(t_new, x_new), dtype=float)
        roots: dict[int, float] = {}
        interpolant = dense()
        inside = [t + (t_new - t) * (k + 1) / (SAMPLES + 1) for k in range(SAMPLES)]
        samples = [(s, np.array(run.values(s, interpolant(s)), dtype=float)) for s in inside]
        samples.append((t_new, g_new))
        for i, sign in enumerate(self.sign):
            # The first sign change in the direction asked for, between samples.
            t_lo, g_lo, bracket = t, self.g_old[i], None
            for t_k, g in samples:
                gk = g[i]
                if sign == 0 or np.isnan(gk):
                    break
                if not gk * sign > 0:
                    crossing = 1 if sign < 0 else -1
                    if run.direction[i] in (0, crossing):
                        bracket = (t_lo, g_lo, t_k, gk)
                        break
                    sign = int(np.sign(gk))
                t_lo, g_lo = t_k, gk
            if bracket is None:
                continue
            a, _, b, gb = bracket
            if gb == 0.0:
                roots[i] = b
                continue
            tol = 4 * np.finfo(float).eps * (abs(t) + abs(t_new - t))

            def g_i(s: float, i: int = i) -> float:
                return run.values(s, interpolant(s))[i]
            roots[i] = brentq(g_i, a, b, xtol=tol, rtol=4 * np.finfo(float).eps)
        stop = min((roots[i] for i in roots if run.terminal[i]), default=None)
        for i in sorted(roots, key=lambda i: (roots[i], i)):
            if stop is not None and roots[i] > stop:
                break
            time = roots[i]
            if time == t_new:
                x = np.array(x_new, dtype=float)
            else:
                x = np.asarray(interpolant(time), dtype=float)
            run.record(i, time, x)
        if stop is not None:
            return stop
        self.g_old = g_new
        nonzero = ~np.isnan(g_new)
        self.sign[nonzero] = np.sign(g_new[nonzero]).astype(int)
        return None
