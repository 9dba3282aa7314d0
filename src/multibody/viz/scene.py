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

import datetime
import json
import math
import numbers
import os
import shutil
import sys
import tempfile
import warnings
import webbrowser
from collections.abc import Callable, Iterable, Mapping, Sequence
from os import PathLike
from pathlib import Path
from types import MappingProxyType, SimpleNamespace
from typing import Any

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me
from sympy.core.function import AppliedUndef

from .. import atomic
from . import page
from .errors import VisualizationTypeError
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

    Everything but the frame and origin may be given now or set later, as in
    PyDy (``scene = Scene(N, O)``, then ``scene.visualization_frames = [...]``,
    ``scene.system = sys``); what is given is checked when it is set, and
    the whole when the scene is drawn.

    Parameters
    ----------
    reference_frame : sympy.physics.vector.ReferenceFrame
        The scene's (world) frame: its x, y, z are the viewer's axes (its y
        up unless ``up`` says otherwise).
    origin : sympy.physics.vector.Point
        The scene's origin.
    *visualization_frames : VisualizationFrame (or lists of them)
        The objects to draw; their names must be unique.
    name : str, default 'unnamed'
        The scene's name; the page's title (``multibody`` for an unnamed one).
    cameras : list of PerspectiveCamera or OrthoGraphicCamera, optional
        Views riding on frames and points (:mod:`multibody.viz.camera`); the
        first is the page's initial view. Default: PyDy's ``DefaultCamera``, 10
        along the frame's z, which on the page stands for the page's own
        views (the whole motion, or following it).
    lights : list of PointLight, optional
        Lights on frames and points (:mod:`multibody.viz.light`), instead of
        the page's lamp. Default: PyDy's ``DefaultLight`` (where the default
        camera is), which on the page is the page's own lamp.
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
    frames_per_second : float, default 30
        The frame rate of :meth:`save_video` (by default) and of PyDy's JSON
        files.
    up : sympy.physics.vector.Vector, optional
        The direction that is up on the screen, a constant vector of
        ``reference_frame`` (``N.z`` for a z-up model); default ``N.y``.

    Raises
    ------
    VisualizationError
        For a duplicate name, a frame or point that is not defined relative
        to ``reference_frame`` and ``origin``, one that depends on symbols
        that are neither states, constants nor time, a constant that is not a
        finite real number, or ``system`` together with given trajectories
        (a ``ValueError``, as in PyDy; a wrong type is also a ``TypeError``).

    Examples
    --------
    The seed's scene (see :func:`multibody.viz.seed_scene.scene`)::

        scene = Scene(N, O, v1, v2, v3, v4, system=sys)
        scene.display_jupyter(axes_arrow_length=1.0)
    """

    #: Where :meth:`create_static_html` writes the page and PyDy's JSON files (PyDy's name).
    pydy_directory = "pydy-resources"

    def __init__(self, reference_frame: me.ReferenceFrame, origin: me.Point,
                 *visualization_frames: VisualizationFrame, name: str = "unnamed",
                 cameras: Sequence | None = None, lights: Sequence | None = None,
                 system=None, times=None, constants: Mapping | None = None,
                 states_symbols: Sequence | None = None, states_trajectories=None,
                 frames_per_second: float = 30, up=None):
        self._system = None
        self._times = self._states_symbols = self._states_trajectories = None
        self._constants: dict | None = None
        self._cache_key: Any = None
        self._generation = 0           # counts changes of the motion: what caches are of
        self._matrices_cache: tuple | None = None
        self._expressions_cache: dict = {}
        self._page_numeric = None      # (key, the page's poses as NumPy), for _check_finite
        self._compiled: tuple | None = None
        self.reference_frame = reference_frame
        self.origin = origin
        self.visualization_frames = list(visualization_frames)
        # PyDy's defaults; on the page they are its own views and lamp (see page_data)
        at = origin.locatenew("p_camera", 10 * reference_frame.z)
        self._default_camera = PerspectiveCamera("DefaultCamera", reference_frame, at)
        self._default_light = PointLight(
            "DefaultLight", reference_frame, origin.locatenew("p_light", 10 * reference_frame.z))
        self.name = name
        self.cameras = [self._default_camera] if cameras is None else cameras
        self.lights = [self._default_light] if lights is None else lights
        direct = (times, states_symbols, states_trajectories)
        if system is not None and any(x is not None for x in direct):
            raise VisualizationError("give either system= or times=, states_symbols=, "
                                     "states_trajectories=, not both")
        self.system = system
        self.times = times
        self.states_symbols = states_symbols
        self.states_trajectories = states_trajectories
        self.constants = constants
        self.frames_per_second = frames_per_second
        self.up = up
        self._model(complete=False)    # what can be checked now is checked now

    # -- what the scene is made of ------------------------------------------------------

    @property
    def reference_frame(self) -> me.ReferenceFrame:
        """The scene's (world) frame; settable."""
        return self._reference_frame

    @reference_frame.setter
    def reference_frame(self, value: me.ReferenceFrame):
        if not isinstance(value, me.ReferenceFrame):
            raise VisualizationTypeError(f"the scene's frame must be a ReferenceFrame, "
                                         f"not {value!r}")
        self._reference_frame = value
        self._changed()

    @property
    def origin(self) -> me.Point:
        """The scene's origin; settable."""
        return self._origin

    @origin.setter
    def origin(self, value: me.Point):
        if not isinstance(value, me.Point):
            raise VisualizationTypeError(f"the scene's origin must be a Point, not {value!r}")
        self._origin = value
        self._changed()

    @property
    def name(self) -> str:
        """The scene's name (``'unnamed'`` unless given); the page's title."""
        return self._name

    @name.setter
    def name(self, value: str):
        if not isinstance(value, str):
            raise VisualizationTypeError(f"the scene's name must be a str, not {value!r}")
        self._name = value

    @property
    def visualization_frames(self) -> list[VisualizationFrame]:
        """The objects drawn, in order: a list, settable (names unique)."""
        return self._visualization_frames

    @visualization_frames.setter
    def visualization_frames(self, value: Iterable):
        frames = _flattened(value)
        _unique_names(frames)
        self._visualization_frames = frames
        self._changed()

    @property
    def cameras(self) -> list:
        """The cameras (:mod:`multibody.viz.camera`), the first the initial view; settable."""
        return self._cameras

    @cameras.setter
    def cameras(self, value: Iterable):
        self._cameras = _items_of(value, "cameras", (PerspectiveCamera, OrthoGraphicCamera))

    @property
    def lights(self) -> list:
        """The lights (:mod:`multibody.viz.light`); settable."""
        return self._lights

    @lights.setter
    def lights(self, value: Iterable):
        self._lights = _items_of(value, "lights", (PointLight,))

    @property
    def frames_per_second(self) -> float:
        """Frames per second of :meth:`save_video` (by default) and PyDy's JSON files."""
        return self._frames_per_second

    @frames_per_second.setter
    def frames_per_second(self, value: float):
        self._frames_per_second = _positive(value, "frames_per_second")

    @property
    def up(self):
        """The vector of the scene's frame that is up on the screen (None: its y)."""
        return self._up_vector

    @up.setter
    def up(self, value):
        _up_rotation(self.reference_frame, value)      # checked now
        self._up_vector = value

    # -- the motion: a system, or given trajectories --------------------------------------

    @property
    def system(self):
        """The System simulated for the animation, or None; settable (see :meth:`clear_trajectories`)."""
        return self._system

    @system.setter
    def system(self, value):
        if value is not None:
            for attribute in ("states", "constants", "integrate", "times"):
                if not hasattr(value, attribute):
                    raise VisualizationTypeError(f"system must be a multibody.System, "
                                                 f"not {value!r}")
            for attribute in ("times", "states_symbols", "states_trajectories"):
                if getattr(self, "_" + attribute) is not None:
                    raise VisualizationError(
                        f"the scene's {attribute} is set, so a system cannot be: a scene shows "
                        "a system or given trajectories (call clear_trajectories() first)")
            if self._constants:
                _no_shared_constants(_system_constant_symbols(value), self._constants)
        self._system = value
        self._cache_key = None
        self._changed()

    @property
    def times(self):
        """The output times: the system's, or those given (a read-only array), or None."""
        return self._system.times if self._system is not None else self._times

    @times.setter
    def times(self, value):
        if value is not None:
            self._not_with_a_system("times", "set system.times")
            value = _checked_times(value)
            if self._states_trajectories is not None \
                    and len(value) != self._states_trajectories.shape[0]:
                raise VisualizationError(
                    f"times has {len(value)} values but states_trajectories "
                    f"{self._states_trajectories.shape[0]} rows")
        self._times = value
        self._changed()

    @property
    def states_symbols(self):
        """The states: the system's, or those given, or None."""
        return self._system.states if self._system is not None else self._states_symbols

    @states_symbols.setter
    def states_symbols(self, value):
        if value is not None:
            self._not_with_a_system("states_symbols", "the system's states are its own")
            value = list(value)
            if len(set(value)) != len(value):
                raise VisualizationError("states_symbols has a repeated symbol")
            if self._states_trajectories is not None \
                    and len(value) != self._states_trajectories.shape[1]:
                raise VisualizationError(
                    f"states_symbols has {len(value)} states but states_trajectories "
                    f"{self._states_trajectories.shape[1]} columns")
        self._states_symbols = value
        self._changed()

    @property
    def states_trajectories(self):
        """The states at the output times: the system's (simulated, cached), or those given."""
        if self._system is not None:
            return self.trajectory()[1]
        return self._states_trajectories

    @states_trajectories.setter
    def states_trajectories(self, value):
        if value is not None:
            self._not_with_a_system("states_trajectories", "the system is simulated")
            try:
                value = np.array(value, dtype=float)
            except (TypeError, ValueError) as error:
                raise VisualizationError(f"states_trajectories must be an array of numbers, "
                                         f"not {value!r}") from error
            rows = None if self._times is None else len(self._times)
            columns = None if self._states_symbols is None else len(self._states_symbols)
            if value.ndim != 2 or rows not in (None, value.shape[0]) \
                    or columns not in (None, value.shape[1]):
                raise VisualizationError(
                    "states_trajectories must have shape (len(times), len(states_symbols)) = "
                    f"{(rows if rows is not None else 'n', columns if columns is not None else 'm')}, "
                    f"not {value.shape}")
            value = _read_only(value)
        self._states_trajectories = value
        self._changed()

    @property
    def constants(self):
        """``{symbol: value}`` of the constants the drawing uses, or None.

        With a system, the system's constants (``system.constants`` itself,
        as in PyDy), and the ones given for the drawing only; with both, a
        read-only view of all of them.
        """
        if self._system is None:
            return self._constants
        if not self._constants:
            return self._system.constants
        return MappingProxyType({**self._system.constants, **self._constants})

    @constants.setter
    def constants(self, value: Mapping | None):
        if value is not None:
            value = _checked_constants(value)
            if self._system is not None:
                _no_shared_constants(_system_constant_symbols(self._system), value)
        self._constants = value
        self._changed()

    def clear_trajectories(self) -> None:
        """Forget the motion: ``system``, ``times``, ``constants``, ``states_symbols`` and
        ``states_trajectories`` become None (so that another kind may be set)."""
        self._system = self._times = self._constants = None
        self._states_symbols = self._states_trajectories = None
        self._cache_key = None
        self._changed()

    def _not_with_a_system(self, attribute: str, hint: str) -> None:
        if self._system is not None:
            raise VisualizationError(
                f"the scene shows a system, so its {attribute} cannot be set ({hint}; or set "
                "scene.system = None first)")

    def _changed(self) -> None:
        self._generation += 1
        self._matrices_cache = None

    def invalidate(self) -> None:
        """Simulate again the next time the scene is drawn, whatever the cache says.

        The cache compares callables by identity, so use this after changing
        what a specified function returns without replacing the function
        (e.g. one that reads a mutable parameter). Without ``system`` it does
        nothing: the data given are all there is.
        """
        self._cache_key = None
        self._changed()

    # -- checks -------------------------------------------------------------------------

    def _model(self, complete: bool = True) -> SimpleNamespace:
        """The scene's symbolic model, checked: states, constant symbols, expressions.

        ``complete``: everything needed to draw must be there (else only what
        is given is checked, as when the scene is made).

        Raises
        ------
        VisualizationError
            Naming what is missing, undefined or not determined.
        """
        frames = self.visualization_frames
        _unique_names(frames)
        system = self._system
        if system is not None:
            states = list(system.states)
            constant_symbols = _system_constant_symbols(system) | set(self._constants or {})
        else:
            states = self._states_symbols
            constant_symbols = None if self._constants is None else set(self._constants)
        if complete:
            if not frames:
                raise VisualizationError("the scene has no VisualizationFrame to draw (give "
                                         "some, or set scene.visualization_frames)")
            self._require_motion()
            if constant_symbols is None:
                constant_symbols = set()
        model = SimpleNamespace(states=states, constants=constant_symbols, expressions={})
        taken = {item.name for item in frames}
        cache: dict = {}               # the transforms of the items there are now
        for item in frames:
            expr = self._expression(item, cache)
            model.expressions[item.name] = expr
            self._check_symbols(model, expr, f"VisualizationFrame {item.name!r}")
            self._check_shape(model, item)
        for item in [*self.cameras, *self.lights]:
            what = f"{type(item).__name__} {item.name!r}"
            if isinstance(item, (PerspectiveCamera, OrthoGraphicCamera)) \
                    and item is not self._default_camera:
                if item.name in taken:
                    raise VisualizationError(f"cameras: the name {item.name!r} is taken "
                                             "(each camera needs a name of its own)")
                taken.add(item.name)
            self._check_symbols(model, self._expression(item, cache), what)
        self._expressions_cache = cache
        return model

    def _expression(self, item, cache: dict) -> sm.Matrix:
        """``item``'s 4x4 transform (symbolic), computed again when what it is made of changed.

        SymPy's frames and points change in place (``orient_axis``,
        ``set_pos``): the key holds their orientations and positions as they
        are now, compared by value, not only which frame and point.
        """
        key = (item.frame, item.origin, self.reference_frame, self.origin,
               _geometry(item.frame, "_dcm_dict"), _geometry(item.origin, "_pos_dict"))
        old = self._expressions_cache.get(item)
        cache[item] = old if old is not None and None not in key and old[0] == key else (
            key, item.transform(self.reference_frame, self.origin))
        return cache[item][1]

    def _check_symbols(self, model, expr, what: str) -> None:
        derivatives = sorted(map(str, expr.atoms(sm.Derivative)))
        if derivatives:
            raise VisualizationError(f"{what} depends on {', '.join(derivatives)}: "
                                     "the scene can use the states, constants and time only")
        if model.states is not None:
            states = set(model.states)
            unknown = sorted(map(str, {f for f in expr.atoms(AppliedUndef)
                                       if f not in states}))
            if unknown:
                raise VisualizationError(
                    f"{what} depends on {', '.join(unknown)}, which the system's states do not "
                    f"determine (the states are: {', '.join(map(str, model.states))})")
        if model.constants is not None:
            symbols = expr.free_symbols - {_T} - model.constants
            if symbols:
                raise VisualizationError(
                    f"{what} depends on {', '.join(sorted(map(str, symbols)))}, which is not a "
                    f"constant of the system{_CONSTANTS_HINT}")

    def _check_shape(self, model, item: VisualizationFrame) -> None:
        if not item.shape.geometry:
            raise VisualizationError(f"VisualizationFrame {item.name!r}: a plain "
                                     f"{type(item.shape).__name__} cannot be drawn: use one of "
                                     "the shapes in multibody.viz.shapes (Cube, Sphere, ...)")
        moving = sorted({str(f) for e in item.shape.size_expressions()
                         for f in e.atoms(AppliedUndef)})
        if moving:                      # free_symbols would call q(t) just t
            raise VisualizationError(
                f"the shape of VisualizationFrame {item.name!r} depends on "
                f"{', '.join(moving)}: a shape's size is fixed (numbers or constants); "
                "motion goes in the VisualizationFrame's frame and point")
        if model.constants is None:
            return
        symbols = item.shape.free_symbols - model.constants
        if symbols:
            raise VisualizationError(
                f"the shape of VisualizationFrame {item.name!r} depends on "
                f"{', '.join(sorted(map(str, symbols)))}, which is not a constant of the "
                f"system{_CONSTANTS_HINT}")

    def _require_motion(self) -> None:
        if self._system is None:
            missing = [a for a in ("times", "states_symbols", "states_trajectories")
                       if getattr(self, "_" + a) is None]
            if missing:
                raise VisualizationError(
                    "the scene has no motion to show: give system=, or times=, "
                    f"states_symbols= and states_trajectories= ({', '.join(missing)} missing)")

    def trajectory(self) -> tuple[np.ndarray, np.ndarray, list, dict]:
        """``(times, states, state_symbols, constants)`` of the motion to show.

        With a ``system``, it is integrated the first time and again only when
        its inputs (constants, initial conditions, specifieds, times) changed.
        """
        self._require_motion()
        drawing = _checked_constants(self._constants or {})
        if self._system is None:
            return (self._times, self._states_trajectories, list(self._states_symbols),
                    drawing)
        system = self._system
        key = _system_key(system)
        if self._cache_key is None or key != self._cache_key:
            _no_shared_constants(system.constants, drawing)
            # integrate() returns an array of its own (the results keep a copy): not copied again
            states = _read_only(np.asarray(system.integrate(), dtype=float))
            self._trajectory = (_read_only(np.array(system.times, dtype=float)), states,
                                list(system.states), _checked_constants(system.constants))
            self._cache_key = key
            self._changed()
        times, states, symbols, constants = self._trajectory
        return times, states, list(symbols), {**drawing, **constants}

    def _numeric(self, model, exprs: Sequence) -> Callable[[], np.ndarray]:
        """A function: ``exprs`` at every output time (or the ``rows`` it is given), shape
        ``(n, len(exprs))``.

        The expressions (of the states, the constants and time) are compiled
        once, here; each call evaluates them on the current :meth:`trajectory`.
        """
        states = list(model.states)
        constants = sorted(model.constants, key=sm.default_sort_key)
        dummies = {s: sm.Dummy(f"x{i}") for i, s in enumerate(states)}
        dummies.update({c: sm.Dummy(f"p{i}") for i, c in enumerate(constants)})
        time = sm.Dummy("t")
        dummies[_T] = time
        function = sm.lambdify([time, [dummies[s] for s in states],
                                [dummies[c] for c in constants]],
                               [sm.sympify(e).xreplace(dummies) for e in exprs],
                               modules="numpy", cse=True)

        def evaluate(rows: np.ndarray | None = None) -> np.ndarray:
            times, values, symbols, constant_values = self.trajectory()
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

    def matrices(self) -> dict[str, np.ndarray]:
        """Every object's 4x4 local-to-world transform at every output time.

        Returns
        -------
        dict
            ``{name: array of shape (len(times), 4, 4)}``, in float64.
        """
        flat = self._flat_transforms()
        n = flat.shape[0]
        out = {}
        for j, item in enumerate(self.visualization_frames):
            m = np.zeros((n, 4, 4))
            m[:, :3, :] = flat[:, j, :].reshape(n, 4, 3).transpose(0, 2, 1)
            m[:, 3, 3] = 1.0
            out[item.name] = m
        return out

    def _flat_transforms(self) -> np.ndarray:
        """Shape ``(n, objects, 12)``: each object's 3x4 ``[R | p]`` column-major."""
        model = self._model()
        times, _, _, constants = self.trajectory()
        frames = self.visualization_frames
        compiled_key = (tuple(model.expressions[item.name] for item in frames),
                        tuple(model.states), frozenset(model.constants))
        if self._compiled is None or self._compiled[0] != compiled_key:
            rows = []
            for item in frames:
                m = model.expressions[item.name]
                # column-major, without the constant last row: R's columns, then p
                rows.extend(m[r, c] for c in range(4) for r in range(3))
            self._compiled = (compiled_key, self._numeric(model, rows))
        # the numbers of this motion, these expressions and these constants' values
        key = (self._generation, self._compiled[1], _freeze(sorted(
            (sm.srepr(k), v) for k, v in constants.items())))
        if self._matrices_cache is not None and self._matrices_cache[0] == key:
            return self._matrices_cache[1]
        n = len(times)
        flat = self._compiled[1]().reshape(n, len(frames), 12)
        if not np.all(np.isfinite(flat)):
            bad = np.argwhere(~np.isfinite(flat))[0]
            raise VisualizationError(
                f"the transform of {frames[bad[1]].name!r} is not finite "
                f"at t = {times[bad[0]]:g}")
        self._matrices_cache = (key, _read_only(flat))
        return flat

    def point_positions(self, point: me.Point) -> np.ndarray:
        """The position of ``point`` from the origin, in the scene frame, at every output time.

        Returns
        -------
        numpy.ndarray
            Shape ``(len(times), 3)``.
        """
        model = self._model()
        expr = position_from(point, self.reference_frame, self.origin, f"point {point}")
        self._check_symbols(model, expr, f"point {point}")
        return self._numeric(model, list(expr))()

    # -- PyDy's JSON files and pydy-resources ---------------------------------------------

    def _generate_simulation_dict(self) -> dict:
        """PyDy's simulation data: ``{id(item): [16 numbers per output time]}`` (PyDy's name).

        For every visualization frame, camera and light, in PyDy's layout
        (:meth:`VisualizationFrame.generate_transformation_matrix`); each
        item keeps its numbers, for its ``generate_scene_dict()``. Kept as
        ``_simulation_info``.
        """
        model = self._model()
        times = self.trajectory()[0]
        items = [*self.visualization_frames, *self.cameras, *self.lights]
        exprs = []
        for item in items:
            exprs.extend(item.generate_transformation_matrix(self.reference_frame, self.origin))
        values = self._numeric(model, exprs)().reshape(len(times), len(items), 16)
        if not np.all(np.isfinite(values)):
            bad = np.argwhere(~np.isfinite(values))[0]
            raise VisualizationError(f"the transform of {items[bad[1]].name!r} is not finite "
                                     f"at t = {times[bad[0]]:g}")
        self._simulation_info = {}
        for j, item in enumerate(items):
            item._visualization_matrix = values[:, j, :].tolist()
            self._simulation_info.update(item.generate_simulation_dict())
        return self._simulation_info

    def _generate_scene_dict(self) -> dict:
        """PyDy's scene description (PyDy's name), kept as ``_scene_info``.

        Call :meth:`_generate_simulation_dict` first (as in PyDy): each item's
        ``init_orientation`` is its first matrix.
        """
        constants = self.trajectory()[3]
        info = {"source": "PyDy", "name": self.name,
                "newtonian_frame": str(self.reference_frame), "workspaceSize": 0.2,
                "objects": {}, "cameras": {}, "lights": {}}
        try:
            for frame in self.visualization_frames:
                info["objects"].update(frame.generate_scene_dict(constant_map=constants))
        except ShapeError as error:
            raise VisualizationError(str(error)) from error
        for camera in self.cameras:
            info["cameras"].update(camera.generate_scene_dict())
        for light in self.lights:
            info["lights"].update(light.generate_scene_dict())
        self._scene_info = info
        return info

    def _generate_json(self, directory: str | PathLike | None = None,
                       prefix: str | None = None) -> tuple[Path, Path]:
        """Write PyDy's two JSON files, ``PREFIX_scene_desc.json`` and
        ``PREFIX_simulation_data.json``, to ``directory`` (default the current one).

        ``prefix`` defaults to the time, as in PyDy. Returns the two paths.
        """
        directory = Path.cwd() if directory is None else Path(directory)
        if prefix is None:
            prefix = datetime.datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
        times, _, _, constants = self.trajectory()
        self._generate_simulation_dict()
        info = self._generate_scene_dict()
        self._scene_json_file = f"{prefix}_scene_desc.json"
        self._simulation_json_file = f"{prefix}_simulation_data.json"
        steps = len(times)
        delta = (float(times[-1] - times[0]) / (steps - 1) if steps > 1
                 else 1.0 / self.frames_per_second)
        if steps > 2 and not np.allclose(np.diff(times), delta, rtol=1e-9, atol=0.0):
            warnings.warn("the output times are not evenly spaced, but PyDy's JSON has one "
                          f"time step (timeDelta = {delta:g}): use the HTML page for the exact "
                          "motion", RuntimeWarning, stacklevel=3)
        info.update(simulationData=self._simulation_json_file, timeDelta=delta,
                    startTime=float(times[0]), fps=self.frames_per_second,
                    speedup=self.frames_per_second * delta, timeSteps=steps,
                    constant_map={str(k): float(v) for k, v in constants.items()})
        paths = (directory / self._scene_json_file, directory / self._simulation_json_file)
        for path, data in zip(paths, (info, self._simulation_info)):
            atomic.write_text(path, json.dumps(data, indent=4, separators=(",", ": "),
                                               allow_nan=False))
        return paths

    def generate_visualization_json_system(self, system, fps: float | None = None,
                                           outfile_prefix: str | None = None
                                           ) -> tuple[Path, Path]:
        """Show ``system`` and write PyDy's two JSON files for it in the current directory.

        As PyDy's: ``scene.system = system`` (an error if trajectories were
        given), then ``OUTFILE_PREFIX_scene_desc.json`` and
        ``OUTFILE_PREFIX_simulation_data.json`` (the prefix defaults to the
        time). ``fps`` sets :attr:`frames_per_second`. Returns the two paths.
        """
        self.system = system
        if fps is not None:
            self.frames_per_second = fps
        return self._generate_json(prefix=outfile_prefix)

    def create_static_html(self, overwrite: bool = False, silent: bool = False,
                           prefix: str | None = None) -> Path | None:
        """Write the page as ``pydy-resources/index.html``, with PyDy's two JSON files.

        Where PyDy wrote its viewer (:attr:`pydy_directory` in the current
        directory). ``index.html`` is this scene's one-file page (as
        :meth:`save_html` writes it): open it in a browser, no server needed.

        Parameters
        ----------
        overwrite : bool, default False
            Write into the folder if it exists. Without it, an existing folder
            is a ``FileExistsError``, or, in an interactive session, a
            question (PyDy's) whether to write into it.
        silent : bool, default False
            Print nothing.
        prefix : str, optional
            The JSON files' prefix (default the time).

        Returns
        -------
        pathlib.Path or None
            ``index.html``; None if the question was answered no.
        """
        directory = Path.cwd() / self.pydy_directory
        if directory.exists() and not overwrite:
            if not _interactive():
                raise FileExistsError(f"{directory} exists: pass overwrite=True to write the "
                                      "page and the JSON files into it")
            answer = input(f"The '{self.pydy_directory}' directory already exists. Would you "
                           "like to overwrite the contents? [y|n]\n")
            if answer.strip().lower() not in ("y", "yes"):
                if not silent:
                    print("Aborted!")
                return None
        html = self.to_html()          # everything is checked before anything is written
        directory.mkdir(exist_ok=True)
        index = directory / "index.html"
        atomic.write_text(index, html)
        self._generate_json(directory=directory, prefix=prefix)
        if not silent:
            print(f"The animation is in {index} (one file: open it in a web browser).")
        return index

    def remove_static_html(self, force: bool = False) -> None:
        """Delete the :attr:`pydy_directory` folder that :meth:`create_static_html` wrote.

        Parameters
        ----------
        force : bool, default False
            Delete it without asking. Without it, an interactive session is
            asked (PyDy's question), and elsewhere nothing is deleted: a
            ``RuntimeError`` says to pass ``force=True``.
        """
        directory = Path.cwd() / self.pydy_directory
        if not directory.exists():
            return
        if not force:
            if not _interactive():
                raise RuntimeError(f"remove_static_html() would delete {directory}: pass "
                                   "force=True (it can ask only in an interactive session)")
            answer = input(f"Are you sure you would like to delete the '{self.pydy_directory}' "
                           "directory? [y|n]\n")
            if answer.strip().lower() not in ("y", "yes"):
                print("Aborted!")
                return
        shutil.rmtree(directory)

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
        model = self._model()
        up = _up_rotation(self.reference_frame, self.up)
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
        owners: list = []              # what each block of exprs draws, for messages
        for item in self.visualization_frames:
            m = model.expressions[item.name]
            owners.append((len(exprs), f"the pose of {item.name!r}"))
            exprs.extend(m[r, c] for c in range(4) for r in range(3))
        # PyDy's default camera and light stand for the page's own views and lamp
        cameras = [c for c in self.cameras if c is not self._default_camera]
        lights = [light for light in self.lights if light is not self._default_light]
        camera_specs = []
        for camera in cameras:
            camera_specs.append({**camera.spec(), "offset": len(exprs)})
            owners.append((len(exprs), f"the pose of the camera {camera.name!r}"))
            m = camera.transform(self.reference_frame, self.origin)
            exprs.extend(m[r, c] for c in range(4) for r in range(3))
        light_specs = []
        for light in lights:
            light_specs.append({**light.spec(), "offset": len(exprs)})
            owners.append((len(exprs), f"the position of the light {light.name!r}"))
            exprs.extend(position_from(light.origin, self.reference_frame, self.origin,
                                       f"PointLight {light.name!r}"))
        trail_data = []
        if isinstance(trails, (str, me.Point)):     # one, not the letters of a name
            trails = [trails]
        for i, which in enumerate(trails):
            trail = {"color": _TRAIL_COLORS[i % len(_TRAIL_COLORS)]}
            if isinstance(which, me.Point):
                expr = position_from(which, self.reference_frame, self.origin,
                                     f"point {which}")
                self._check_symbols(model, expr, f"point {which}")
                trail.update(name=which.name, offset=len(exprs))
                owners.append((len(exprs), f"the position of point {which.name}"))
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
        if isinstance(plot, (str, sm.Basic)):
            plot = [plot]
        series = []
        units = _plot_units(self.system, symbols, exprs) if plot else {}
        for i, which in enumerate(plot):
            column = _state_index(which, symbols)
            unit = units.get(symbols[column], "")
            series.append({"name": _plain_name(symbols[column]), "column": column,
                           "color": _PLOT_COLORS[i % len(_PLOT_COLORS)], "unit": unit,
                           "scale": 180 / np.pi if unit.startswith("deg") else 1.0})

        rule, names_js, p_values = self._plain_rule(model)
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
        self._check_finite(model, exprs, owners, keep)
        code = "\n".join([
            live_code.runtime_source(),
            "var multibodyModel = (function () {\n'use strict';",
            poses, shape_args or "function shapeArgs(p, out) {}\n",
            dynamics or "const model = null;\n",
            f"return {{poses, shapeArgs, dynamics: model, nPoses: {len(exprs)}}};",
            "})();"])
        return {
            "title": self._title,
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
            "up": up,
            "view": _checked_view(view, names, [c.name for c in cameras]),
            "autoplay": bool(autoplay),
            "live": live_data,
            "code": code,
        }

    def _check_finite(self, model, exprs: list, owners: list, rows: np.ndarray) -> None:
        """Every pose the page draws is a number at the output times it stores.

        The page would draw nothing for a NaN (and fit its view to it): a
        ``sqrt`` or ``acos`` of a coordinate outside its domain says so here.
        """
        key = (tuple(exprs), tuple(model.states), frozenset(model.constants))
        if self._page_numeric is None or self._page_numeric[0] != key:
            self._page_numeric = (key, self._numeric(model, exprs))
        with np.errstate(all="ignore"):          # the error below says it, and where
            values = self._page_numeric[1](rows)
        bad = ~np.isfinite(values)
        if bad.any():
            row, column = np.argwhere(bad)[0]
            what = [label for start, label in owners if start <= column][-1]
            times = self.trajectory()[0]
            raise VisualizationError(f"{what} is not finite at t = {times[rows[row]]:g}: "
                                     "the page could not draw it")

    @property
    def _title(self) -> str:
        return self.name if self.name != "unnamed" else "multibody"

    def _plain_rule(self, model) -> tuple[dict, dict, list]:
        """How the page's expressions name things: an ``xreplace`` rule to plain symbols, the
        JavaScript of each plain symbol, and the values of the parameter vector ``p``.

        With a system, ``p`` is the parameter vector of its generated code
        (what a live page's sliders change; the numbers taken out of input
        expressions included); the constants only the drawing uses are
        numbers in the code.
        """
        drawing = _checked_constants(self._constants or {})
        rule = {s: sm.Float(v) for s, v in drawing.items()}
        if self.system is not None:
            # The equations with every constant the generated code takes (also the
            # numbers of the input expressions), and their values.
            _, eom, p, _ = self.system._start_plan()
            plain = eom.plain_symbols
            rule.update(zip(eom.states, plain["x"]))
            rule.update(zip(eom.constants, plain["p"]))
            rule[eom.time] = plain["t"]
            return rule, live_code.plain_names(eom), [float(v) for v in p]
        xs = sm.symbols(f"x_0:{len(model.states)}", real=True)
        t = sm.Symbol("t", real=True)
        rule.update(zip(model.states, xs))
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
            if not shape.free_symbols & own:
                continue
            args = shape._live_args({key: sm.sympify(getattr(shape, key))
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
        trails : str, Point or an iterable of them
            Objects (by name) or points whose paths are traced as they move.
        plot : state symbol or name, or an iterable of them, optional
            States to plot below the animation, with a cursor at the current
            time; default the coordinates (at most six). ``[]`` for none. One
            axis per unit: lengths in m, angles in degrees, a coordinate's
            rate in m/s or deg/s, other states on an axis of their own.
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
        """Write :meth:`to_html` (with ``options``) to ``path`` and return the path.

        Atomically (:mod:`multibody.atomic`): an existing page is replaced
        whole or, after a crash or on a full disk, left as it was.
        """
        path = Path(path)
        atomic.write_text(path, self.to_html(**options))
        return path

    def save_video(self, path: str | PathLike, fps: float | None = None, speed: float = 1.0,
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
        fps : float, optional
            Frames per second of video; default :attr:`frames_per_second` (30).
        speed : float, default 1.0
            Seconds of simulation per second of video.
        size : (int, int), default (1280, 720)
            Pixels.
        **options
            As for :meth:`to_html` (``axes_arrow_length``, ``trails``, ``view``...).
        """
        from .video import save_video

        return save_video(self, path, fps=self.frames_per_second if fps is None else fps,
                          speed=speed, size=size, **options)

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
                        window_size: tuple[int, int] | None = None, **options) -> None:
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
            Height of the cell's view in pixels (its width is the cell's).
        window_size : (int, int), optional
            PyDy's ``(width, height)`` in pixels, instead of ``height``.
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
                                    window_size=window_size, **options)))

    def to_iframe(self, height: int = 560, window_size: tuple[int, int] | None = None,
                  **options) -> str:
        """The page inside an ``<iframe srcdoc>`` element (what :meth:`display_jupyter` shows)."""
        width = None
        if window_size is not None:
            try:
                width, height = window_size
            except (TypeError, ValueError):
                raise VisualizationError(f"window_size must be (width, height) in pixels, "
                                         f"not {window_size!r}") from None
        return page.iframe(self.to_html(**options), height=height, title=self._title,
                           width=width)

    def __repr__(self) -> str:
        names = ", ".join(item.name for item in self.visualization_frames)
        return f"Scene({self.reference_frame}, {self.origin}, objects: {names})"


_CONSTANTS_HINT = " (give its value with Scene(..., constants={symbol: value}))"


def _geometry(start, links: str) -> tuple | None:
    """Every ``(a, b, relation)`` reachable from ``start`` through SymPy's ``links`` dicts
    (``_dcm_dict``: orientations between frames; ``_pos_dict``: positions between points).

    None where SymPy keeps them otherwise (then nothing is cached).
    """
    seen, stack, out = set(), [start], []
    while stack:
        node = stack.pop()
        if node in seen:
            continue
        seen.add(node)
        relations = getattr(node, links, None)
        if not isinstance(relations, dict):
            return None
        for other, relation in relations.items():
            out.append((node, other, relation))
            stack.append(other)
    return tuple(out)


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


def _checked_times(times) -> np.ndarray:
    # A copy, read-only: the scene must not change when the caller's array does.
    if np.ndim(times) == 0 and not isinstance(times, str):
        raise VisualizationTypeError(f"times must be an array of output times, not {times!r}")
    try:
        times = np.array(times, dtype=float)
    except (TypeError, ValueError) as error:
        raise VisualizationError(f"times must be an array of numbers, not {times!r}") \
            from error
    if times.ndim != 1 or times.size == 0 or not np.all(np.isfinite(times)) \
            or np.any(np.diff(times) <= 0):
        raise VisualizationError("times must be a non-empty, finite, strictly increasing 1-D "
                                 "array")
    return _read_only(times)


def _flattened(items: Iterable) -> list:
    """The visualization frames of ``items``, where an item may also be a list or tuple of them
    (PyDy's ``Scene(N, O, (v1, v2))``)."""
    frames = []
    for item in items:
        for frame in (item if isinstance(item, (list, tuple)) else [item]):
            if not isinstance(frame, VisualizationFrame):
                raise VisualizationTypeError(f"{frame!r} is not a VisualizationFrame")
            frames.append(frame)
    return frames


def _unique_names(frames: list) -> None:
    seen: set[str] = set()
    for item in frames:
        if item.name in seen:
            raise VisualizationError(f"two visualization frames are named {item.name!r}: "
                                     "each needs a unique name")
        seen.add(item.name)


def _items_of(items, kind: str, allowed: tuple) -> list:
    if isinstance(items, (str, bytes)) or not isinstance(items, Iterable):
        raise VisualizationTypeError(f"{kind} must be a list, not {items!r}")
    items = list(items)
    for item in items:
        if not isinstance(item, allowed):
            raise VisualizationTypeError(f"{kind}: {item!r} is not a "
                                         + " or ".join(cls.__name__ for cls in allowed))
    return items


def _system_constant_symbols(system) -> set:
    return set(getattr(system, "constants_symbols", ())) | set(system.constants)


def _no_shared_constants(system_constants, drawing: Mapping) -> None:
    # Two values for one symbol would let the drawing and the simulation disagree.
    shared = sorted(map(str, set(system_constants) & set(drawing)))
    if shared:
        raise VisualizationError(
            f"constants= gives {', '.join(shared)}, which the system has: set "
            "system.constants instead (constants= is for symbols only the drawing uses)")


def _interactive() -> bool:
    """Whether a question can be asked: a person at a terminal (not a script, test or pipe)."""
    stdin = sys.stdin
    return stdin is not None and hasattr(stdin, "isatty") and stdin.isatty()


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


def _plot_units(system, symbols, exprs) -> dict:
    """``{state: unit}`` of the page's plot, one axis per unit: ``'deg'`` for an angle
    (drawn in degrees, as the angle boxes show it), ``'m'`` for another coordinate, and
    ``'deg/s'`` or ``'m/s'`` for a speed that is one coordinate's rate (``q' = u``).

    A coordinate is an angle when it appears in a sine, cosine or tangent
    (:attr:`~multibody.equations.EquationsOfMotion.angle_coordinates`; without a
    system, of the poses drawn, and the states in the poses are the coordinates).
    Other states have no unit known.
    """
    equations = getattr(system, "equations", None)
    if equations is not None:
        coordinates, angles = list(equations.coordinates), set(equations.angle_coordinates)
        rates = {}
        for q, qdot in zip(equations.coordinates, equations.kinematics):
            for u in equations.speeds:
                if qdot in (u, -u):
                    rates[u] = q
    else:
        drawn = set().union(*(sm.sympify(e).free_symbols | sm.sympify(e).atoms(AppliedUndef)
                              for e in exprs)) if exprs else set()
        coordinates = [x for x in symbols if x in drawn]
        angles = set()
        for e in exprs:
            for trig in sm.sympify(e).atoms(sm.sin, sm.cos, sm.tan):
                angles |= {x for x in coordinates if trig.args[0].has(x)}
        rates = {}
    units = {q: "deg" if q in angles else "m" for q in coordinates}
    units.update({u: units[q] + "/s" for u, q in rates.items()})
    return units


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
