"""A simulation's trajectory: states and outputs by name, constraint residuals, events."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from os import PathLike
from typing import TYPE_CHECKING

import numpy as np

from .atomic import atomic_path
from .equations import symbol_name

if TYPE_CHECKING:
    import pandas as pd
    import sympy as sm

    from .integrators.stats import IntegrationStats

__all__ = ["Trajectory"]


@dataclass(frozen=True)
class Trajectory:
    """The states of one integration at its output times, and what was computed along it.

    Parameters
    ----------
    times : numpy.ndarray
        Output times, shape ``(n,)``. With a terminal event, only those up to it.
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
    outputs : dict
        ``{name: values}``: the system's outputs at the times.
    residuals : numpy.ndarray, optional
        Shape ``(n, l + m)``: the constraint residuals at the times.
    residual_names : tuple
        Their names (``configuration[0]``, ..., ``velocity[0]``, ...).
    event_table : pandas.DataFrame, optional
        The events found (see :attr:`events`).
    stopped : tuple, optional
        ``(event name, time)`` when a terminal event ended the run.
    stats : multibody.integrators.stats.IntegrationStats, optional
        What the integrator did: the method(s) (and where ``'auto'``
        switched to Radau), accepted and rejected steps, right-hand side and
        Jacobian evaluations, LU decompositions, the loop's wall time. None
        for a run by an ``odeint``-style solver.
    jumps : tuple
        ``(t, state before, state after)`` at each time a reset (an event's,
        or an impact's) changed the state; the output times hold only one
        side of it (before, or after at an output time that is the event's).

    Examples
    --------
    >>> from multibody.models import mass_spring_damper
    >>> sys = mass_spring_damper()
    >>> _ = sys.integrate()
    >>> sys.results.names
    ('x', 'v')
    >>> sys.results['x'].shape == sys.times.shape
    True
    >>> sys.results.stats.method
    'DOP853'
    """

    times: np.ndarray
    states: np.ndarray
    symbols: tuple
    constants: dict = field(default_factory=dict)
    coordinates: tuple = ()
    angles: tuple = ()
    outputs: dict = field(default_factory=dict)
    residuals: np.ndarray | None = None
    residual_names: tuple = ()
    event_table: pd.DataFrame | None = None
    stopped: tuple[str, float] | None = None
    stats: IntegrationStats | None = None
    jumps: tuple = ()

    @classmethod
    def _of(cls, *values: object) -> Trajectory:
        """A Trajectory of every field's value, in order, without the frozen ``__init__``'s
        ``object.__setattr__`` per field (a tenth of the Python around a small run)."""
        if len(values) != len(_FIELDS):
            raise TypeError(f"Trajectory._of takes {len(_FIELDS)} values, not {len(values)}")
        made = object.__new__(cls)
        made.__dict__.update(zip(_FIELDS, values))
        return made

    @property
    def names(self) -> tuple[str, ...]:
        """Column names: the plain names of the state symbols (``q1``, ``u1``, ...).

        Examples
        --------
        >>> import numpy as np, sympy.physics.mechanics as me
        >>> x, v = me.dynamicsymbols('x v')
        >>> run = Trajectory(np.array([0.0, 1.0]), np.zeros((2, 2)), (x, v),
        ...                  outputs={'energy': np.array([1.0, 1.0])})
        >>> run.names
        ('x', 'v')
        """
        return tuple(symbol_name(s) for s in self.symbols)

    @property
    def output_names(self) -> tuple[str, ...]:
        """The names of the outputs, in the order they were given.

        Examples
        --------
        >>> import numpy as np, sympy.physics.mechanics as me
        >>> x, v = me.dynamicsymbols('x v')
        >>> run = Trajectory(np.array([0.0, 1.0]), np.zeros((2, 2)), (x, v),
        ...                  outputs={'energy': np.array([1.0, 1.0])})
        >>> run.output_names
        ('energy',)
        """
        return tuple(self.outputs)

    def __getitem__(self, key: str | sm.Basic) -> np.ndarray:
        """One state's (or output's) values by symbol or name."""
        for i, (symbol, name) in enumerate(zip(self.symbols, self.names)):
            if key in (name, symbol):
                return self.states[:, i]
        if isinstance(key, str) and key in self.outputs:
            return self.outputs[key]
        outputs = f"; the outputs are {', '.join(self.outputs)}" if self.outputs else ""
        raise KeyError(f"{key!r} is not a state or output; the states are "
                       f"{', '.join(self.names)}{outputs}")

    @property
    def events(self) -> pd.DataFrame:
        """The events found: a DataFrame with columns ``event``, ``t`` and one per state.

        Examples
        --------
        >>> import numpy as np, sympy.physics.mechanics as me
        >>> x, v = me.dynamicsymbols('x v')
        >>> run = Trajectory(np.array([0.0, 1.0]), np.zeros((2, 2)), (x, v),
        ...                  outputs={'energy': np.array([1.0, 1.0])})
        >>> run.events.columns.tolist()     # no events in this run
        ['event', 't', 'x', 'v']
        """
        if self.event_table is None:
            import pandas as pd

            return pd.DataFrame(columns=["event", "t", *self.names])
        return self.event_table

    @property
    def message(self) -> str:
        """How the run ended: at the last time, or at a terminal event.

        Examples
        --------
        >>> import numpy as np, sympy.physics.mechanics as me
        >>> x, v = me.dynamicsymbols('x v')
        >>> run = Trajectory(np.array([0.0, 1.0]), np.zeros((2, 2)), (x, v),
        ...                  outputs={'energy': np.array([1.0, 1.0])})
        >>> run.message
        'integrated to t = 1'
        """
        if self.stopped is None:
            return f"integrated to t = {self.times[-1]:.9g}"
        name, t = self.stopped
        return (f"stopped at t = {t:.9g} by the terminal event {name!r}; the results hold "
                "the output times up to it")

    @property
    def constraint_residuals(self) -> pd.DataFrame:
        """The constraint residuals along the run, a DataFrame indexed by ``time``.

        One column per constraint (configuration ones, then velocity ones).
        The integration enforces only their time derivatives, so they drift
        from zero by about the integration's error (the guide *Constrained systems*
        has the figures).

        Examples
        --------
        >>> import numpy as np, sympy.physics.mechanics as me
        >>> x, v = me.dynamicsymbols('x v')
        >>> run = Trajectory(np.array([0.0, 1.0]), np.zeros((2, 2)), (x, v),
        ...                  outputs={'energy': np.array([1.0, 1.0])})
        >>> run.constraint_residuals.shape    # no constraints: no columns
        (2, 0)
        """
        import pandas as pd

        if self.residuals is None:
            return pd.DataFrame(index=pd.Index(self.times, name="time"))
        return pd.DataFrame(self.residuals, columns=list(self.residual_names),
                            index=pd.Index(self.times, name="time"))

    def __repr__(self) -> str:
        outputs = f", outputs=[{', '.join(self.outputs)}]" if self.outputs else ""
        events = "" if self.event_table is None else f", {len(self.event_table)} event(s)"
        return (f"Trajectory({len(self.times)} times, states=[{', '.join(self.names)}]"
                f"{outputs}{events}; {self.message})")

    def to_dataframe(self) -> pd.DataFrame:
        """The trajectory as a :class:`pandas.DataFrame` indexed by ``time``: states, outputs.

        Returns
        -------
        pandas.DataFrame
            One column per state (by :attr:`names`), then one per output.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> _ = sys.integrate()
        >>> frame = sys.results.to_dataframe()
        >>> list(frame.columns), frame.index.name, len(frame)
        (['x', 'v'], 'time', 201)
        """
        import pandas as pd

        frame = pd.DataFrame(self.states, columns=list(self.names))
        for name, values in self.outputs.items():
            frame[name] = values
        frame.index = pd.Index(self.times, name="time")
        return frame

    def to_csv(self, path: str | PathLike) -> None:
        """Write ``time`` and one column per state and output to ``path``, full precision.

        Atomically (:mod:`multibody.atomic`): a crash or a full disk leaves
        an existing file as it was, never half-written.

        Parameters
        ----------
        path : str or os.PathLike
            The CSV file to write (replaced if it exists).

        Examples
        --------
        >>> import tempfile, pathlib
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> _ = sys.integrate()
        >>> path = pathlib.Path(tempfile.mkdtemp()) / 'run.csv'
        >>> sys.results.to_csv(path)
        >>> path.read_text().splitlines()[:2]
        ['time,x,v', '0,1,0']
        """
        with atomic_path(path) as temporary:
            self.to_dataframe().to_csv(temporary, float_format="%.17g")


#: The fields of Trajectory, in order.
_FIELDS = tuple(f.name for f in fields(Trajectory))
