"""Failure messages of a run: what a status means, and whether the solution runs away.

A step size that underflows, or a step that gives infinite or NaN values,
has causes with different cures: a solution growing without bound
(``x' = x**2`` from 1 is infinite at t = 1), a singular mass matrix, a
function taken out of its domain (``sqrt`` of a negative number). The state
where the integrator stopped tells the first apart from the others: it is
huge, or it has grown by many orders of magnitude since the start. The
failure messages then say so, naming the state. :func:`failure_message`
says what a status of the compiled loops means.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["runaway", "describe_failure", "failure_message"]

#: A state this large is overflowing: its square, or a product of two, is
#: near the largest double (1.8e308), and a step's stages soon are infinite.
HUGE = 1e100
#: Grown this many times over its size at the start (at least 1): running away.
GROWTH = 1e8


def runaway(x: ArrayLike, x0: ArrayLike | None, names: Sequence[str]) -> str | None:
    """Which state runs away at ``x``, worded, or None.

    Parameters
    ----------
    x : array_like
        The state where the run stopped (its last accepted one).
    x0 : array_like or None
        The state at the start.
    names : sequence of str
        The states' names.

    Returns
    -------
    str or None
        ``"x reached 2.9e+13 (from 1 at the start)"`` or ``"x is inf"`` for
        the state that is not finite, or huge (``HUGE``), or has grown
        the most, ``GROWTH`` times or more; None if none does.

    Examples
    --------
    >>> runaway([2.9e13, 0.0], [1.0, 0.0], ['x', 'v'])
    'x reached 2.9e+13 (from 1 at the start)'
    >>> runaway([0.5, 0.2], [1.0, 0.0], ['x', 'v']) is None
    True
    """
    x = np.asarray(x, dtype=float).reshape(-1)
    if x.size == 0 or len(names) != x.size:
        return None
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        return f"{names[bad[0]]} is {x[bad[0]]}"
    start = None if x0 is None else np.asarray(x0, dtype=float).reshape(-1)
    scale = np.ones_like(x) if start is None or start.size != x.size else \
        np.maximum(np.abs(start), 1.0)
    growth = np.abs(x) / scale
    i = int(np.argmax(growth))
    if abs(x[i]) < HUGE and growth[i] < GROWTH:
        return None
    since = "" if start is None or start.size != x.size else \
        f" (from {start[i]:.3g} at the start)"
    return f"{names[i]} reached {x[i]:.3g}{since}"


def describe_failure(message: str, kind: str, x: ArrayLike, x0: ArrayLike | None,
                     names: Sequence[str]) -> str:
    """``message`` of a failed run, saying so first when the solution runs away.

    ``kind`` is ``'underflow'`` (the step size became too small) or
    ``'nonfinite'`` (a step gave infinite or NaN values); any other kind,
    or a state that does not run away (:func:`runaway`), keeps ``message``.

    Examples
    --------
    >>> describe_failure('the step size became too small', 'underflow',
    ...                  [2.9e13], [1.0], ['x'])  # doctest: +NORMALIZE_WHITESPACE
    'the solution grows without bound: x reached 2.9e+13 (from 1 at the start);
     the step size became too small'
    """
    which = runaway(x, x0, names) if kind in ("underflow", "nonfinite") else None
    if which is None:
        return message
    if kind == "nonfinite":
        return (f"the state overflows: {which}, and the step from there is not finite "
                "(infinite or NaN); the solution grows without bound")
    return f"the solution grows without bound: {which}; {message}"


_FAILURES = {
    1: "the step size became too small (step size underflow)",
    2: "more than {max_steps} steps were needed",
    3: "the state derivative is not finite (or the mass matrix is singular)",
    5: "out of memory",
    6: "unknown method",
    7: "the run was stopped",
    9: "this library has no analytic Jacobian",
    11: "an event function failed",
    12: "an event function's value is not a number (NaN)",
}


def failure_message(status: int, step_limit: int | None = None, h: float | None = None,
                    x: ArrayLike | None = None, x0: ArrayLike | None = None,
                    names: Sequence[str] = ()) -> str:
    """What a status code of ``mb_integrate`` (or of a batch of runs) means.

    With the state ``x`` where the run stopped (and ``x0``, ``names``), a
    solution that runs away is said to (an overflow, not the step size's
    fault: :func:`describe_failure`).

    Examples
    --------
    >>> failure_message(7)
    'the run was stopped'
    >>> failure_message(1, h=1e-20)
    'the step size became too small (step size underflow) (the step size was 1e-20)'
    """
    if status == -1:
        return "not run (the sweep was stopped)"
    message = _FAILURES.get(status, f"error code {status}").format(max_steps=step_limit)
    if status in (1, 2) and h is not None:
        message += f" (the step size was {h:.3g}"
        message += ("; pass max_steps= to allow more, or None)" if status == 2 else ")")
    if x is not None:
        kind = {1: "underflow", 3: "nonfinite"}.get(status, "")
        message = describe_failure(message, kind, x, x0, names)
    return message
