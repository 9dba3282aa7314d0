"""What a sweep varies: constants and initial states, as a table of runs.

:func:`runs_table` checks the user's ``parameters`` (every key a constant or a
state of the system, every array 1-D, non-empty and finite) and turns them into
one row per run: every combination (``grid=True``) or the arrays side by side
(``grid=False``, the Monte Carlo form).

Examples
--------
>>> from multibody.models import mass_spring_damper
>>> sys = mass_spring_damper()
>>> table = runs_table(sys, {'k': [1.0, 2.0], 'c': [0.0, 0.1, 0.2]}, grid=True)
>>> table.names, table.values.shape
(('k', 'c'), (6, 2))
>>> table.values[:3].tolist()        # the first parameter varies slowest
[[1.0, 0.0], [1.0, 0.1], [1.0, 0.2]]
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..equations import symbol_name
from ..errors import InputError, UnknownSymbolError
from ..keys import resolve_key

__all__ = ["RunsTable", "runs_table"]


@dataclass(frozen=True)
class RunsTable:
    """One row per run: the swept values, and where each goes.

    Attributes
    ----------
    symbols : tuple
        The swept symbols (constants or states), in the order given.
    names : tuple of str
        The Dataset's coordinates for them: a constant's plain name (``k``),
        ``initial_`` and a state's name (``initial_q1``: the state's own name
        is its trajectory).
    kinds : tuple of str
        ``'constant'`` or ``'state'`` for each.
    values : numpy.ndarray
        Shape ``(runs, len(symbols))``.
    grid : bool
        Whether the rows are every combination (then ``shape`` is the grid's).
    shape : tuple of int
        The length of each swept array.
    """

    symbols: tuple
    names: tuple
    kinds: tuple
    values: np.ndarray
    grid: bool
    shape: tuple

    @property
    def runs(self) -> int:
        return len(self.values)


def runs_table(system, parameters: Mapping, grid: bool = True) -> RunsTable:
    """Check ``parameters`` against ``system`` and lay out the runs.

    Raises
    ------
    UnknownSymbolError
        For a key that is neither a constant nor a state of the system.
    InputError
        For an array that is empty, not 1-D or not finite, arrays of unequal
        length with ``grid=False``, or no parameters at all.
    """
    if not isinstance(parameters, Mapping) or not parameters:
        raise InputError("parameters must be a non-empty dict {constant or state: values}")
    constants, states = system.constants_symbols, set(system.states)
    allowed = list(constants) + list(system.states)
    symbols, kinds, arrays = [], [], []
    for key, values in parameters.items():
        try:
            symbol = resolve_key(key, allowed, "parameters")
        except UnknownSymbolError as error:
            raise UnknownSymbolError(
                str(error).replace("this system's parameters", "this system's constants "
                                   "and states")) from None
        if symbol in symbols:
            raise InputError(f"parameters gives {symbol_name(symbol)} twice")
        try:
            array = np.asarray(values, dtype=float)
        except (TypeError, ValueError) as error:
            raise InputError(f"parameters[{symbol_name(symbol)}] is not an array of numbers: "
                             f"{values!r}") from error
        if array.ndim != 1 or array.size == 0:
            raise InputError(f"parameters[{symbol_name(symbol)}] must be a non-empty 1-D "
                             f"array, not shape {array.shape}")
        if not np.all(np.isfinite(array)):
            bad = int(np.flatnonzero(~np.isfinite(array))[0])
            raise InputError(f"parameters[{symbol_name(symbol)}][{bad}] is {array[bad]}: "
                             "not finite")
        symbols.append(symbol)
        kinds.append("constant" if symbol in constants else "state")
        arrays.append(array)
        assert symbol in constants or symbol in states
    shape = tuple(len(a) for a in arrays)
    if grid:
        mesh = np.meshgrid(*arrays, indexing="ij")
        values = np.column_stack([m.reshape(-1) for m in mesh])
    else:
        if len(set(shape)) != 1:
            lengths = ", ".join(f"{symbol_name(s)}: {n}" for s, n in zip(symbols, shape))
            raise InputError(f"with grid=False the arrays must have one length ({lengths})")
        values = np.column_stack(arrays)
    names = tuple(symbol_name(s) if kind == "constant" else f"initial_{symbol_name(s)}"
                  for s, kind in zip(symbols, kinds))
    return RunsTable(tuple(symbols), names, tuple(kinds), values, grid, shape)
