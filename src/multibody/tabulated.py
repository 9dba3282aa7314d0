"""A specified input given as a table over time: held, linear or quadratic between its times.

:class:`Tabulated` is a function ``f(x, t)`` of time alone (it ignores the
states), so ``System.specifieds`` takes it like any other function and
``integrate()`` calls it. Two places know it for what it is: a live page
(:mod:`multibody.viz.live`) plays it in the browser with the same
interpolation (``spec()`` is what the page reads), and an optimal control
problem (:mod:`multibody.optimize`) evaluates it at its collocation points.
The found controls of a solved problem are one
(:meth:`multibody.optimize.OptimalControlResult.control_function`).

``kind`` says what happens between the times ``t_0 < t_1 < ... < t_n``:

``'hold'``
    one value per interval, held over it (the interval ``(t_k, t_k+1]``,
    and ``t_0`` with the first): ``values`` has ``n`` rows, one fewer than
    ``times``.
``'linear'``
    straight lines between the values at the times.
``'quadratic'``
    the parabola through each interval's three values: at its ends
    (``values``) and in its middle (``midpoints``, one row per interval).

Before ``t_0`` and after ``t_n`` the first and last values are held (the
ends' values: the first and last intervals' for ``'hold'``).

Examples
--------
>>> table = Tabulated([0.0, 1.0, 2.0], [0.0, 2.0, 0.0])
>>> float(table(None, 0.5)), float(table(None, 1.5)), float(table(None, 5.0))
(1.0, 1.0, 0.0)
>>> held = Tabulated([0.0, 1.0, 2.0], [3.0, 4.0], kind='hold')
>>> float(held(None, 1.0)), float(held(None, 1.25))
(3.0, 4.0)
"""

from __future__ import annotations

import bisect
from typing import Any

import numpy as np

__all__ = ["Tabulated", "KINDS"]

#: The interpolations between the times.
KINDS = ("hold", "linear", "quadratic")


class Tabulated:
    """A specified input (or several) tabulated over time; call it as ``f(x, t)``.

    Parameters
    ----------
    times : array_like
        ``(n + 1,)`` increasing, finite times, at least two.
    values : array_like
        ``(n + 1,)`` or ``(n + 1, k)`` values at the times (``'linear'``,
        ``'quadratic'``), or ``(n,)`` or ``(n, k)``, one per interval
        (``'hold'``). ``k`` columns give ``k`` inputs (for a tuple of
        symbols in ``System.specifieds``).
    kind : {'linear', 'hold', 'quadratic'}, default 'linear'
        The interpolation (see :mod:`multibody.tabulated`).
    midpoints : array_like, optional
        For ``'quadratic'`` (and only for it): the values in the middle of
        each interval, ``(n,)`` or ``(n, k)``.

    Raises
    ------
    ValueError
        For times that are not increasing and finite, values or midpoints
        of the wrong shape or not finite, or an unknown ``kind``.

    Examples
    --------
    ``x'' = F`` with ``F`` a parabola through 0, 1 and 0 over two seconds:

    >>> F = Tabulated([0.0, 2.0], [0.0, 0.0], kind='quadratic', midpoints=[1.0])
    >>> float(F(None, 1.0)), float(F(None, 0.5))
    (1.0, 0.75)
    """

    def __init__(self, times: Any, values: Any, kind: str = "linear",
                 midpoints: Any = None) -> None:
        if kind not in KINDS:
            raise ValueError(f"Tabulated: kind {kind!r} is not one of {', '.join(KINDS)}")
        self.kind = kind
        times = np.array(times, dtype=float)
        if times.ndim != 1 or times.size < 2:
            raise ValueError(f"Tabulated: times must be a 1-D array of at least two times, "
                             f"not of shape {times.shape}")
        if not np.isfinite(times).all() or not (np.diff(times) > 0).all():
            raise ValueError("Tabulated: times must be finite and strictly increasing")
        self.times = times
        n = times.size if kind != "hold" else times.size - 1
        self.values = self._table(values, n, "values",
                                  "one per interval (one fewer than times)" if kind == "hold"
                                  else "one per time")
        self.width = self.values.shape[1]
        if kind == "quadratic":
            if midpoints is None:
                raise ValueError("Tabulated: kind 'quadratic' needs midpoints, the values in "
                                 "the middle of each interval")
            self.midpoints: np.ndarray | None = self._table(midpoints, times.size - 1,
                                                            "midpoints", "one per interval")
            if self.midpoints.shape[1] != self.width:
                raise ValueError(f"Tabulated: midpoints have {self.midpoints.shape[1]} "
                                 f"columns, values {self.width}")
        elif midpoints is not None:
            raise ValueError(f"Tabulated: midpoints are for kind 'quadratic', not {kind!r}")
        else:
            self.midpoints = None
        for array in (self.times, self.values, self.midpoints):
            if array is not None:
                array.flags.writeable = False
        # Plain floats for the calls: an integrator makes many, one time each.
        self._times = self.times.tolist()
        self._values = self.values.tolist()
        self._midpoints = None if self.midpoints is None else self.midpoints.tolist()

    @staticmethod
    def _table(values: Any, rows: int, what: str, expected: str) -> np.ndarray:
        try:
            array = np.array(values, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"Tabulated: {what} must be numbers, not {values!r}") from None
        if array.ndim == 1:
            array = array[:, None]
        if array.ndim != 2 or array.shape[0] != rows or array.shape[1] == 0:
            raise ValueError(f"Tabulated: {what} has shape {np.shape(values)}; expected "
                             f"{rows} rows ({expected})")
        if not np.isfinite(array).all():
            raise ValueError(f"Tabulated: {what} contains NaN or infinite values")
        return array

    @property
    def span(self) -> tuple[float, float]:
        """The first and last time.

        Examples
        --------
        >>> Tabulated([0.0, 1.0, 3.0], [0.0, 2.0, 1.0]).span
        (0.0, 3.0)
        """
        return float(self.times[0]), float(self.times[-1])

    def __call__(self, x: Any, t: float) -> Any:
        """The value(s) at time ``t``, as an integrator calls an input.

        Parameters
        ----------
        x : array_like or None
            The state, ignored (the ``f(x, t)`` signature of an input).
        t : float
            The time; outside :attr:`span` the end values hold (``'linear'``,
            ``'quadratic'``) or the end intervals' values (``'hold'``).

        Returns
        -------
        float or numpy.ndarray
            A float for one column, else ``(k,)`` values.

        Examples
        --------
        >>> F = Tabulated([0.0, 2.0], [0.0, 4.0])
        >>> F(None, 0.5)
        1.0
        """
        times, t = self._times, float(t)
        # NumPy's searchsorted(times, t, 'left') - 1, clipped to the intervals.
        k = min(max(bisect.bisect_left(times, t) - 1, 0), len(times) - 2)
        if self.kind == "hold":
            out = self._values[k]
        else:
            # The same arithmetic as the page's (codegen/tables.js, makeTable).
            s = min(max((t - times[k]) / (times[k + 1] - times[k]), 0.0), 1.0)
            a, b = self._values[k], self._values[k + 1]
            if self.kind == "linear":
                out = [(1 - s) * ai + s * bi for ai, bi in zip(a, b)]
            else:
                assert self._midpoints is not None
                out = [ai * (1 - s) * (1 - 2 * s) + mi * 4 * s * (1 - s) + bi * s * (2 * s - 1)
                       for ai, mi, bi in zip(a, self._midpoints[k], b)]
        return float(out[0]) if self.width == 1 else np.array(out)

    def at(self, times: Any) -> np.ndarray:
        """The values at many times.

        Parameters
        ----------
        times : array_like
            The times (any shape; flattened).

        Returns
        -------
        numpy.ndarray
            ``(len(times),)`` for one column, else ``(len(times), k)``.

        Examples
        --------
        >>> Tabulated([0.0, 1.0, 2.0], [5.0, 7.0], kind='hold').at([0.5, 1.5])
        array([5., 7.])
        """
        rows = [self(None, float(t)) for t in np.asarray(times, dtype=float).reshape(-1)]
        return np.array(rows, dtype=float)

    def spec(self) -> dict:
        """What a page needs to play it, as a JSON-ready dictionary.

        Returns
        -------
        dict
            ``{kind, width, times, values, midpoints}``: the tables
            row-major, as lists of floats (``midpoints`` None unless
            ``'quadratic'``).

        Examples
        --------
        >>> Tabulated([0.0, 1.0], [[1.0, 2.0], [3.0, 4.0]]).spec()['values']
        [1.0, 2.0, 3.0, 4.0]
        """
        return {"kind": self.kind, "width": self.width, "times": self.times.tolist(),
                "values": self.values.ravel().tolist(),
                "midpoints": None if self.midpoints is None else self.midpoints.ravel().tolist()}

    def __repr__(self) -> str:
        t0, t1 = self.span
        columns = "" if self.width == 1 else f", {self.width} columns"
        return f"Tabulated({self.kind}, {self.times.size} times in [{t0:g}, {t1:g}]{columns})"
