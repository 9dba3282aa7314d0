"""A simulation's trajectory: states by name, as a table and as CSV."""

from __future__ import annotations

from dataclasses import dataclass, field
from os import PathLike

import numpy as np

from .equations import symbol_name

__all__ = ["Trajectory"]


@dataclass(frozen=True)
class Trajectory:
    """The states of one integration at its output times.

    Parameters
    ----------
    times : numpy.ndarray
        Output times, shape ``(n,)``.
    states : numpy.ndarray
        States, shape ``(n, len(symbols))``.
    symbols : tuple
        The state symbols, in column order.
    constants : dict
        The constant values the run used (a copy).
    coordinates : tuple
        Which of the states are generalized coordinates.
    angles : tuple
        The coordinates that are angles (radians), for plots in degrees.

    Examples
    --------
    >>> from multibody.models import mass_spring_damper
    >>> sys = mass_spring_damper()
    >>> _ = sys.integrate()
    >>> sys.results.names
    ('x', 'v')
    >>> sys.results['x'].shape == sys.times.shape
    True
    """

    times: np.ndarray
    states: np.ndarray
    symbols: tuple
    constants: dict = field(default_factory=dict)
    coordinates: tuple = ()
    angles: tuple = ()

    @property
    def names(self) -> tuple[str, ...]:
        """Column names: the plain names of the state symbols (``q1``, ``u1``, ...)."""
        return tuple(symbol_name(s) for s in self.symbols)

    def __getitem__(self, key) -> np.ndarray:
        """One state's values by symbol or name."""
        for i, (symbol, name) in enumerate(zip(self.symbols, self.names)):
            if key == name or key == symbol:
                return self.states[:, i]
        raise KeyError(f"{key!r} is not a state; the states are {', '.join(self.names)}")

    def to_dataframe(self):
        """The trajectory as a :class:`pandas.DataFrame` indexed by ``time``."""
        import pandas as pd

        frame = pd.DataFrame(self.states, columns=list(self.names))
        frame.index = pd.Index(self.times, name="time")
        return frame

    def to_csv(self, path: str | PathLike) -> None:
        """Write ``time`` and one column per state to ``path``, full precision."""
        self.to_dataframe().to_csv(path, float_format="%.17g")
