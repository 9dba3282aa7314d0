"""The scene's expressions as numbers along its trajectory: compiled once, evaluated at every
output time (or some), checked finite.

:func:`compiled` turns expressions of the states, the constants and time into
a NumPy function of the current trajectory; an :class:`Evaluator` keeps the
compiled transforms and the numbers of the last motion (until it changes),
and checks what the page stores.

Examples
--------
>>> import numpy as np, sympy.physics.mechanics as me
>>> from multibody.viz.scene.description import Model
>>> q = me.dynamicsymbols('q')
>>> trajectory = lambda: (np.array([0.0, 1.0]), np.array([[0.0], [2.0]]), [q], {})
>>> compiled(Model(states=[q], constants=set()), [2 * q], trajectory)()
array([[0.],
       [4.]])
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from ..errors import VisualizationError
from .description import Model
from .motion import Trajectory, _freeze, _read_only

__all__ = ["Evaluator", "compiled", "matrices", "check_finite_transforms"]

_T = me.dynamicsymbols._t

#: A compiled function: the expressions at every output time, or at the rows given.
Evaluate = Callable[..., np.ndarray]


def compiled(model: Model, exprs: Sequence, trajectory: Callable[[], Trajectory]) -> Evaluate:
    """A function: ``exprs`` at every output time (or the ``rows`` it is given), shape
    ``(n, len(exprs))``.

    The expressions (of the states, the constants and time) are compiled
    once, here; each call evaluates them on the current ``trajectory()``.
    """
    states = list(model.states or [])
    constants = sorted(model.constants or set(), key=sm.default_sort_key)
    dummies = {s: sm.Dummy(f"x{i}") for i, s in enumerate(states)}
    dummies.update({c: sm.Dummy(f"p{i}") for i, c in enumerate(constants)})
    time = sm.Dummy("t")
    dummies[_T] = time
    function = sm.lambdify([time, [dummies[s] for s in states],
                            [dummies[c] for c in constants]],
                           [sm.sympify(e).xreplace(dummies) for e in exprs],
                           modules="numpy", cse=True)

    def evaluate(rows: np.ndarray | None = None) -> np.ndarray:
        times, values, symbols, constant_values = trajectory()
        if rows is not None:                 # only these output times
            times, values = times[rows], values[rows]
        missing = [c for c in constants if c not in constant_values]
        if missing:
            raise VisualizationError(f"no value for the constant(s) "
                                     f"{', '.join(map(str, missing))} the scene uses")
        columns = dict(zip(symbols, values.T))
        out = function(times, [columns[s] for s in states],
                       [constant_values[c] for c in constants])
        # a constant expression comes back as one number: one per time
        return np.stack([np.broadcast_to(np.asarray(v, dtype=float), times.shape)
                         for v in out], axis=-1)

    return evaluate


def check_finite_transforms(values: np.ndarray, items: Sequence, times: np.ndarray) -> None:
    """A VisualizationError naming the first item whose transform is not finite, and when.

    ``values`` has shape ``(len(times), len(items), ...)``.
    """
    if not np.all(np.isfinite(values)):
        bad = np.argwhere(~np.isfinite(values))[0]
        raise VisualizationError(f"the transform of {items[bad[1]].name!r} is not finite "
                                 f"at t = {times[bad[0]]:g}")


def matrices(flat: np.ndarray, frames: Sequence) -> dict[str, np.ndarray]:
    """``{name: (n, 4, 4) transforms}`` from :meth:`Evaluator.flat_transforms`' numbers."""
    n = flat.shape[0]
    out = {}
    for j, item in enumerate(frames):
        m = np.zeros((n, 4, 4))
        m[:, :3, :] = flat[:, j, :].reshape(n, 4, 3).transpose(0, 2, 1)
        m[:, 3, 3] = 1.0
        out[item.name] = m
    return out


class Evaluator:
    """What a scene compiled and computed, kept until what it was made from changes."""

    def __init__(self) -> None:
        self.generation = 0           # counts changes of the motion: what caches are of
        self._matrices_cache: tuple | None = None
        self._compiled: tuple | None = None
        self._page_numeric: tuple | None = None   # (key, the page's poses as NumPy)

    def changed(self) -> None:
        """The motion or the description changed: the numbers are computed again."""
        self.generation += 1
        self._matrices_cache = None

    def flat_transforms(self, model: Model, frames: Sequence,
                        trajectory: Callable[[], Trajectory]) -> np.ndarray:
        """Shape ``(n, objects, 12)``: each object's 3x4 ``[R | p]`` column-major."""
        times, _, _, constants = trajectory()
        compiled_key = (tuple(model.expressions[item.name] for item in frames),
                        tuple(model.states or []), frozenset(model.constants or set()))
        if self._compiled is None or self._compiled[0] != compiled_key:
            rows: list = []
            for item in frames:
                m = model.expressions[item.name]
                # column-major, without the constant last row: R's columns, then p
                rows.extend(m[r, c] for c in range(4) for r in range(3))
            self._compiled = (compiled_key, compiled(model, rows, trajectory))
        # the numbers of this motion, these expressions and these constants' values
        key = (self.generation, self._compiled[1], _freeze(sorted(
            (sm.srepr(k), v) for k, v in constants.items())))
        if self._matrices_cache is not None and self._matrices_cache[0] == key:
            flat: np.ndarray = self._matrices_cache[1]
            return flat
        n = len(times)
        flat = self._compiled[1]().reshape(n, len(frames), 12)
        check_finite_transforms(flat, frames, times)
        self._matrices_cache = (key, _read_only(flat))
        return flat

    def check_finite(self, model: Model, exprs: list, owners: list[tuple[int, str]],
                     rows: np.ndarray, trajectory: Callable[[], Trajectory]) -> None:
        """Every pose the page draws is a number at the output times it stores.

        The page would draw nothing for a NaN (and fit its view to it): a
        ``sqrt`` or ``acos`` of a coordinate outside its domain says so here.
        ``owners`` are ``(first column, what it draws)`` for the message.
        """
        key: Any = (tuple(exprs), tuple(model.states or []),
                    frozenset(model.constants or set()))
        if self._page_numeric is None or self._page_numeric[0] != key:
            self._page_numeric = (key, compiled(model, exprs, trajectory))
        with np.errstate(all="ignore"):          # the error below says it, and where
            values = self._page_numeric[1](rows)
        bad = ~np.isfinite(values)
        if bad.any():
            row, column = np.argwhere(bad)[0]
            what = [label for start, label in owners if start <= column][-1]
            times = trajectory()[0]
            raise VisualizationError(f"{what} is not finite at t = {times[rows[row]]:g}: "
                                     "the page could not draw it")
