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
import warnings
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
from . import live as live_code
from .camera import OrthoGraphicCamera, PerspectiveCamera
from .light import PointLight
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
        The scene's (world) frame: its x, y, z are the viewer's axes (its y
        up unless ``up`` says otherwise).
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
    cameras : sequence of PerspectiveCamera or OrthoGraphicCamera, optional
        Views riding on frames and points (:mod:`multibody.viz.camera`); the
        first is the page's initial view.
    lights : sequence of PointLight, optional
        Lights on frames and points (:mod:`multibody.viz.light`), instead of
        the page's default lamp.
    up : sympy.physics.vector.Vector, optional
        The direction that is up on the screen, a constant vector of
        ``reference_frame`` (``N.z`` for a z-up model); default ``N.y``.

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
                 name: str = "multibody", cameras: Sequence = (), lights: Sequence = (),
                 up=None):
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
        self.cameras = list(cameras or ())
        self.lights = list(lights or ())
        taken = set(seen)
        for kind, items, allowed in (("cameras", self.cameras,
                                      (PerspectiveCamera, OrthoGraphicCamera)),
                                     ("lights", self.lights, (PointLight,))):
            for item in items:
                if not isinstance(item, allowed):
                    raise VisualizationError(
                        f"{kind}: {item!r} is not a "
                        + " or ".join(cls.__name__ for cls in allowed))
                if kind == "cameras":
                    if item.name in taken:
                        raise VisualizationError(f"cameras: the name {item.name!r} is taken "
                                                 "(each camera needs a name of its own)")
                    taken.add(item.name)
                self._check_symbols(item.transform(reference_frame, origin),
                                    f"{type(item).__name__} {item.name!r}")
        self._up = _up_rotation(reference_frame, up)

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
            # integrate() returns an array of its own (the results keep a copy): not copied again
            states = _read_only(np.asarray(self.system.integrate(), dtype=float))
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
                  autoplay: bool = True, live: bool = False,
                  controls: Mapping | None = None, max_frames: int = 3000,
                  view: str | None = None) -> dict:
        """The JSON the viewer page reads, and its JavaScript (``'code'``; see :func:`page.render`).

        Options as for :meth:`to_html`.
        """
        max_frames = _frame_limit(max_frames)
        if axes_arrow_length is not None:
            axes_arrow_length = _positive(axes_arrow_length, "axes_arrow_length")
        times, states, symbols, constants = self.trajectory()
        try:
            objects = [{**item.shape.spec(constants), "name": item.name}
                       for item in self.visualization_frames]
            radii = [item.shape.bounding_radius(constants) for item in self.visualization_frames]
        except ShapeError as error:
            raise VisualizationError(str(error)) from error
        names = [item.name for item in self.visualization_frames]

        # What the page computes the poses from: every object's [R | p] (12 numbers,
        # column-major), every camera's, every light's position, every trail point's.
        exprs: list = []
        for item in self.visualization_frames:
            m = self._expressions[item.name]
            exprs.extend(m[r, c] for c in range(4) for r in range(3))
        camera_specs = []
        for camera in self.cameras:
            camera_specs.append({**camera.spec(), "offset": len(exprs)})
            m = camera.transform(self.reference_frame, self.origin)
            exprs.extend(m[r, c] for c in range(4) for r in range(3))
        light_specs = []
        for light in self.lights:
            light_specs.append({**light.spec(), "offset": len(exprs)})
            exprs.extend(position_from(light.origin, self.reference_frame, self.origin,
                                       f"PointLight {light.name!r}"))
        trail_data = []
        for i, which in enumerate(trails):
            trail = {"color": _TRAIL_COLORS[i % len(_TRAIL_COLORS)]}
            if isinstance(which, me.Point):
                expr = position_from(which, self.reference_frame, self.origin,
                                     f"point {which}")
                self._check_symbols(expr, f"point {which}")
                trail.update(name=which.name, offset=len(exprs))
                exprs.extend(expr)
            elif which in names:
                trail.update(name=which, offset=12 * names.index(which) + 9)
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
            series.append({"name": _plain_name(symbols[column]), "column": column,
                           "color": _PLOT_COLORS[i % len(_PLOT_COLORS)]})

        rule, names_js, p_values = self._plain_rule(constants)
        try:
            poses = live_code.poses_source([sm.sympify(e).xreplace(rule) for e in exprs],
                                           names_js)
        except live_code.JSPrintError as error:
            raise VisualizationError(f"the page cannot compute the poses: {error}") from None

        live_data, dynamics, shape_args = None, "", ""
        if live:
            live_data, dynamics = self._live(controls)
            if live_data.get("available"):
                shape_args = self._shape_args(objects, rule, names_js)
        elif controls:
            raise VisualizationError("controls= gives slider ranges for a live page: "
                                     "add live=True")

        # At most max_frames of the output times go into the page: the page
        # interpolates between them (a cubic spline), so that is what it stores.
        total = len(times)
        keep = np.arange(total)
        if total > max_frames:
            keep = np.unique(np.round(np.linspace(0, total - 1, max_frames)).astype(int))
        code = "\n".join([
            live_code.runtime_source(),
            "var multibodyModel = (function () {\n'use strict';",
            poses, shape_args or "function shapeArgs(p, out) {}\n",
            dynamics or "const model = null;\n",
            f"return {{poses, shapeArgs, dynamics: model, nPoses: {len(exprs)}}};",
            "})();"])
        return {
            "title": self.name,
            "times": page.b64(np.ascontiguousarray(times[keep]).astype("<f8")),
            "states": page.b64(np.ascontiguousarray(states[keep]).astype("<f8")),
            "nStates": len(symbols),
            "stateNames": [_plain_name(s) for s in symbols],
            "thinned": None if len(keep) == total else {"shown": int(len(keep)),
                                                       "total": int(total)},
            "p": p_values,
            "objects": objects,
            "radii": radii,
            "axes": axes_arrow_length,
            "trails": trail_data,
            "plot": series,
            "cameras": camera_specs,
            "lights": light_specs,
            "up": self._up,
            "view": _checked_view(view, names, [c.name for c in self.cameras]),
            "autoplay": bool(autoplay),
            "live": live_data,
            "code": code,
        }

    def _plain_rule(self, constants: dict) -> tuple[dict, dict, list]:
        """How the page's expressions name things: an ``xreplace`` rule to plain symbols, the
        JavaScript of each plain symbol, and the values of the parameter vector ``p``.

        With a system, ``p`` is the parameter vector of its generated code
        (what a live page's sliders change; the numbers taken out of input
        expressions included); the constants only the drawing uses are
        numbers in the code.
        """
        rule = {s: sm.Float(v) for s, v in self._drawing_constants.items()}
        if self.system is not None:
            # The equations with every constant the generated code takes (also the
            # numbers of the input expressions), and their values.
            _, eom, p, _ = self.system._start_plan()
            plain = eom.plain_symbols
            rule.update(zip(eom.states, plain["x"]))
            rule.update(zip(eom.constants, plain["p"]))
            rule[eom.time] = plain["t"]
            return rule, live_code.plain_names(eom), [float(v) for v in p]
        xs = sm.symbols(f"x_0:{len(self._states)}", real=True)
        t = sm.Symbol("t", real=True)
        rule.update(zip(self._states, xs))
        rule[_T] = t
        names = {x: f"x[{i}]" for i, x in enumerate(xs)}
        names[t] = "t"
        return rule, names, []

    def _live(self, controls: Mapping | None) -> tuple[dict, str]:
        """The live part of the page: ``({available, ...}, JavaScript of the equations)``."""
        if self.system is None:
            raise VisualizationError("live=True needs a Scene made with system=: the page "
                                     "re-simulates the system's equations")
        try:
            source, spec = live_code.live_spec(self.system, controls)
        except live_code.LiveUnavailable as error:
            warnings.warn(f"multibody: the live page cannot re-simulate: {error}",
                          RuntimeWarning, stacklevel=4)
            return {"available": False, "reason": str(error)}, ""
        return {"available": True, **spec}, source

    def _shape_args(self, objects: list, rule: dict, names: dict) -> str:
        """``shapeArgs(p, out)``: the geometry arguments of shapes sized by system constants."""
        own = set(self.system.constants_symbols)
        targets, exprs = [], []
        for spec, item in zip(objects, self.visualization_frames):
            shape = item.shape
            if not (shape.free_symbols & own) or shape.geometry in ("BufferGeometry",
                                                                     "TubeGeometry"):
                continue
            args = shape._args({key: sm.sympify(getattr(shape, key))
                                for key in shape.dimensions})
            spec["liveArgs"] = [len(exprs), len(args)]
            for value in args:
                targets.append(f"out[{len(exprs)}]")
                exprs.append(sm.sympify(value).xreplace(rule))
        if not exprs:
            return ""
        return live_code.js_function("shapeArgs", "p, out", targets, exprs, names, "s")

    def to_html(self, axes_arrow_length: float | None = None, trails: Iterable = (),
                plot: Iterable | None = None, autoplay: bool = True, live: bool = False,
                controls: Mapping | None = None, max_frames: int = 3000,
                view: str | None = None) -> str:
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
        live : bool, default False
            Carry the equations of motion as JavaScript, with a slider and a
            number box for every constant and initial condition: moving one
            re-simulates the whole span in the browser (needs ``system=``).
            If an input is a Python function that cannot be traced, the page
            says so and shows the Python result only (and a warning is
            issued here).
        controls : dict, optional
            With ``live``: slider ranges ``{symbol or name: (min, max)}`` in
            the model's units (radians for angles), e.g. ``{k: (20, 120)}``.
        max_frames : int, default 3000
            At most this many output times go into the page (evenly spaced
            ones when there are more; the page says so); it interpolates
            between them.
        view : str, optional
            The initial view: ``'fit'`` (the whole motion), ``'follow'`` (the
            mechanism, as it travels), ``'follow:NAME'`` (one object), or a
            camera's name. Default: the first camera given, else ``'fit'``,
            or ``'follow'`` when the mechanism travels far compared to its size.

        Returns
        -------
        str
            The page; three.js and all data are inlined.
        """
        data = self.page_data(axes_arrow_length, trails, plot, autoplay, live, controls,
                              max_frames, view)
        return page.render(data)

    def save_html(self, path: str | PathLike, **options) -> Path:
        """Write :meth:`to_html` (with ``options``) to ``path`` and return the path."""
        path = Path(path)
        path.write_text(self.to_html(**options), encoding="utf-8")
        return path

    def save_video(self, path: str | PathLike, fps: float = 30, speed: float = 1.0,
                   size: tuple[int, int] = (1280, 720), **options) -> Path:
        """Write the animation to an MP4 (H.264) or GIF file, frame by frame from the page.

        See :func:`multibody.viz.video.save_video`: the page in headless
        Chromium, ``renderAt(t)`` and a screenshot per frame. Needs
        ``pip install 'multibody[video]'`` and a Chromium
        (:class:`~multibody.viz.video.VideoUnavailable` says so otherwise).

        Parameters
        ----------
        path : path-like
            ``.mp4`` or ``.gif``.
        fps : float, default 30
            Frames per second of video.
        speed : float, default 1.0
            Seconds of simulation per second of video.
        size : (int, int), default (1280, 720)
            Pixels.
        **options
            As for :meth:`to_html` (``axes_arrow_length``, ``trails``, ``view``...).
        """
        from .video import save_video

        return save_video(self, path, fps=fps, speed=speed, size=size, **options)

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


def _frame_limit(value) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 2:
        raise VisualizationError(f"max_frames must be a whole number of at least 2, "
                                 f"not {value!r}")
    return int(value)


def _checked_view(view, names: list, cameras: list) -> str | None:
    """``view`` if the page can show it (see :meth:`Scene.to_html`), else a VisualizationError."""
    if view is None:
        return cameras[0] if cameras else None
    choices = ["fit", "follow", *[f"follow:{n}" for n in names], *cameras]
    if view not in choices:
        raise VisualizationError(f"view {view!r} is not one of: {', '.join(choices)}")
    return view


def _up_rotation(frame: me.ReferenceFrame, up) -> list:
    """The rotation (16 numbers, column-major) that turns ``up`` to the page's up, +y.

    The smallest rotation doing so; ``up`` must be a constant, non-zero vector
    of ``frame``.
    """
    if up is None:
        return np.eye(4).ravel().tolist()
    if not isinstance(up, me.Vector):
        raise VisualizationError(f"up must be a vector of the scene's frame, e.g. {frame}.z, "
                                 f"not {up!r}")
    try:
        components = [float(c) for c in up.to_matrix(frame)]
    except (TypeError, ValueError):
        raise VisualizationError(f"up must be a constant vector of the scene's frame {frame}, "
                                 f"not {up}") from None
    u = np.array(components)
    if not (np.all(np.isfinite(u)) and np.linalg.norm(u) > 0):
        raise VisualizationError(f"up must be a non-zero vector, not {up}")
    u /= np.linalg.norm(u)
    y = np.array([0.0, 1.0, 0.0])
    axis = np.cross(u, y)
    s, c = np.linalg.norm(axis), float(u @ y)
    if s < 1e-12:
        rotation = np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])   # half a turn about x
    else:
        k = axis / s
        kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        rotation = np.eye(3) + s * kx + (1 - c) * kx @ kx                 # Rodrigues
    m = np.eye(4)
    m[:3, :3] = rotation
    return m.T.ravel().tolist()        # column-major, as three.js Matrix4.elements
