"""Scene: visualization frames, a trajectory, and the ways to show them.

A :class:`Scene` evaluates, in Python, the 4x4 transform of every
:class:`~multibody.viz.visualization_frame.VisualizationFrame` at every output
time of a simulation, and writes them with the shapes into one self-contained
HTML page (see :mod:`multibody.viz.page`) that animates them offline.

Examples
--------
>>> import numpy as np, sympy.physics.mechanics as me
>>> from multibody.viz import Scene
>>> from multibody.viz.shapes import Sphere
>>> from multibody.viz.visualization_frame import VisualizationFrame
>>> q = me.dynamicsymbols('q')
>>> N = me.ReferenceFrame('N'); A = N.orientnew('A', 'Axis', (q, N.z))
>>> O = me.Point('O'); P = O.locatenew('P', -A.y)
>>> times = np.linspace(0, 1, 3)
>>> scene = Scene(N, O, VisualizationFrame('bob', A, P, Sphere(0.1)), times=times,
...               states_symbols=[q], states_trajectories=np.c_[times])
>>> np.round(scene.matrices()['bob'][1][:3, 3], 3)    # where the bob is at t = 0.5
array([ 0.479, -0.878,  0.   ])
>>> '<canvas' in scene.to_html()
True
"""

from __future__ import annotations

import math
import numbers
import os
import sys
import tempfile
import webbrowser
from collections.abc import Callable, Iterable, Mapping, Sequence
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me
from sympy.core.function import AppliedUndef

from . import page
from .shapes import ShapeError
from .visualization_frame import VisualizationError, VisualizationFrame, position_from

__all__ = ["Scene"]

_T = me.dynamicsymbols._t
_PLOT_COLORS = ["#4e9af1", "#f28e2b", "#59c36a", "#e15759", "#b07aa1", "#edc948",
                "#76b7b2", "#ff9da7"]
_TRAIL_COLORS = ["#ffd166", "#06d6a0", "#ef476f", "#118ab2", "#f78c6b", "#83d483"]


class Scene:
    """Visualization frames moving in a reference frame, with the motion that moves them.

    Parameters
    ----------
    reference_frame : sympy.physics.vector.ReferenceFrame
        The scene's (world) frame: its x, y, z are the viewer's axes, y up.
    origin : sympy.physics.vector.Point
        The scene's origin.
    *visualization_frames : VisualizationFrame
        The objects to draw; their names must be unique.
    system : multibody.System, optional
        Simulated when the scene is drawn, and again whenever its constants,
        initial conditions, specifieds or times have changed; otherwise the
        trajectory is cached. Numbers, arrays and SymPy expressions are
        compared by value, but callables (and any other object) by identity:
        after changing what a specified function computes without replacing
        it (e.g. a closure over a mutable parameter), call :meth:`invalidate`.
    times, states_symbols, states_trajectories : optional
        Instead of ``system``: the output times ``(n,)``, the state symbols and
        their values ``(n, len(states_symbols))``. They are copied (and the
        copies made read-only): changing the arrays given later changes
        nothing.
    constants : dict, optional
        ``{symbol: value}`` for the constants the frames and shapes use. With
        ``system``, only the constants the system does not have (e.g. a
        radius used only for drawing, ``Sphere(r)``): giving one of the
        system's own constants is an error, since ``system.constants`` is
        what the simulation uses.
    name : str, default 'multibody'
        The page title.

    Raises
    ------
    VisualizationError
        For a duplicate name, a frame or point that is not defined relative
        to ``reference_frame`` and ``origin``, one that depends on symbols
        that are neither states, constants nor time, or a constant that is
        not a finite real number.

    Notes
    -----
    :attr:`visualization_frames` is a tuple and cannot be reassigned: the
    transforms are derived from the frames when the scene is made, so make a
    new Scene to draw other frames.

    Examples
    --------
    The seed's scene (see :func:`multibody.viz.seed_scene.scene`)::

        scene = Scene(N, O, v1, v2, v3, v4, system=sys)
        scene.display_jupyter(axes_arrow_length=1.0)
    """

    def __init__(self, reference_frame: me.ReferenceFrame, origin: me.Point,
                 *visualization_frames: VisualizationFrame, system=None,
                 times=None, states_symbols: Sequence | None = None,
                 states_trajectories=None, constants: Mapping | None = None,
                 name: str = "multibody"):
        if not isinstance(reference_frame, me.ReferenceFrame):
            raise VisualizationError(f"the scene's frame must be a ReferenceFrame, "
                                     f"not {reference_frame!r}")
        if not isinstance(origin, me.Point):
            raise VisualizationError(f"the scene's origin must be a Point, not {origin!r}")
        self.reference_frame = reference_frame
        self.origin = origin
        self.name = name
        frames = list(visualization_frames)
        for item in frames:
            if not isinstance(item, VisualizationFrame):
                raise VisualizationError(f"{item!r} is not a VisualizationFrame")
        seen: set[str] = set()
        for item in frames:
            if item.name in seen:
                raise VisualizationError(f"two visualization frames are named {item.name!r}: "
                                         "each needs a unique name")
            seen.add(item.name)
        if not frames:
            raise VisualizationError("a Scene needs at least one VisualizationFrame")
        self._visualization_frames = tuple(frames)

        direct = (times, states_symbols, states_trajectories)
        if system is not None and any(x is not None for x in direct):
            raise VisualizationError("give either system= or times=, states_symbols=, "
                                     "states_trajectories=, not both")
        self._system = system
        self._drawing_constants = _checked_constants(constants or {})
        if system is None:
            if any(x is None for x in direct):
                raise VisualizationError("a Scene needs system=, or all of times=, "
                                         "states_symbols= and states_trajectories=")
            self._data = (*_checked_data(times, states_symbols, states_trajectories),
                          self._drawing_constants)
            self._states = list(self._data[2])
            self._constant_symbols = set(self._drawing_constants)
        else:
            for attribute in ("states", "constants", "integrate", "times"):
                if not hasattr(system, attribute):
                    raise VisualizationError(f"system= must be a multibody.System, "
                                             f"not {system!r}")
            self._data = None
            self._states = list(system.states)
            own = set(getattr(system, "constants_symbols", ())) | set(system.constants)
            self._check_drawing_constants(own)
            self._constant_symbols = own | set(self._drawing_constants)
        self._cache_key: Any = None
        self._generation = 0           # counts trajectories: what the transforms cache is of
        self._matrices_cache: tuple[int, np.ndarray] | None = None
        self._expressions = {item.name: item.transform(reference_frame, origin)
                             for item in frames}
        for item in frames:
            self._check_symbols(self._expressions[item.name],
                                f"VisualizationFrame {item.name!r}")
            self._check_shape(item)
        self._transforms: Callable[[], np.ndarray] | None = None   # compiled when drawn

    @property
    def system(self):
        """The System simulated for the animation, or None when the data were given."""
        return self._system

    @property
    def visualization_frames(self) -> tuple[VisualizationFrame, ...]:
        """The objects drawn, in order (read-only: make a new Scene for others)."""
        return self._visualization_frames

    def invalidate(self) -> None:
        """Simulate again the next time the scene is drawn, whatever the cache says.

        The cache compares callables by identity, so use this after changing
        what a specified function returns without replacing the function
        (e.g. one that reads a mutable parameter). Without ``system`` it does
        nothing: the data given are all there is.
        """
        self._cache_key = None
        self._matrices_cache = None

    # -- the motion ---------------------------------------------------------------------

    def _check_drawing_constants(self, system_constants) -> None:
        # Two values for one symbol would let the drawing and the simulation disagree.
        shared = sorted(map(str, set(system_constants) & set(self._drawing_constants)))
        if shared:
            raise VisualizationError(
                f"constants= gives {', '.join(shared)}, which the system has: set "
                "system.constants instead (constants= is for symbols only the drawing uses)")

    def _check_symbols(self, expr, what: str) -> None:
        states = set(self._states)
        derivatives = sorted(map(str, expr.atoms(sm.Derivative)))
        if derivatives:
            raise VisualizationError(f"{what} depends on {', '.join(derivatives)}: "
                                     "the scene can use the states, constants and time only")
        unknown = sorted(map(str, {f for f in expr.atoms(AppliedUndef) if f not in states}))
        if unknown:
            raise VisualizationError(
                f"{what} depends on {', '.join(unknown)}, which the system's states do not "
                f"determine (the states are: {', '.join(map(str, self._states))})")
        symbols = expr.free_symbols - {_T} - self._constant_symbols
        if symbols:
            raise VisualizationError(
                f"{what} depends on {', '.join(sorted(map(str, symbols)))}, which is not a "
                f"constant of the system{_CONSTANTS_HINT}")

    def _check_shape(self, item: VisualizationFrame) -> None:
        symbols = item.shape.free_symbols - self._constant_symbols
        if symbols:
            raise VisualizationError(
                f"the shape of VisualizationFrame {item.name!r} depends on "
                f"{', '.join(sorted(map(str, symbols)))}, which is not a constant of the "
                f"system{_CONSTANTS_HINT}")

    def trajectory(self) -> tuple[np.ndarray, np.ndarray, list, dict]:
        """``(times, states, state_symbols, constants)`` of the motion to show.

        With a ``system``, it is integrated the first time and again only when
        its inputs (constants, initial conditions, specifieds, times) changed.
        """
        if self.system is None:
            times, states, symbols, constants = self._data
            return times, states, list(symbols), dict(constants)
        key = _system_key(self.system)
        if self._cache_key is None or key != self._cache_key:
            self._check_drawing_constants(self.system.constants)
            states = _read_only(np.array(self.system.integrate(), dtype=float))
            constants = {**self._drawing_constants,
                         **_checked_constants(self.system.constants)}
            self._trajectory = (_read_only(np.array(self.system.times, dtype=float)), states,
                                list(self.system.states), constants)
            self._cache_key = key
            self._generation += 1
            self._matrices_cache = None
        times, states, symbols, constants = self._trajectory
        return times, states, list(symbols), dict(constants)

    def _numeric(self, exprs: Sequence) -> Callable[[], np.ndarray]:
        """A function of no arguments: ``exprs`` at every output time, shape ``(n, len(exprs))``.

        The expressions (of the states, the constants and time) are compiled
        once, here; each call evaluates them on the current :meth:`trajectory`.
        """
        states = list(self._states)
        constants = sorted(self._constant_symbols, key=sm.default_sort_key)
        dummies = {s: sm.Dummy(f"x{i}") for i, s in enumerate(states)}
        dummies.update({c: sm.Dummy(f"p{i}") for i, c in enumerate(constants)})
        time = sm.Dummy("t")
        dummies[_T] = time
        function = sm.lambdify([time, [dummies[s] for s in states],
                                [dummies[c] for c in constants]],
                               [sm.sympify(e).xreplace(dummies) for e in exprs],
                               modules="numpy", cse=True)

        def evaluate() -> np.ndarray:
            times, values, symbols, constant_values = self.trajectory()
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

    def matrices(self) -> dict[str, np.ndarray]:
        """Every object's 4x4 local-to-world transform at every output time.

        Returns
        -------
        dict
            ``{name: array of shape (len(times), 4, 4)}``, in float64.
        """
        flat = self._flat_transforms()
        n, k = flat.shape[:2]
        out = {}
        for j, item in enumerate(self.visualization_frames):
            m = np.zeros((n, 4, 4))
            m[:, :3, :] = flat[:, j, :].reshape(n, 4, 3).transpose(0, 2, 1)
            m[:, 3, 3] = 1.0
            out[item.name] = m
        return out

    def _flat_transforms(self) -> np.ndarray:
        """Shape ``(n, objects, 12)``: each object's 3x4 ``[R | p]`` column-major."""
        times = self.trajectory()[0]
        if self._matrices_cache is not None and self._matrices_cache[0] == self._generation:
            return self._matrices_cache[1]
        if self._transforms is None:
            rows = []
            for item in self.visualization_frames:
                m = self._expressions[item.name]
                # column-major, without the constant last row: R's columns, then p
                rows.extend(m[r, c] for c in range(4) for r in range(3))
            self._transforms = self._numeric(rows)
        n = len(times)
        flat = self._transforms().reshape(n, len(self.visualization_frames), 12)
        if not np.all(np.isfinite(flat)):
            bad = np.argwhere(~np.isfinite(flat))[0]
            raise VisualizationError(
                f"the transform of {self.visualization_frames[bad[1]].name!r} is not finite "
                f"at t = {times[bad[0]]:g}")
        self._matrices_cache = (self._generation, _read_only(flat))
        return flat

    def point_positions(self, point: me.Point) -> np.ndarray:
        """The position of ``point`` from the origin, in the scene frame, at every output time.

        Returns
        -------
        numpy.ndarray
            Shape ``(len(times), 3)``.
        """
        expr = position_from(point, self.reference_frame, self.origin, f"point {point}")
        self._check_symbols(expr, f"point {point}")
        return self._numeric(list(expr))()

    # -- the page -----------------------------------------------------------------------

    def page_data(self, axes_arrow_length: float | None = None,
                  trails: Iterable = (), plot: Iterable | None = None,
                  autoplay: bool = True) -> dict:
        """The JSON the viewer page reads (see :func:`multibody.viz.page.render`)."""
        times, states, symbols, constants = self.trajectory()
        flat = self._flat_transforms()
        try:
            objects = [{**item.shape.spec(constants), "name": item.name}
                       for item in self.visualization_frames]
            radii = np.array([item.shape.bounding_radius(constants)
                              for item in self.visualization_frames])
        except ShapeError as error:
            raise VisualizationError(str(error)) from error
        if axes_arrow_length is not None:
            axes_arrow_length = _positive(axes_arrow_length, "axes_arrow_length")
        names = [item.name for item in self.visualization_frames]
        trail_data = []
        for i, which in enumerate(trails):
            trail = {"color": _TRAIL_COLORS[i % len(_TRAIL_COLORS)]}
            if isinstance(which, me.Point):
                trail["name"] = which.name
                trail["positions"] = page.b64(self.point_positions(which).astype("<f4"))
            elif which in names:
                trail.update(name=which, object=names.index(which))
            else:
                raise VisualizationError(f"trails: {which!r} is neither a Point nor one of the "
                                         f"scene's objects ({', '.join(names)})")
            trail_data.append(trail)
        if plot is None:
            coordinates = list(getattr(self.system, "coordinates", [])) or list(symbols)
            plot = coordinates[:6]
        series = []
        for i, which in enumerate(plot):
            column = _state_index(which, symbols)
            series.append({"name": _plain_name(symbols[column]),
                           "color": _PLOT_COLORS[i % len(_PLOT_COLORS)],
                           "values": page.b64(states[:, column].astype("<f4"))})
        return {
            "title": self.name,
            "times": page.b64(times.astype("<f8")),
            "objects": objects,
            "transforms": page.b64(flat.astype("<f4")),
            "axes": axes_arrow_length,
            "trails": trail_data,
            "plot": series,
            "camera": _camera(flat, radii, axes_arrow_length),
            "autoplay": bool(autoplay),
        }

    def to_html(self, axes_arrow_length: float | None = None, trails: Iterable = (),
                plot: Iterable | None = None, autoplay: bool = True) -> str:
        """The viewer: one self-contained HTML page that needs no server and no network.

        Parameters
        ----------
        axes_arrow_length : float, optional
            Draw the scene frame's x (red), y (green), z (blue) axes at the
            origin with arrows this long.
        trails : iterable of str or Point
            Objects (by name) or points whose paths are traced as they move.
        plot : iterable of state symbols or names, optional
            States to plot below the animation, with a cursor at the current
            time; default the coordinates (at most six). ``[]`` for none.
        autoplay : bool, default True
            Start playing when the page opens.

        Returns
        -------
        str
            The page; three.js and all data are inlined.
        """
        data = self.page_data(axes_arrow_length, trails, plot, autoplay)
        return page.render(data)

    def save_html(self, path: str | PathLike, **options) -> Path:
        """Write :meth:`to_html` (with ``options``) to ``path`` and return the path."""
        path = Path(path)
        path.write_text(self.to_html(**options), encoding="utf-8")
        return path

    def display(self, path: str | PathLike | None = None, **options) -> Path:
        """Write the page and open it in the web browser.

        Parameters
        ----------
        path : path-like, optional
            Where to write it; default a new file in the temporary directory.
        **options
            As for :meth:`to_html`.

        Returns
        -------
        pathlib.Path
            The file, which is also printed when no browser can be opened.
        """
        if path is None:
            handle, name = tempfile.mkstemp(prefix=f"{_slug(self.name)}-", suffix=".html")
            os.close(handle)
            path = name
        path = self.save_html(path, **options).resolve()
        opened = False
        try:
            opened = webbrowser.open(path.as_uri())
        except webbrowser.Error:
            opened = False
        if not opened:
            print(f"No web browser could be opened; the animation is in {path}",
                  file=sys.stdout)
        return path

    def display_jupyter(self, axes_arrow_length: float | None = None, height: int = 560,
                        **options) -> None:
        """Show the viewer in a notebook cell (JupyterLab, Notebook 7, VS Code, nbconvert).

        The page goes into an ``<iframe srcdoc=...>``: no widget, extension,
        server or network is needed, and an exported HTML notebook still
        shows it offline. Calling it again after changing the system (e.g.
        ``sys.initial_conditions[q1] = 5.0``) simulates again; after changing
        only what a specified function computes (the same function object),
        call :meth:`invalidate` first.

        Parameters
        ----------
        axes_arrow_length : float, optional
            As for :meth:`to_html`.
        height : int, default 560
            Height of the cell's view in pixels.
        **options
            As for :meth:`to_html`.
        """
        try:
            from IPython.display import HTML, display
        except ImportError as error:
            raise ImportError("display_jupyter needs IPython (it comes with Jupyter); "
                              "without it use scene.save_html(path) or scene.display()") \
                from error
        display(HTML(self.to_iframe(axes_arrow_length=axes_arrow_length, height=height,
                                    **options)))

    def to_iframe(self, height: int = 560, **options) -> str:
        """The page inside an ``<iframe srcdoc>`` element (what :meth:`display_jupyter` shows)."""
        return page.iframe(self.to_html(**options), height=height, title=self.name)

    def __repr__(self) -> str:
        names = ", ".join(item.name for item in self.visualization_frames)
        return f"Scene({self.reference_frame}, {self.origin}, objects: {names})"


_CONSTANTS_HINT = " (give its value with Scene(..., constants={symbol: value}))"


def _positive(value, what: str) -> float:
    """``value`` as a positive finite float, or a VisualizationError that shows it."""
    number = math.nan
    if not isinstance(value, (str, bytes, bool)):    # float('2') and float(True) would pass
        try:
            number = float(value)
        except (TypeError, ValueError):
            pass
    if not (math.isfinite(number) and number > 0):
        raise VisualizationError(f"{what} must be a positive number, not {value!r}")
    return number


def _read_only(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


def _checked_constants(constants: Mapping) -> dict:
    """``{symbol: float}``, or a VisualizationError naming the value that is not a number."""
    if not isinstance(constants, Mapping):
        raise VisualizationError(f"constants must be a dict {{symbol: value}}, "
                                 f"not {constants!r}")
    out = {}
    for key, value in constants.items():
        if isinstance(value, (str, bytes, bool)):
            number = math.nan          # float('1') and float(True) would accept them
        else:
            try:
                number = float(value)
            except (TypeError, ValueError):
                number = math.nan
        if not math.isfinite(number):
            raise VisualizationError(f"constants: the value of {key} must be a finite real "
                                     f"number, not {value!r}")
        out[key] = number
    return out


def _checked_data(times, symbols, trajectories) -> tuple:
    # Copies, read-only: the scene must not change when the caller's arrays do.
    times = np.array(times, dtype=float)
    if times.ndim != 1 or times.size == 0 or not np.all(np.isfinite(times)) \
            or np.any(np.diff(times) <= 0):
        raise VisualizationError("times must be a non-empty, finite, strictly increasing 1-D "
                                 "array")
    symbols = list(symbols)
    states = np.array(trajectories, dtype=float)
    if states.shape != (times.size, len(symbols)):
        raise VisualizationError(f"states_trajectories must have shape (len(times), "
                                 f"len(states_symbols)) = {(times.size, len(symbols))}, "
                                 f"not {states.shape}")
    if len(set(symbols)) != len(symbols):
        raise VisualizationError("states_symbols has a repeated symbol")
    return _read_only(times), _read_only(states), symbols


class _Same:
    """A part of a cache key equal only to the very same object.

    It holds the object, so the object cannot be garbage collected and its
    ``id`` reused by another one (which an ``id()`` in the key would mistake
    for it).
    """

    __slots__ = ("value",)

    def __init__(self, value):
        self.value = value

    def __eq__(self, other) -> bool:
        return isinstance(other, _Same) and other.value is self.value

    def __hash__(self) -> int:
        return id(self.value)


def _freeze(value):
    """``value`` as something compared by value (numbers, arrays, SymPy) or by identity."""
    if isinstance(value, np.generic):
        value = value.item()            # np.float32(2.5) twice is the same constant
    if isinstance(value, np.ndarray):
        return ("array", value.dtype.str, value.shape, value.tobytes())
    if isinstance(value, (numbers.Number, str)) or value is None:
        return value
    if isinstance(value, (list, tuple)):
        return tuple(_freeze(v) for v in value)
    if isinstance(value, sm.Basic):
        return ("sympy", sm.srepr(value))
    return _Same(value)                 # a callable, or anything else: the object itself


def _system_key(system) -> tuple:
    """Everything an integration depends on, to tell whether to integrate again."""
    def items(mapping):
        return tuple(sorted(((sm.srepr(k) if isinstance(k, sm.Basic) else repr(k)),
                             _freeze(v)) for k, v in mapping.items()))
    return (items(system.constants), items(system.initial_conditions),
            items(getattr(system, "specifieds", {})), _freeze(np.asarray(system.times)))


def _state_index(which, symbols) -> int:
    for i, symbol in enumerate(symbols):
        if which == symbol or which == _plain_name(symbol):
            return i
    raise VisualizationError(f"plot: {which!r} is not a state (the states are: "
                             f"{', '.join(_plain_name(s) for s in symbols)})")


def _plain_name(symbol) -> str:
    if isinstance(symbol, AppliedUndef):
        return symbol.func.__name__
    return str(symbol)


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() else "-" for c in text).strip("-") or "scene"


def _camera(flat: np.ndarray, radii: np.ndarray, axes: float | None,
            fov: float = 45.0) -> dict:
    """What the page needs to frame the whole motion: every object, with its size, at every time.

    The camera looks along the axis the motion spans least (y stays up), so a
    planar motion in xy is seen face on, a little from above and the right.
    Python measures the extents of the motion across, along and towards that
    view (``fit``); the page works out from them how far back the camera has
    to be for its actual aspect ratio (viewer.js ``home()``), and nothing else
    does.
    """
    points = flat[:, :, 9:12].reshape(-1, 3)                       # object centres
    sizes = np.tile(radii, flat.shape[0])
    if axes:
        points = np.vstack([points, np.zeros((1, 3)), np.eye(3) * axes])
        sizes = np.concatenate([sizes, np.full(4, 0.1 * axes)])
    extent = (points + sizes[:, None]).max(axis=0) - (points - sizes[:, None]).min(axis=0)
    direction = np.array([0.3, 0.25, 1.0]) if extent[2] <= extent[0] \
        else np.array([1.0, 0.25, 0.3])
    direction /= np.linalg.norm(direction)
    right = np.cross([0.0, 1.0, 0.0], direction)
    right /= np.linalg.norm(right)
    up = np.cross(direction, right)
    across, along, depth = points @ right, points @ up, points @ direction
    # centre the view on the middle of what is seen
    mid_across = ((across + sizes).max() + (across - sizes).min()) / 2
    mid_along = ((along + sizes).max() + (along - sizes).min()) / 2
    mid_depth = ((depth + sizes).max() + (depth - sizes).min()) / 2
    target = mid_across * right + mid_along * up + mid_depth * direction
    half_across = (np.abs(across - mid_across) + sizes).max()
    half_along = (np.abs(along - mid_along) + sizes).max()
    front = ((depth - mid_depth) + sizes).max()
    return {"target": target.tolist(), "up": [0.0, 1.0, 0.0], "fov": fov,
            "fit": {"direction": direction.tolist(), "halfAlong": float(half_along),
                    "halfAcross": float(half_across), "front": float(front), "margin": 1.08}}
