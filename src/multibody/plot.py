"""Plots of a trajectory: every state, and the coordinates in their units; eigenvalues.

:func:`plot_states` draws every state against time (the seed's first figure);
:func:`plot_coordinates` draws the lengths in metres above the angles in
degrees, labelled with the symbols' LaTeX (the seed's second figure). Each
takes a :class:`~multibody.System` or a :class:`~multibody.results.Trajectory`.

Long trajectories are thinned for drawing only (:func:`decimate`: the lowest
and highest value of each stretch of times, so peaks and spikes survive),
and more than ten lines get line styles as well as colours.

:func:`plot_eigenvalues` draws eigenvalues against a swept parameter (the
figure of the bicycle-stability papers), shaded by :func:`stability`.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, TypeAlias, overload

import numpy as np
import sympy as sm
from numpy.typing import ArrayLike

from .atomic import atomic_path
from .results import Trajectory

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure, SubFigure

    from .system import System

__all__ = ["plot_states", "plot_coordinates", "save_plots", "plot_eigenvalues", "stability",
           "decimate", "MAX_POINTS"]

#: Points drawn per line at most: far more than a figure has pixels across.
MAX_POINTS = 4000
_LINE_STYLES = ("-", "--", ":", "-.", (0, (5, 1)), (0, (1, 3)), (0, (3, 1, 1, 1, 1, 1)),
                (0, (8, 4, 2, 4)))

#: Coordinates by symbol or plain name: one, or several.
CoordinateNames: TypeAlias = str | sm.Basic | Iterable[str | sm.Basic]


class _HasEigenvalues(Protocol):
    """What :func:`plot_eigenvalues` takes from a model: a LinearModel, for one."""

    def eigenvalues(self) -> np.ndarray: ...


def decimate(times: ArrayLike, values: ArrayLike,
             max_points: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """``(times, values)`` thinned to about ``max_points`` for drawing one line.

    The times are cut into ``max_points // 2`` stretches, and of each the
    points with the lowest and the highest value are kept, in time order: the
    drawn line has the same envelope (every peak, every spike) as the full one.

    Parameters
    ----------
    times, values : array_like
        One line's points, ``(n,)`` each.
    max_points : int, default MAX_POINTS
        About how many to keep; fewer points are returned as they are.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        The kept times and values, in time order.

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 1_000_001)
    >>> v = np.sin(40 * t); v[123_457] = 5.0          # a spike
    >>> td, vd = decimate(t, v)
    >>> len(td) <= 4000, float(vd.max()), float(vd.min()) == float(v.min())
    (True, 5.0, True)
    """
    times, values = np.asarray(times), np.asarray(values)
    n = len(times)
    bins = max(1, max_points // 2)
    if n <= max_points:
        return times, values
    size = -(-n // bins)                          # ceil: every point is in a stretch
    padded = np.full(bins * size, np.nan)
    padded[:n] = values
    stretches = padded.reshape(bins, size)
    with np.errstate(invalid="ignore"):
        valid = ~np.all(np.isnan(stretches), axis=1)
        low = np.nanargmin(np.where(valid[:, None], stretches, 0.0), axis=1)
        high = np.nanargmax(np.where(valid[:, None], stretches, 0.0), axis=1)
    starts = np.arange(bins) * size
    keep = np.unique(np.concatenate([(starts + low)[valid], (starts + high)[valid],
                                     [0, n - 1]]))
    return times[keep], values[keep]


def _lines(ax: Axes, times: np.ndarray, columns: ArrayLike, labels: Sequence[str]) -> None:
    """One (thinned) line per column; beyond ten, line styles tell them apart (80 distinct)."""
    if len(labels) > 10:
        import matplotlib as mpl
        from cycler import cycler

        colors = mpl.rcParams["axes.prop_cycle"].by_key().get("color", ["C0"])[:10]
        ax.set_prop_cycle(cycler(linestyle=_LINE_STYLES) * cycler(color=colors))
    for column, label in zip(np.asarray(columns).T, labels):
        ax.plot(*decimate(times, column), label=label)


def _trajectory(source: System | Trajectory) -> Trajectory:
    if isinstance(source, Trajectory):
        return source
    try:
        return source.results
    except RuntimeError:
        source.integrate()  # a System not integrated yet: integrate with its settings
        return source.results


def _latex(symbol: sm.Basic) -> str:
    from sympy.physics.vector.printing import vlatex

    return f"${vlatex(symbol)}$"


def _labels(symbols: Sequence[sm.Basic]) -> list[str]:
    """Legend labels: the symbols typeset, or their plain names where that cannot tell them
    apart (``q1`` and ``q_1`` both print as q with subscript 1) or mathtext cannot draw one
    (``slip%``)."""
    from matplotlib.mathtext import MathTextParser

    from .equations import symbol_name

    parser = MathTextParser("path")
    labels = []
    for symbol in symbols:
        label = _latex(symbol)
        try:
            parser.parse(label)
        except ValueError:
            label = symbol_name(symbol)
        labels.append(label)
    if len(set(labels)) < len(labels):
        labels = [symbol_name(symbol) for symbol in symbols]
    return labels


@overload
def plot_states(source: System | Trajectory, ax: None = None) -> Figure: ...
@overload
def plot_states(source: System | Trajectory, ax: Axes) -> Figure | SubFigure: ...
def plot_states(source: System | Trajectory, ax: Axes | None = None) -> Figure | SubFigure:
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
        The figure of ``ax`` (a SubFigure when ``ax`` is in one).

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
    _lines(ax, trajectory.times, trajectory.states, _labels(trajectory.symbols))
    ax.legend(ncol=2 if len(trajectory.symbols) <= 12 else 3)
    ax.set_xlabel("Time [s]")
    ax.set_ylabel("State")
    return ax.figure


def plot_coordinates(source: System | Trajectory,
                     angles: CoordinateNames | None = None) -> Figure:
    """The coordinates against time: lengths in m above angles in degrees.

    A coordinate is an angle when it appears inside a trigonometric function
    of the equations (:attr:`EquationsOfMotion.angle_coordinates`); the others
    are taken to be lengths. With only one kind, there is one axis. The guess
    can be wrong (a rolling disc's spin angle appears in no sine): give
    ``angles`` to say which coordinates are angles.

    Parameters
    ----------
    source : System or Trajectory
        What to plot: a System's :attr:`~multibody.System.results` (integrated
        first if there are none), or a Trajectory.
    angles : sequence of symbols or names, optional
        The coordinates that are angles (radians); all others are lengths.
        Default: the guess from the equations.

    Returns
    -------
    matplotlib.figure.Figure
        One axis for the lengths, one for the angles (either may be absent).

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
    chosen = set(trajectory.angles if angles is None else _coordinates_named(angles, trajectory))
    angles = [q for q in coordinates if q in chosen]
    lengths = [q for q in coordinates if q not in chosen]
    groups = [g for g in (lengths, angles) if g]
    label = dict(zip(coordinates, _labels(coordinates)))
    fig, axes = plt.subplots(len(groups), 1, sharex=True, squeeze=False)
    for ax, group in zip(axes[:, 0], groups):
        values = np.column_stack([trajectory[q] for q in group])
        if group is angles:
            _lines(ax, trajectory.times, np.rad2deg(values), [label[q] for q in group])
            ax.set_ylabel("Angle [deg]")
        else:
            _lines(ax, trajectory.times, values, [label[q] for q in group])
            ax.set_ylabel(f"{label[group[0]]} [m]" if len(group) == 1 else "Length [m]")
        if len(group) > 1:
            ax.legend()
    axes[-1, 0].set_xlabel("Time [s]")
    return fig


def _coordinates_named(names: CoordinateNames, trajectory: Trajectory) -> list:
    """The coordinates ``names`` (symbols or plain names) refer to; ValueError otherwise."""
    from .equations import symbol_name

    if isinstance(names, (str, sm.Basic)):       # one, not the letters of a name
        names = [names]
    found = []
    for name in names:
        match = [q for q in trajectory.coordinates if name == q or name == symbol_name(q)]
        if not match:
            raise ValueError(
                f"angles: {name!r} is not a coordinate (the coordinates are: "
                f"{', '.join(symbol_name(q) for q in trajectory.coordinates)})")
        found.append(match[0])
    return found


def save_plots(source: System | Trajectory, directory: str | PathLike,
               angles: CoordinateNames | None = None) -> list[Path]:
    """Write ``states.png`` and ``coordinates.png`` to ``directory``.

    ``angles`` is passed to :func:`plot_coordinates`.

    Parameters
    ----------
    source : multibody.System or multibody.results.Trajectory
        An integrated system (its :attr:`~multibody.System.results`), or a trajectory.
    directory : str or os.PathLike
        Where to write them (made if missing).
    angles : sequence of symbols or names, optional
        The coordinates that are angles (radians), drawn in degrees; default: the
        guess from the equations.

    Returns
    -------
    list of pathlib.Path
        The files written.

    Examples
    --------
    >>> import tempfile
    >>> from multibody.models import mass_spring_damper
    >>> sys = mass_spring_damper()
    >>> _ = sys.integrate()
    >>> [p.name for p in save_plots(sys, tempfile.mkdtemp())]
    ['states.png', 'coordinates.png']
    """
    import matplotlib.pyplot as plt

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name, make in (("states.png", plot_states),
                       ("coordinates.png", lambda s: plot_coordinates(s, angles=angles))):
        fig = make(source)
        path = directory / name
        try:
            with atomic_path(path) as temporary:     # never a half-written PNG
                fig.savefig(temporary, dpi=120, bbox_inches="tight")
        finally:
            plt.close(fig)
        written.append(path)
    return written


#: The stability classes of :func:`stability`, and how :func:`plot_eigenvalues` shades them.
_SHADES: dict[str, dict[str, Any]] = {
    "stable": dict(facecolor="0.85", label="asymptotically stable"),
    "marginal": dict(facecolor="0.93", hatch="//", edgecolor="0.75", label="marginally stable")}


def stability(eigenvalues: ArrayLike, tolerance: float = 1e-6) -> str:
    """``'stable'``, ``'marginal'`` or ``'unstable'``: the eigenvalues' real parts, read with
    a tolerance relative to their size.

    A real part within ``tolerance * max(|eigenvalue|)`` of zero counts as
    zero: computed eigenvalues carry round-off of about 1e-16 of their size
    (a rolling disc's undamped pair comes back as ±1e-15 + 9.1j), and about
    1e-8 where eigenvalues coincide (a double zero). With every real part
    below minus the tolerance the point is asymptotically stable; with none
    above it and some within it, marginally stable (what the linearization
    cannot decide; nonlinear terms may); with one above it, unstable.

    Parameters
    ----------
    eigenvalues : array_like
        The eigenvalues at one point (complex).
    tolerance : float, default 1e-6
        Relative to the largest ``|eigenvalue|``.

    Returns
    -------
    str
        ``'stable'``, ``'marginal'`` or ``'unstable'``.

    Examples
    --------
    >>> stability([-1.0, -2.0 + 3.0j, -2.0 - 3.0j])
    'stable'
    >>> stability([1e-15 + 9.1j, 1e-15 - 9.1j, -0.5])
    'marginal'
    >>> stability([0.1, -5.0])
    'unstable'
    """
    lam = np.asarray(eigenvalues, dtype=complex).reshape(-1)
    if not (np.isfinite(tolerance) and tolerance >= 0):
        raise ValueError(f"tolerance must be a finite number >= 0, not {tolerance!r}")
    if len(lam) == 0:
        raise ValueError("no eigenvalues to judge the stability of")
    return _stability(lam, tolerance * np.abs(lam).max())


def _stability(lam: np.ndarray, bound: float) -> str:
    if np.any(lam.real > bound):
        return "unstable"
    return "stable" if np.all(lam.real < -bound) else "marginal"


def plot_eigenvalues(values: ArrayLike,
                     models_or_eigenvalues: Iterable[_HasEigenvalues | ArrayLike],
                     ax: Axes | None = None, parameter: str = "parameter",
                     hide_zeros: bool = True, stable_region: bool = True,
                     tolerance: float = 1e-6) -> Figure | SubFigure:
    """Eigenvalues against a swept parameter: real parts (dots) and imaginary parts (crosses).

    The eigenvalues are drawn as they are, unsorted (sorting modes across a
    sweep is a heuristic that fails near coalescence), the real parts in one
    colour and the positive imaginary parts in another, with the line
    ``Re = 0`` and, optionally, the parameter ranges shaded by
    :func:`stability`: asymptotically stable (grey) and marginally stable
    (hatched: real parts zero to within the tolerance, such as an undamped
    oscillation, whose computed real parts are ±1e-15 at random).

    Parameters
    ----------
    values : array_like
        The parameter values, one per model.
    models_or_eigenvalues : sequence
        One :class:`~multibody.analysis.LinearModel` (its eigenvalues are
        taken) or one array of eigenvalues per value.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure if not given.
    parameter : str, default 'parameter'
        The x-axis label (e.g. ``'speed [m/s]'``).
    hide_zeros : bool, default True
        Leave out eigenvalues within the tolerance of zero (ignorable
        coordinates, such as a bicycle's position and heading).
    stable_region : bool, default True
        Shade between neighbouring values of the same class (stable or
        marginal), judged on the drawn eigenvalues: with ``hide_zeros``, the
        hidden zero eigenvalues do not count, so a shaded range is stable
        apart from its ignorable coordinates.
    tolerance : float, default 1e-6
        Relative to the largest ``|eigenvalue|`` at each value: an
        eigenvalue (for ``hide_zeros``) or a real part within it of zero
        counts as zero.

    Returns
    -------
    matplotlib.figure.Figure
        The figure of ``ax`` (a SubFigure when ``ax`` is in one).

    Examples
    --------
    >>> import numpy as np
    >>> k = np.linspace(0.0, 2.0, 5)
    >>> fig = plot_eigenvalues(k, [np.roots([1.0, 1.0, kk]) for kk in k], parameter='k')
    >>> fig.axes[0].get_xlabel()
    'k'
    """
    import matplotlib.pyplot as plt

    values = np.asarray(values, dtype=float)
    items = list(models_or_eigenvalues)
    if values.ndim != 1 or len(items) != len(values):
        raise ValueError(f"give one model or eigenvalue array per value: {len(values)} "
                         f"values, {len(items)} items")
    if not (np.isfinite(tolerance) and tolerance >= 0):
        raise ValueError(f"tolerance must be a finite number >= 0, not {tolerance!r}")
    eigenvalues = [np.asarray(item.eigenvalues() if hasattr(item, "eigenvalues") else item,
                              dtype=complex).reshape(-1) for item in items]
    for v, lam in zip(values, eigenvalues):
        if not (np.isfinite(v) and np.all(np.isfinite(lam))):
            raise ValueError(f"the eigenvalues at {parameter} = {v:g} are not all finite: "
                             f"{lam}")
    if ax is None:
        _, ax = plt.subplots()
    xs_re, ys_re, xs_im, ys_im = [], [], [], []
    classes = []
    for v, lam in zip(values, eigenvalues):
        # the bound is relative to every eigenvalue there, the hidden zeros too
        bound = tolerance * np.abs(lam).max() if len(lam) else 0.0
        if hide_zeros:
            lam = lam[np.abs(lam) > bound]
        xs_re += [v] * len(lam)
        ys_re += list(lam.real)
        positive = lam[lam.imag > 0]
        xs_im += [v] * len(positive)
        ys_im += list(positive.imag)
        classes.append(_stability(lam, bound) if len(lam) else None)
    ax.plot(xs_re, ys_re, "o", markersize=3, color="C0", label="real part")
    ax.plot(xs_im, ys_im, "x", markersize=4, color="C1", label="imaginary part")
    ax.axhline(0.0, color="0.4", linewidth=0.8)
    if stable_region and len(values) > 1:
        # per distinct value: a class only if every model there has it
        distinct = np.unique(values)
        at = []
        for d in distinct:
            here = {c for v, c in zip(values, classes) if v == d}
            at.append(here.pop() if len(here) == 1 else None)
        labelled = set()
        for i in range(len(distinct) - 1):
            kind = at[i]
            if kind is not None and kind in _SHADES and kind == at[i + 1]:
                shade = dict(_SHADES[kind])
                if kind in labelled:
                    shade["label"] = "_nolegend_"
                labelled.add(kind)
                ax.axvspan(distinct[i], distinct[i + 1], zorder=0, linewidth=0,
                           gid=kind, **shade)
    ax.set_xlabel(parameter)
    ax.set_ylabel("Eigenvalue components [1/s]")
    ax.legend()
    return ax.figure
