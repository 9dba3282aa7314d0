"""Plots of a trajectory: every state, and the coordinates in their units.

:func:`plot_states` draws every state against time (the seed's first figure);
:func:`plot_coordinates` draws the lengths in metres above the angles in
degrees, labelled with the symbols' LaTeX (the seed's second figure). Each
takes a :class:`~multibody.System` or a :class:`~multibody.results.Trajectory`.
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path

import numpy as np

from .results import Trajectory

__all__ = ["plot_states", "plot_coordinates", "save_plots"]


def _trajectory(source) -> Trajectory:
    if isinstance(source, Trajectory):
        return source
    try:
        return source.results
    except RuntimeError:
        source.integrate()  # a System not integrated yet: integrate with its settings
        return source.results


def _latex(symbol) -> str:
    from sympy.physics.vector.printing import vlatex

    return f"${vlatex(symbol)}$"


def plot_states(source, ax=None):
    """Every state against time, one line each, with a legend.

    Parameters
    ----------
    source : System or Trajectory
        A System's last results (it is integrated first if it has none).
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure if not given.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from multibody.models import mass_spring_damper
    >>> fig = plot_states(mass_spring_damper())
    >>> [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    ['$x$', '$v$']
    """
    import matplotlib.pyplot as plt

    trajectory = _trajectory(source)
    if ax is None:
        _, ax = plt.subplots()
    ax.plot(trajectory.times, trajectory.states)
    ax.legend([_latex(s) for s in trajectory.symbols], ncol=2)
    ax.set_xlabel("Time [s]")
    ax.set_ylabel("State")
    return ax.figure


def plot_coordinates(source):
    """The coordinates against time: lengths in m above angles in degrees.

    A coordinate is an angle when it appears inside a trigonometric function
    of the equations (:attr:`EquationsOfMotion.angle_coordinates`); the others
    are taken to be lengths. With only one kind, there is one axis.

    Parameters
    ----------
    source : System or Trajectory

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from multibody.models import multidof_holonomic
    >>> fig = plot_coordinates(multidof_holonomic())
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['$q_{1}$ [m]', 'Angle [deg]']
    """
    import matplotlib.pyplot as plt

    trajectory = _trajectory(source)
    coordinates = trajectory.coordinates
    angles = [q for q in coordinates if q in trajectory.angles]
    lengths = [q for q in coordinates if q not in trajectory.angles]
    groups = [g for g in (lengths, angles) if g]
    fig, axes = plt.subplots(len(groups), 1, sharex=True, squeeze=False)
    for ax, group in zip(axes[:, 0], groups):
        values = np.column_stack([trajectory[q] for q in group])
        if group is angles:
            ax.plot(trajectory.times, np.rad2deg(values))
            ax.set_ylabel("Angle [deg]")
        else:
            ax.plot(trajectory.times, values)
            ax.set_ylabel(f"{_latex(group[0])} [m]" if len(group) == 1 else "Length [m]")
        if len(group) > 1:
            ax.legend([_latex(q) for q in group])
    axes[-1, 0].set_xlabel("Time [s]")
    return fig


def save_plots(source, directory: str | PathLike) -> list[Path]:
    """Write ``states.png`` and ``coordinates.png`` to ``directory``.

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    import matplotlib.pyplot as plt

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name, make in (("states.png", plot_states), ("coordinates.png", plot_coordinates)):
        fig = make(source)
        path = directory / name
        fig.savefig(path, dpi=120, bbox_inches="tight")
        plt.close(fig)
        written.append(path)
    return written
