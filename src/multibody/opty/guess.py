"""opty's ``Problem.create_linear_initial_guess``: straight lines between the instance values.

:func:`linear_initial_guess` is what opty 1.5's method computes, node for
node (``Problem.create_linear_initial_guess`` calls it):

- each state fixed by instance constraints ``x(t_i) = v_i`` (of that state
  alone) runs in straight lines from one fixed value to the next (one value:
  constant); opty's node ranges are kept: with a fixed interval ``h``, the
  segment from ``t_i`` to ``t_i+1`` fills the nodes ``round(t_i / T * N)``
  up to (without) ``round(t_i+1 / T * N)``, ``T = (N - 1) h``, so a segment
  over the whole motion reaches its end value at the last node; with a free
  interval, the nodes ``i`` to ``j - 1`` of ``x(i h)`` and ``x(j h)``, so
  the last node of the last segment stays 0 (as in opty);
- unknown input trajectories, unknown parameters and a free interval with
  bounds take their middle, or their finite end when the other is infinite
  (0 when both are);
- a free interval without bounds is ``end_time / (N - 1)``;
- everything else is 0.

Instance constraints of several states (``x(0) - y(0)``) are left out. An
instance value is solved for (``2 x(1) - 1`` fixes ``x(1) = 1/2``; one
that is not linear in it is left out), where opty reads the term next to
the function (which is only right for ``x(t) - v``).

Examples
--------
>>> import sympy as sm
>>> from types import SimpleNamespace
>>> t = sm.symbols('t')
>>> x = sm.Function('x')
>>> c = SimpleNamespace(state_symbols=(x(t),), num_nodes=5, node_time_interval=0.25,
...                     instance_constraints=(x(0.0), x(1.0) - 2), known_parameter_map={},
...                     unknown_input_trajectories=(), unknown_parameters=(), num_free=5,
...                     num_states=1)
>>> linear_initial_guess(c, {}).tolist()
[0.0, 0.5, 1.0, 1.5, 2.0]
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import sympy as sm
from sympy.core.function import AppliedUndef

__all__ = ["linear_initial_guess"]


def _middle(bound: Any) -> float:
    """opty's value inside a bound: its middle, or its finite end (0 for none)."""
    lo, hi = (float(b) for b in bound)
    if math.isinf(lo) and math.isinf(hi):
        return 0.0
    if math.isinf(lo):
        return hi
    if math.isinf(hi):
        return lo
    return 0.5 * (lo + hi)


def _instance_values(collocator: Any) -> dict:
    """``{state: [(time, value), ...]}`` of the instance constraints of one state each.

    The time is a number (with a free interval ``h``: in units of ``h``).
    """
    c = collocator
    h = c.node_time_interval
    free_h = isinstance(h, sm.Symbol)
    names = {s.func: s for s in c.state_symbols}
    found: dict = {s: [] for s in c.state_symbols}
    for expr in c.instance_constraints:
        expr = sm.sympify(expr).xreplace({k: sm.sympify(v)
                                          for k, v in c.known_parameter_map.items()})
        applied = [f for f in expr.atoms(AppliedUndef) if f.func in names]
        if len(applied) != 1:
            continue                           # of several states (or none): left out
        (instance,) = applied
        time = instance.args[0]
        if free_h:
            time = time.xreplace({h: 1})
        # Linear in the instance, a x + b: its value -b / a (none for a nonlinear one).
        placeholder = sm.Dummy("value")
        linear = expr.xreplace({instance: placeholder})
        a, b = linear.diff(placeholder), sm.sympify(linear.xreplace({placeholder: sm.S.Zero}))
        if not (time.is_number and a.is_number and b.is_number) or a == 0:
            continue
        found[names[instance.func]].append((float(time), -float(b) / float(a)))
    return found


def linear_initial_guess(collocator: Any, bounds: Mapping, end_time: float = 1.0
                         ) -> np.ndarray:
    """opty's linear initial guess for a problem's ``collocator`` and ``bounds``.

    Parameters
    ----------
    collocator : multibody.opty.problem.ConstraintCollocator
        Its states, instance constraints, known parameters, unknown inputs
        and parameters, nodes and node time interval.
    bounds : dict
        The problem's bounds ``{symbol: (lo, hi)}``.
    end_time : float, default 1.0
        The duration assumed for a free interval without bounds.

    Returns
    -------
    numpy.ndarray
        The free vector ``(num_free,)``, in opty's layout.
    """
    c = collocator
    N = c.num_nodes
    h = c.node_time_interval
    free_h = isinstance(h, sm.Symbol)
    guess = np.zeros(c.num_free)
    for k, fixed in enumerate(_instance_values(c).values()):
        # Ordered by time; a state fixed twice at one time keeps both (as opty).
        fixed.sort(key=lambda item: item[0])
        row = guess[k * N:(k + 1) * N]
        if len(fixed) == 1:
            row[:] = fixed[0][1]
        duration = (N - 1) * (1.0 if free_h else float(h))
        for (t0, v0), (t1, v1) in itertools.pairwise(fixed):
            if free_h:
                start, end = int(t0), int(t1)
            else:
                start, end = round(t0 / duration * N), round(t1 / duration * N)
            row[start:end] = np.linspace(v0, v1, num=max(end - start, 0))
    start = c.num_states * N
    for j, symbol in enumerate(c.unknown_input_trajectories):
        if symbol in bounds:
            guess[start + j * N:start + (j + 1) * N] = _middle(bounds[symbol])
    start += len(c.unknown_input_trajectories) * N
    for j, symbol in enumerate(c.unknown_parameters):
        if symbol in bounds:
            guess[start + j] = _middle(bounds[symbol])
    if free_h:
        guess[-1] = _middle(bounds[h]) if h in bounds else end_time / (N - 1)
    return guess
