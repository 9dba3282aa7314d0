"""Scene: visualization frames, a trajectory, and the ways to show them.

The package owns the user's :class:`Scene` and the jobs it hands on, a module
each: :mod:`.description` (what the scene is made of: frames, shapes,
cameras, lights, and their checks), :mod:`.motion` (the system simulated, or
the trajectories given), :mod:`.evaluation` (the transforms as numbers along
the trajectory), ``page_data`` (what the page needs: poses, shapes,
plot, thinning, the live part), :mod:`.pydy_files` (PyDy's JSON files and
``pydy-resources/``) and :mod:`.display` (the web browser, a notebook cell).
It may import the rest of :mod:`multibody.viz` (the page, the shapes, the
frames, cameras and lights, the live code, the video) and
:mod:`multibody.atomic`; never :mod:`multibody.cli`.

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

from collections.abc import Iterable, Mapping, Sequence
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
import sympy.physics.mechanics as me

from ... import atomic
from .. import page
from ..camera import OrthoGraphicCamera, PerspectiveCamera
from ..checked import Checked, of_type, positive
from ..errors import VisualizationError, VisualizationTypeError
from ..light import PointLight
from ..visualization_frame import VisualizationFrame, position_from
from . import display as show
from . import evaluation, pydy_files
from .description import (
    Model,
    _checked_up,
    _flattened,
    _items_of,
    _unique_names,
    check_symbols,
    checked_model,
)
from .evaluation import Evaluator
from .motion import Motion, Trajectory
from .page_data import page_data

__all__ = ["Scene"]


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
    times : array_like, optional
        Instead of ``system`` (with ``states_symbols`` and
        ``states_trajectories``): the output times ``(n,)``.
    constants : dict, optional
        ``{symbol: value}`` for the constants the frames and shapes use. With
        ``system``, only the constants the system does not have (e.g. a
        radius used only for drawing, ``Sphere(r)``): giving one of the
        system's own constants is an error, since ``system.constants`` is
        what the simulation uses.
    states_symbols, states_trajectories : optional
        With ``times``, instead of ``system``: the state symbols and their
        values ``(n, len(states_symbols))``. They are copied (and the copies
        made read-only): changing the arrays given later changes nothing.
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
    A ball moved by given trajectories (with ``system=sys`` instead, it is
    simulated; the seed's scene is :func:`multibody.viz.seed_scene.scene`):

    >>> import sympy.physics.mechanics as me
    >>> from multibody.viz import Scene, VisualizationFrame, Sphere
    >>> x = me.dynamicsymbols('x')
    >>> N, O = me.ReferenceFrame('N'), me.Point('O')
    >>> P = O.locatenew('P', x * N.x)
    >>> scene = Scene(N, O, VisualizationFrame('ball', N, P, Sphere(0.1)),
    ...               times=[0.0, 1.0], states_symbols=[x],
    ...               states_trajectories=[[0.0], [2.0]])
    >>> scene
    Scene(N, O, objects: ball)
    >>> html = scene.to_html()        # one self-contained page
    """

    #: Where :meth:`create_static_html` writes the page and PyDy's JSON files (PyDy's name).
    pydy_directory = "pydy-resources"

    def __init__(self, reference_frame: me.ReferenceFrame, origin: me.Point,
                 *visualization_frames: VisualizationFrame, name: str = "unnamed",
                 cameras: Sequence | None = None, lights: Sequence | None = None,
                 system: Any = None, times: Any = None, constants: Mapping | None = None,
                 states_symbols: Sequence | None = None, states_trajectories: Any = None,
                 frames_per_second: float = 30, up: Any = None) -> None:
        self._evaluator = Evaluator()    # what is computed from the motion, kept
        self._motion = Motion(self._changed)
        self._contact_forces: bool | float | None = None
        self._expressions_cache: dict = {}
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

    # -- what the scene is made of (checked by .description) ------------------------------

    def _changed(self) -> None:
        self._evaluator.changed()

    reference_frame = Checked(
        of_type(me.ReferenceFrame, "the scene's frame must be a ReferenceFrame, not {value!r}",
                VisualizationTypeError),
        "The scene's (world) frame; settable.", then=_changed)
    origin = Checked(of_type(me.Point, "the scene's origin must be a Point, not {value!r}",
                             VisualizationTypeError),
                     "The scene's origin; settable.", then=_changed)
    name = Checked(of_type(str, "the scene's name must be a str, not {value!r}",
                           VisualizationTypeError),
                   "The scene's name (``'unnamed'`` unless given); the page's title.")
    visualization_frames = Checked(lambda scene, value: _unique_names(_flattened(value)),
                                   "The objects drawn, in order: a list, settable (names "
                                   "unique).", then=_changed)
    cameras = Checked(lambda scene, value: _items_of(value, "cameras",
                                                     (PerspectiveCamera, OrthoGraphicCamera)),
                      "The cameras (:mod:`multibody.viz.camera`), the first the initial view; "
                      "settable.")
    lights = Checked(lambda scene, value: _items_of(value, "lights", (PointLight,)),
                     "The lights (:mod:`multibody.viz.light`); settable.")
    frames_per_second = Checked(lambda scene, value: positive(value, "frames_per_second"),
                                "Frames per second of :meth:`save_video` (by default) and "
                                "PyDy's JSON files.")
    up = Checked(lambda scene, value: _checked_up(scene.reference_frame, value),
                 "The vector of the scene's frame that is up on the screen (None: its y).")

    # -- the motion: a system, or given trajectories (.motion) ----------------------------

    @property
    def system(self) -> Any:
        """The System simulated for the animation, or None; settable.

        See :meth:`clear_trajectories` to change from given trajectories to a
        system.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> from multibody.viz import Scene, VisualizationFrame, Sphere
        >>> x = me.dynamicsymbols('x')
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> P = O.locatenew('P', x * N.x)
        >>> scene = Scene(N, O, VisualizationFrame('ball', N, P, Sphere(0.1)),
        ...               times=[0.0, 1.0], states_symbols=[x],
        ...               states_trajectories=[[0.0], [2.0]])
        >>> scene.system is None       # trajectories given instead
        True
        """
        return self._motion.system

    @system.setter
    def system(self, value: Any) -> None:
        self._motion.system = value

    @property
    def contact_forces(self) -> bool | float | None:
        """Draw the system's contact forces as arrows; settable.

        None or False: none (the default). True: an arrow at each contact point,
        scaled so that the largest force drawn is a quarter of the scene's size;
        a number: metres per newton (and per N·s for an impact's impulse). A
        compliant :class:`~multibody.contact.Contact` shows its normal force
        plus friction; an :class:`~multibody.contact.Impact` a marker of its
        impulse for a moment after each impact, and its force while it rests
        (:mod:`multibody.viz.contact_arrows`). Offline and live pages alike.

        Raises
        ------
        VisualizationError
            For another value; at the page, for a scene without a system with
            contacts, or a contact point its origin does not locate.

        Examples
        --------
        >>> from multibody.models import bouncing_ball
        >>> from multibody.contact.impact import inertial_frame
        >>> from multibody.viz import Scene, VisualizationFrame, Sphere
        >>> sys = bouncing_ball(duration=1.0)
        >>> N, O = inertial_frame(sys.eom_method), sys.contacts[0].plane_point
        >>> ball = sys.contacts[0].points[0]
        >>> scene = Scene(N, O, VisualizationFrame('ball', N, ball, Sphere(0.05)), system=sys)
        >>> scene.contact_forces = True
        >>> [a['name'] for a in scene.page_data()['arrows']['specs']]
        ['floor']
        """
        return self._contact_forces

    @contact_forces.setter
    def contact_forces(self, value: bool | float | None) -> None:
        from ..contact_arrows import checked_setting

        self._contact_forces = checked_setting(value)

    @property
    def events(self) -> list:
        """The events the system is integrated with (:class:`multibody.Event`); settable.

        The scene's motion is ``system.integrate(events=scene.events)``; a live
        page re-runs those with a ``reset`` and the terminal ones when a slider
        moves (with the system's :class:`~multibody.contact.Impact` contacts,
        :mod:`multibody.viz.live_hybrid`).

        Examples
        --------
        >>> import numpy as np
        >>> from multibody import Event, System
        >>> from multibody.models.contact_models import derive_ball
        >>> from multibody.viz import Scene, VisualizationFrame, Sphere
        >>> ball = derive_ball()
        >>> sys = System(ball.kane, constants={ball.m: 1.0, ball.g: 9.81},
        ...              initial_conditions={ball.z: 1.0}, times=np.linspace(0, 1, 11))
        >>> scene = Scene(ball.N, ball.O, VisualizationFrame('ball', ball.N, ball.P,
        ...               Sphere(0.05)), system=sys)
        >>> scene.events = [Event(ball.z, direction=-1, reset={ball.vz: -0.5 * ball.vz})]
        >>> float(scene.states_trajectories[:, 1].min()) >= 0.0     # it bounces
        True
        """
        return self._motion.events

    @events.setter
    def events(self, value: Any) -> None:
        self._motion.events = value

    @property
    def times(self) -> np.ndarray | None:
        """The output times: the system's, or those given (a read-only array), or None.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> from multibody.viz import Scene, VisualizationFrame, Sphere
        >>> x = me.dynamicsymbols('x')
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> P = O.locatenew('P', x * N.x)
        >>> scene = Scene(N, O, VisualizationFrame('ball', N, P, Sphere(0.1)),
        ...               times=[0.0, 1.0], states_symbols=[x],
        ...               states_trajectories=[[0.0], [2.0]])
        >>> scene.times
        array([0., 1.])
        """
        return self._motion.times

    @times.setter
    def times(self, value: Any) -> None:
        self._motion.times = value

    @property
    def states_symbols(self) -> list | None:
        """The states: the system's, or those given, or None.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> from multibody.viz import Scene, VisualizationFrame, Sphere
        >>> x = me.dynamicsymbols('x')
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> P = O.locatenew('P', x * N.x)
        >>> scene = Scene(N, O, VisualizationFrame('ball', N, P, Sphere(0.1)),
        ...               times=[0.0, 1.0], states_symbols=[x],
        ...               states_trajectories=[[0.0], [2.0]])
        >>> scene.states_symbols
        [x(t)]
        """
        return self._motion.states_symbols

    @states_symbols.setter
    def states_symbols(self, value: Sequence | None) -> None:
        self._motion.states_symbols = value

    @property
    def states_trajectories(self) -> np.ndarray | None:
        """The states at the output times: the system's (simulated, cached), or those given.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> from multibody.viz import Scene, VisualizationFrame, Sphere
        >>> x = me.dynamicsymbols('x')
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> P = O.locatenew('P', x * N.x)
        >>> scene = Scene(N, O, VisualizationFrame('ball', N, P, Sphere(0.1)),
        ...               times=[0.0, 1.0], states_symbols=[x],
        ...               states_trajectories=[[0.0], [2.0]])
        >>> scene.states_trajectories.shape
        (2, 1)
        """
        return self._motion.states_trajectories

    @states_trajectories.setter
    def states_trajectories(self, value: Any) -> None:
        self._motion.states_trajectories = value

    @property
    def constants(self) -> Mapping | None:
        """``{symbol: value}`` of the constants the drawing uses, or None.

        With a system, the system's constants (``system.constants`` itself,
        as in PyDy), and the ones given for the drawing only; with both, a
        read-only view of all of them.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> from multibody.viz import Scene, VisualizationFrame, Sphere
        >>> x = me.dynamicsymbols('x')
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> P = O.locatenew('P', x * N.x)
        >>> scene = Scene(N, O, VisualizationFrame('ball', N, P, Sphere(0.1)),
        ...               times=[0.0, 1.0], states_symbols=[x],
        ...               states_trajectories=[[0.0], [2.0]])
        >>> scene.constants is None      # no constants given
        True
        """
        return self._motion.constants

    @constants.setter
    def constants(self, value: Mapping | None) -> None:
        self._motion.constants = value

    def clear_trajectories(self) -> None:
        """Forget the motion, so that another kind (a system, or trajectories) may be set.

        ``system``, ``times``, ``constants``, ``states_symbols`` and
        ``states_trajectories`` become None.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> from multibody.viz import Scene, VisualizationFrame, Sphere
        >>> x = me.dynamicsymbols('x')
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> P = O.locatenew('P', x * N.x)
        >>> scene = Scene(N, O, VisualizationFrame('ball', N, P, Sphere(0.1)),
        ...               times=[0.0, 1.0], states_symbols=[x],
        ...               states_trajectories=[[0.0], [2.0]])
        >>> scene.clear_trajectories()
        >>> scene.times is None
        True
        """
        self._motion.clear()

    def invalidate(self) -> None:
        """Simulate again the next time the scene is drawn, whatever the cache says.

        The cache compares callables by identity, so use this after changing
        what a specified function returns without replacing the function
        (e.g. one that reads a mutable parameter). Without ``system`` it does
        nothing: the data given are all there is.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> from multibody.viz import Scene, VisualizationFrame, Sphere
        >>> x = me.dynamicsymbols('x')
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> P = O.locatenew('P', x * N.x)
        >>> scene = Scene(N, O, VisualizationFrame('ball', N, P, Sphere(0.1)),
        ...               times=[0.0, 1.0], states_symbols=[x],
        ...               states_trajectories=[[0.0], [2.0]])
        >>> scene.invalidate()          # no system: nothing to redo
        """
        self._motion.invalidate()

    def trajectory(self) -> Trajectory:
        """``(times, states, state_symbols, constants)`` of the motion to show.

        With a ``system``, it is integrated the first time and again only when
        its inputs (constants, initial conditions, specifieds, times) changed.

        Returns
        -------
        multibody.viz.motion.Trajectory
            The named tuple ``(times, states, state_symbols, constants)``.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> from multibody.viz import Scene, VisualizationFrame, Sphere
        >>> x = me.dynamicsymbols('x')
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> P = O.locatenew('P', x * N.x)
        >>> scene = Scene(N, O, VisualizationFrame('ball', N, P, Sphere(0.1)),
        ...               times=[0.0, 1.0], states_symbols=[x],
        ...               states_trajectories=[[0.0], [2.0]])
        >>> times, states, symbols, constants = scene.trajectory()
        >>> symbols, states[:, 0]
        ([x(t)], array([0., 2.]))
        """
        return self._motion.trajectory()

    def _model(self, complete: bool = True) -> Model:
        """The scene's symbolic model, checked: states, constant symbols, expressions.

        ``complete``: everything needed to draw must be there (else only what
        is given is checked, as when the scene is made).

        Raises
        ------
        VisualizationError
            Naming what is missing, undefined or not determined.
        """
        model = checked_model(
            frames=self.visualization_frames, cameras=self.cameras, lights=self.lights,
            default_camera=self._default_camera, reference_frame=self.reference_frame,
            origin=self.origin, symbols=self._motion.symbols(),
            require_motion=self._motion.require, complete=complete,
            transforms=self._expressions_cache)
        self._expressions_cache = model.transforms
        return model

    # -- numbers along the trajectory (.evaluation) ---------------------------------------

    def matrices(self) -> dict[str, np.ndarray]:
        """Every object's 4x4 local-to-world transform at every output time.

        Returns
        -------
        dict
            ``{name: array of shape (len(times), 4, 4)}``, in float64.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> from multibody.viz import Scene, VisualizationFrame, Sphere
        >>> x = me.dynamicsymbols('x')
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> P = O.locatenew('P', x * N.x)
        >>> scene = Scene(N, O, VisualizationFrame('ball', N, P, Sphere(0.1)),
        ...               times=[0.0, 1.0], states_symbols=[x],
        ...               states_trajectories=[[0.0], [2.0]])
        >>> scene.matrices()['ball'][1, :3, 3]     # the ball's position at t = 1
        array([2., 0., 0.])
        """
        return evaluation.matrices(self._flat_transforms(), self.visualization_frames)

    def _flat_transforms(self) -> np.ndarray:
        """Shape ``(n, objects, 12)``: each object's 3x4 ``[R | p]`` column-major."""
        return self._evaluator.flat_transforms(self._model(), self.visualization_frames,
                                               self.trajectory)

    def point_positions(self, point: me.Point) -> np.ndarray:
        """The position of ``point`` from the origin, in the scene frame, at every output time.

        Parameters
        ----------
        point : sympy.physics.mechanics.Point
            A point located relative to the scene's origin.

        Returns
        -------
        numpy.ndarray
            Shape ``(len(times), 3)``.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> from multibody.viz import Scene, VisualizationFrame, Sphere
        >>> x = me.dynamicsymbols('x')
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> P = O.locatenew('P', x * N.x)
        >>> scene = Scene(N, O, VisualizationFrame('ball', N, P, Sphere(0.1)),
        ...               times=[0.0, 1.0], states_symbols=[x],
        ...               states_trajectories=[[0.0], [2.0]])
        >>> scene.point_positions(P)
        array([[0., 0., 0.],
               [2., 0., 0.]])
        """
        model = self._model()
        expr = position_from(point, self.reference_frame, self.origin, f"point {point}")
        check_symbols(model, expr, f"point {point}")
        return evaluation.compiled(model, list(expr), self.trajectory)()

    # -- PyDy's JSON files and pydy-resources (.pydy_files) -------------------------------

    def _generate_simulation_dict(self) -> dict:
        """PyDy's simulation data: ``{id(item): [16 numbers per output time]}`` (PyDy's name).

        For every visualization frame, camera and light, in PyDy's layout
        (:meth:`~multibody.viz.VisualizationFrame.generate_transformation_matrix`); each
        item keeps its numbers, for its ``generate_scene_dict()``. Kept as
        ``_simulation_info``.
        """
        self._simulation_info = pydy_files.simulation_dict(
            self._model(), [*self.visualization_frames, *self.cameras, *self.lights],
            self.reference_frame, self.origin, self.trajectory)
        return self._simulation_info

    def _generate_scene_dict(self) -> dict:
        """PyDy's scene description (PyDy's name), kept as ``_scene_info``.

        Call :meth:`_generate_simulation_dict` first (as in PyDy): each item's
        ``init_orientation`` is its first matrix.
        """
        self._scene_info = pydy_files.scene_dict(self.name, self.reference_frame,
                                                 self.visualization_frames, self.cameras,
                                                 self.lights, self.trajectory()[3])
        return self._scene_info

    def _generate_json(self, directory: str | PathLike | None = None,
                       prefix: str | None = None) -> tuple[Path, Path]:
        """Write PyDy's two JSON files, ``PREFIX_scene_desc.json`` and
        ``PREFIX_simulation_data.json``, to ``directory`` (default the current one).

        ``prefix`` defaults to the time, as in PyDy. Returns the two paths.
        """
        names = pydy_files.json_names(prefix)
        times, _, _, constants = self.trajectory()
        self._generate_simulation_dict()
        info = self._generate_scene_dict()
        self._scene_json_file, self._simulation_json_file = names
        # the warning of uneven times is the caller's (create_static_html's, ...) caller's
        return pydy_files.write_json(directory, names, info, self._simulation_info, times,
                                     constants, self.frames_per_second, stacklevel=4)

    def generate_visualization_json_system(self, system: Any, fps: float | None = None,
                                           outfile_prefix: str | None = None
                                           ) -> tuple[Path, Path]:
        """Show ``system`` and write PyDy's two JSON files for it in the current directory.

        As PyDy's: ``scene.system = system`` (an error if trajectories were
        given), then ``OUTFILE_PREFIX_scene_desc.json`` and
        ``OUTFILE_PREFIX_simulation_data.json`` (the prefix defaults to the
        time).

        Parameters
        ----------
        system : multibody.System
            The system to simulate and show.
        fps : float, optional
            Sets :attr:`frames_per_second` (kept otherwise).
        outfile_prefix : str, optional
            The files' prefix (default the time, as in PyDy).

        Returns
        -------
        tuple of pathlib.Path
            The scene description's path and the simulation data's.

        Raises
        ------
        VisualizationError
            If the scene was given trajectories (``times=``, ...) instead.

        Examples
        --------
        >>> import os, tempfile
        >>> here = os.getcwd(); os.chdir(tempfile.mkdtemp())
        >>> from multibody import System
        >>> from multibody.models.mass_spring_damper import derive
        >>> from multibody.viz import Scene, VisualizationFrame, Sphere
        >>> m = derive()
        >>> sys = System(m.kane, constants={m.m: 1.0, m.c: 0.0, m.k: 4.0}, specifieds={m.F: 0.0},
        ...              initial_conditions={m.x: 1.0}, times=[0.0, 0.5, 1.0])
        >>> scene = Scene(m.N, m.O, VisualizationFrame('mass', m.N, m.P, Sphere(0.1)))
        >>> [path.name for path in scene.generate_visualization_json_system(
        ...     sys, outfile_prefix='spring')]
        ['spring_scene_desc.json', 'spring_simulation_data.json']
        >>> os.chdir(here)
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

        Raises
        ------
        FileExistsError
            If the folder exists, outside an interactive session, without
            ``overwrite``.

        Examples
        --------
        >>> import os, tempfile
        >>> here = os.getcwd(); os.chdir(tempfile.mkdtemp())
        >>> import sympy.physics.mechanics as me
        >>> from multibody.viz import Scene, VisualizationFrame, Sphere
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> scene = Scene(N, O, VisualizationFrame('ball', N, O, Sphere(0.1)),
        ...               times=[0.0, 1.0], states_symbols=[], states_trajectories=[[], []])
        >>> scene.create_static_html(silent=True).name
        'index.html'
        >>> scene.remove_static_html(force=True)
        >>> os.path.exists(scene.pydy_directory)
        False
        >>> os.chdir(here)
        """
        directory = pydy_files.static_directory(self.pydy_directory, overwrite, silent)
        if directory is None:
            return None
        html = self.to_html()          # everything is checked before anything is written
        index = pydy_files.write_index(directory, html)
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

        Raises
        ------
        RuntimeError
            Outside an interactive session, without ``force``.

        Examples
        --------
        See :meth:`create_static_html`.
        """
        pydy_files.remove_directory(self.pydy_directory, force)

    # -- the page (.page_data, viz.page) and where it goes (.display, viz.video) ----------

    def page_data(self, axes_arrow_length: float | None = None,
                  trails: Iterable = (), plot: Iterable | None = None,
                  autoplay: bool = True, live: bool = False,
                  controls: Mapping | None = None, max_frames: int = 3000,
                  view: str | None = None) -> dict:
        """The JSON the viewer page reads, and its JavaScript (``'code'``; see :func:`page.render`).

        Parameters
        ----------
        axes_arrow_length : float, optional
            As for :meth:`to_html`.
        trails : iterable, default ()
            As for :meth:`to_html`.
        plot : iterable, optional
            As for :meth:`to_html`.
        autoplay : bool, default True
            As for :meth:`to_html`.
        live : bool, default False
            As for :meth:`to_html`.
        controls : dict, optional
            As for :meth:`to_html`.
        max_frames : int, default 3000
            As for :meth:`to_html`.
        view : str, optional
            As for :meth:`to_html`.

        Returns
        -------
        dict
            JSON-able: the poses, shapes, trails, views and the page's code.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> from multibody.viz import Scene, VisualizationFrame, Sphere
        >>> x = me.dynamicsymbols('x')
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> P = O.locatenew('P', x * N.x)
        >>> scene = Scene(N, O, VisualizationFrame('ball', N, P, Sphere(0.1)),
        ...               times=[0.0, 1.0], states_symbols=[x],
        ...               states_trajectories=[[0.0], [2.0]])
        >>> data = scene.page_data()
        >>> data['stateNames'], data['title']
        (['x'], 'multibody')
        """
        # PyDy's default camera and light stand for the page's own views and lamp
        return page_data(
            scene_model=self._model, trajectory=self.trajectory,
            frames=self.visualization_frames,
            cameras=[c for c in self.cameras if c is not self._default_camera],
            lights=[light for light in self.lights if light is not self._default_light],
            reference_frame=self.reference_frame, origin=self.origin, up_vector=self.up,
            system=self.system, drawing_constants=self._motion.drawing_constants,
            evaluator=self._evaluator, title=self._title,
            axes_arrow_length=axes_arrow_length, trails=trails, plot=plot,
            autoplay=autoplay, live=live, controls=controls, max_frames=max_frames,
            view=view, jumps=self._motion.jumps, events=self._motion.events,
            contact_forces=self._contact_forces)

    @property
    def _title(self) -> str:
        return self.name if self.name != "unnamed" else "multibody"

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

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> from multibody.viz import Scene, VisualizationFrame, Sphere
        >>> x = me.dynamicsymbols('x')
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> P = O.locatenew('P', x * N.x)
        >>> scene = Scene(N, O, VisualizationFrame('ball', N, P, Sphere(0.1)),
        ...               times=[0.0, 1.0], states_symbols=[x],
        ...               states_trajectories=[[0.0], [2.0]])
        >>> html = scene.to_html(trails=['ball'], plot=[x])
        >>> html.startswith('<!DOCTYPE html>')
        True
        """
        data = self.page_data(axes_arrow_length, trails, plot, autoplay, live, controls,
                              max_frames, view)
        return page.render(data)

    def save_html(self, path: str | PathLike, **options: Any) -> Path:
        """Write :meth:`to_html` (with ``options``) to ``path`` and return the path.

        Atomically (:mod:`multibody.atomic`): an existing page is replaced
        whole or, after a crash or on a full disk, left as it was.

        Parameters
        ----------
        path : str or os.PathLike
            The HTML file to write.
        **options
            As for :meth:`to_html` (``axes_arrow_length``, ``trails``, ``live``,
            ``controls``, ``view``, ...).

        Returns
        -------
        pathlib.Path
            ``path``.

        Examples
        --------
        The seed's scene, written as a page that opens offline in any browser:

        >>> import tempfile, pathlib
        >>> from multibody.models.multidof_holonomic import derive, multidof_holonomic
        >>> from multibody.viz.seed_scene import scene
        >>> model = derive()
        >>> sys = multidof_holonomic(model)
        >>> sys.times = sys.times[:51]
        >>> page = scene(model, sys).save_html(pathlib.Path(tempfile.mkdtemp()) / 'seed.html',
        ...                                    trails=['bob'])
        >>> page.read_text().startswith('<!DOCTYPE html>')
        True
        """
        path = Path(path)
        atomic.write_text(path, self.to_html(**options))
        return path

    def save_video(self, path: str | PathLike, fps: float | None = None, speed: float = 1.0,
                   size: tuple[int, int] = (1280, 720), **options: Any) -> Path:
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

        Returns
        -------
        pathlib.Path
            ``path``, written whole (or, on a failure, an existing file left as it was).

        Raises
        ------
        multibody.viz.VideoUnavailable
            Without Playwright, imageio-ffmpeg (for MP4) or a Chromium.

        Examples
        --------
        Not run here (it needs a Chromium); ``scene`` as in :class:`Scene`:

        >>> scene.save_video('ball.mp4', speed=0.5)      # doctest: +SKIP
        PosixPath('ball.mp4')
        """
        from ..video import save_video

        return save_video(self, path, fps=self.frames_per_second if fps is None else fps,
                          speed=speed, size=size, **options)

    def display(self, path: str | PathLike | None = None, **options: Any) -> Path:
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

        Examples
        --------
        Not run here (it opens a browser); ``scene`` as in :class:`Scene`:

        >>> scene.display(trails=['ball'])                # doctest: +SKIP
        """
        if path is None:
            path = show.new_page_path(self.name)
        path = self.save_html(path, **options).resolve()
        show.open_in_browser(path)
        return path

    def display_jupyter(self, axes_arrow_length: float | None = None, height: int = 560,
                        window_size: tuple[int, int] | None = None, **options: Any) -> None:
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

        Examples
        --------
        In a notebook cell (not run here); ``scene`` as in :class:`Scene`:

        >>> scene.display_jupyter(axes_arrow_length=1.0)  # doctest: +SKIP
        """
        show.show_in_notebook(lambda: self.to_iframe(
            axes_arrow_length=axes_arrow_length, height=height, window_size=window_size,
            **options))

    def to_iframe(self, height: int = 560, window_size: tuple[int, int] | None = None,
                  **options: Any) -> str:
        """The page inside an ``<iframe srcdoc>`` element (what :meth:`display_jupyter` shows).

        Parameters
        ----------
        height : int, default 560
            Pixels.
        window_size : (int, int), optional
            PyDy's ``(width, height)`` in pixels, instead of ``height``.
        **options
            As for :meth:`to_html`.

        Returns
        -------
        str
            The ``<iframe>`` element, the page inside it (scripts only, sandboxed).

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> from multibody.viz import Scene, VisualizationFrame, Sphere
        >>> x = me.dynamicsymbols('x')
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> P = O.locatenew('P', x * N.x)
        >>> scene = Scene(N, O, VisualizationFrame('ball', N, P, Sphere(0.1)),
        ...               times=[0.0, 1.0], states_symbols=[x],
        ...               states_trajectories=[[0.0], [2.0]])
        >>> '<iframe' in scene.to_iframe(height=300)
        True
        """
        width, height = show.iframe_size(window_size, height)
        return page.iframe(self.to_html(**options), height=height, title=self._title,
                           width=width)

    def __repr__(self) -> str:
        names = ", ".join(item.name for item in self.visualization_frames)
        return f"Scene({self.reference_frame}, {self.origin}, objects: {names})"
