"""Cameras that ride on a frame and point, as PyDy's (``PerspectiveCamera``,
``OrthoGraphicCamera``).

A camera is placed like a :class:`~multibody.viz.visualization_frame.VisualizationFrame`
without a shape, so it can ride on a moving body::

    PerspectiveCamera([name,] frame, point | particle, fov=45.0, near=1.0, far=1000.0)
    PerspectiveCamera([name,] rigid_body, ...)
    OrthoGraphicCamera([name,] frame, point | particle, near=1.0, far=1000.0)

Give them to the scene, ``Scene(N, O, *frames, cameras=[camera])``: the first
one is the page's initial view, and the page's *view* menu offers each by
name. As in three.js (and PyDy's page), a camera looks along its frame's
``-z`` axis with ``+y`` up on the screen, from its point. An orthographic
camera's visible height is what frames the whole motion (PyDy sized it in
pixels of the page).

Examples
--------
>>> import sympy.physics.mechanics as me
>>> N, O = me.ReferenceFrame('N'), me.Point('O')
>>> camera = PerspectiveCamera('side', N, O.locatenew('C', 10 * N.z), fov=30)
>>> camera.fov, camera.near, camera.far, str(camera), repr(camera)
(30.0, 1.0, 1000.0, 'PerspectiveCamera: side', 'PerspectiveCamera')
"""

from __future__ import annotations

import math
from typing import Any

import sympy as sm
import sympy.physics.mechanics as me

from .checked import Checked, of_type
from .visualization_frame import (
    _a_frame,
    _a_point,
    _PyDyTransforms,
    frame_and_point,
    position_from,
)

__all__ = ["PerspectiveCamera", "OrthoGraphicCamera"]


def _positive_float(value: Any, what: str) -> float:
    if isinstance(value, (bool, str, bytes)):
        raise TypeError(f"{what} must be a number, not {value!r}")
    number = float(value)            # a TypeError or ValueError for what is not a number
    if not (math.isfinite(number) and number > 0):
        raise ValueError(f"{what} must be a positive finite number, not {value!r}")
    return number


def _positive_setting(what: str, doc: str) -> Checked[float]:
    """A camera's setting ``what``: a positive finite float."""
    return Checked(lambda camera, value: _positive_float(value, what), doc)


class _Placed(_PyDyTransforms):
    """Something placed on a frame and a point (a camera, a light), without a shape.

    It has PyDy's transformation-matrix methods
    (:meth:`generate_transformation_matrix`, ...), as a PyDy camera or light does.
    """

    _forms = "([name,] frame, point | particle) or ([name,] rigid_body)"

    def __init__(self, *args, **kwargs):
        items = list(args)
        name = items.pop(0) if items and isinstance(items[0], str) else "unnamed"
        frame, point = frame_and_point(items, name, type(self).__name__, self._forms, args)
        self.name = name
        self.frame = frame
        self.origin = point
        for key, value in kwargs.items():
            if not hasattr(type(self), key) or key.startswith("_"):
                raise TypeError(f"{type(self).__name__} got an unexpected keyword argument "
                                f"{key!r}")
            setattr(self, key, value)

    name = Checked(of_type(str, "name must be a str, not {value!r}"),
                   "The name the page's view menu shows.")
    frame = Checked(_a_frame, "The frame it is attached to (its orientation); settable.")
    reference_frame = frame
    origin = Checked(_a_point, "The point it is at; settable.")

    def transform(self, reference_frame: me.ReferenceFrame, origin: me.Point) -> sm.Matrix:
        """The 4x4 transform from its local coordinates to the scene's (symbolic)."""
        matrix = sm.eye(4)
        matrix[:3, :3] = self._rotation(reference_frame)
        matrix[:3, 3] = position_from(self.origin, reference_frame, origin, self._what)
        return matrix

    def __str__(self) -> str:
        return f"{type(self).__name__}: {self.name}"

    def __repr__(self) -> str:
        return type(self).__name__


class PerspectiveCamera(_Placed):
    """A perspective camera on a frame and point (PyDy's signature).

    Parameters
    ----------
    *args : name, frame, point
        ``([name,] frame, point | particle)`` or ``([name,] rigid_body)``:
        the name (str, default ``'unnamed'``), then a ReferenceFrame and a
        Point (or Particle), or a RigidBody (its frame and mass centre).
        It looks along the frame's ``-z`` from the point, ``+y`` up.
    **kwargs
        ``fov`` (float, default 45.0: the vertical field of view in
        degrees), ``near`` and ``far`` (floats, default 1.0 and 1000.0: the
        clipping distances).

    Raises
    ------
    TypeError
        For another keyword, or a name that is not a str.
    VisualizationError
        For arguments in none of the forms.

    Examples
    --------
    >>> import sympy.physics.mechanics as me
    >>> N, O = me.ReferenceFrame('N'), me.Point('O')
    >>> PerspectiveCamera('side', N, O.locatenew('C', 10 * N.z), fov=30.0).fov
    30.0
    """

    fov = _positive_setting("fov", "Vertical field of view, degrees.")
    near = _positive_setting("near", "Near clipping distance.")
    far = _positive_setting("far", "Far clipping distance.")

    def __init__(self, *args, **kwargs):
        self._fov, self._near, self._far = 45.0, 1.0, 1000.0
        super().__init__(*args, **kwargs)

    def spec(self) -> dict:
        """What the page needs besides the transform.

        Returns
        -------
        dict
            ``name``, ``type`` (``'perspective'``), ``fov``, ``near``, ``far``.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> PerspectiveCamera('side', N, O).spec()['fov']
        45.0
        """
        return {"name": self.name, "type": "perspective", "fov": self.fov, "near": self.near,
                "far": self.far}

    def generate_scene_dict(self, constant_map=None) -> dict:
        """``{id(self): ...}``: PyDy's description of the camera at the first time evaluated.

        ``constant_map`` is taken as PyDy's cameras take it; a camera has no sizes.

        Parameters
        ----------
        constant_map : dict, optional
            Taken as PyDy's cameras take it; a camera has no sizes.

        Returns
        -------
        dict
            ``{id(self): description}``: name, type, frame, ``init_orientation``
            and the settings.

        Raises
        ------
        RuntimeError
            Before :meth:`evaluate_transformation_matrix`.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> camera = PerspectiveCamera('side', N, O)
        >>> _ = camera.generate_transformation_matrix(N, O)
        >>> _ = camera.generate_numeric_transform_function([], [])
        >>> _ = camera.evaluate_transformation_matrix([], [])
        >>> camera.generate_scene_dict()[id(camera)]['fov']
        45.0
        """
        return _camera_dict(self, fov=self.fov, near=self.near, far=self.far)


class OrthoGraphicCamera(_Placed):
    """An orthographic camera on a frame and point (PyDy's signature and spelling).

    Parameters
    ----------
    *args : name, frame, point
        ``([name,] frame, point | particle)`` or ``([name,] rigid_body)``:
        the name (str, default ``'unnamed'``), then a ReferenceFrame and a
        Point (or Particle), or a RigidBody (its frame and mass centre).
        It looks along the frame's ``-z`` from the point, ``+y`` up.
    **kwargs
        ``near`` and ``far`` (floats, default 1.0 and 1000.0: the clipping
        distances).

    Raises
    ------
    TypeError
        For another keyword, or a name that is not a str.
    VisualizationError
        For arguments in none of the forms.

    Examples
    --------
    >>> import sympy.physics.mechanics as me
    >>> N, O = me.ReferenceFrame('N'), me.Point('O')
    >>> OrthoGraphicCamera('top', N, O.locatenew('C', 10 * N.z), far=50.0).far
    50.0
    """

    near = PerspectiveCamera.near
    far = PerspectiveCamera.far

    def __init__(self, *args, **kwargs):
        self._near, self._far = 1.0, 1000.0
        super().__init__(*args, **kwargs)

    def spec(self) -> dict:
        """What the page needs besides the transform.

        Returns
        -------
        dict
            ``name``, ``type`` (``'orthographic'``), ``near``, ``far``.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> OrthoGraphicCamera('top', N, O).spec()['type']
        'orthographic'
        """
        return {"name": self.name, "type": "orthographic", "near": self.near, "far": self.far}

    def generate_scene_dict(self, constant_map=None) -> dict:
        """``{id(self): ...}``: PyDy's description of the camera at the first time evaluated.

        ``constant_map`` is taken as PyDy's cameras take it; a camera has no sizes.

        Parameters
        ----------
        constant_map : dict, optional
            Taken as PyDy's cameras take it; a camera has no sizes.

        Returns
        -------
        dict
            ``{id(self): description}``: name, type, frame, ``init_orientation``
            and the settings.

        Raises
        ------
        RuntimeError
            Before :meth:`evaluate_transformation_matrix`.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> camera = OrthoGraphicCamera('top', N, O)
        >>> _ = camera.generate_transformation_matrix(N, O)
        >>> _ = camera.generate_numeric_transform_function([], [])
        >>> _ = camera.evaluate_transformation_matrix([], [])
        >>> camera.generate_scene_dict()[id(camera)]['type']
        'OrthoGraphicCamera'
        """
        return _camera_dict(self, near=self.near, far=self.far)


def _camera_dict(camera: _Placed, **settings: float) -> dict:
    """``{id(camera): ...}``, PyDy's description of ``camera``, with its ``settings``."""
    # PyDy's cameras are visualization frames of a plain grey Shape(): these keys come with it
    return {id(camera): {"name": camera.name, "color": "grey", "material": "default",
                         "type": type(camera).__name__,
                         "reference_frame_name": str(camera.frame), "simulation_id": id(camera),
                         "init_orientation": camera._evaluated()[0], **settings}}
