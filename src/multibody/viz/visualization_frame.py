"""VisualizationFrame: a shape attached to a reference frame and a point.

The shape is drawn in the frame's local coordinates, centred on the point; a
:class:`~multibody.viz.Scene` turns each one into the 4x4 transform that maps
those local coordinates to the scene's (world) coordinates.

Examples
--------
>>> import sympy.physics.mechanics as me
>>> from multibody.viz.shapes import Sphere
>>> q = me.dynamicsymbols('q')
>>> N = me.ReferenceFrame('N'); A = N.orientnew('A', 'Axis', (q, N.z))
>>> O = me.Point('O'); P = O.locatenew('P', 2 * A.x)
>>> v = VisualizationFrame('ball', A, P, Sphere(0.1))
>>> v.transform(N, O)
Matrix([
[cos(q(t)), -sin(q(t)), 0, 2*cos(q(t))],
[sin(q(t)),  cos(q(t)), 0, 2*sin(q(t))],
[        0,          0, 1,           0],
[        0,          0, 0,           1]])
"""

from __future__ import annotations

import sympy as sm
import sympy.physics.mechanics as me

from .errors import VisualizationError
from .shapes import Shape

__all__ = ["VisualizationFrame", "VisualizationError", "position_from", "frame_and_point"]


def frame_and_point(items: list, name, kind: str, forms: str, args: tuple):
    """The frame and point of ``[frame, point | particle]`` or ``[rigid_body]``.

    How PyDy's visualization frames, cameras and lights are placed; ``kind``
    and ``forms`` say, in an error, what was being made and how it is called.

    Raises
    ------
    VisualizationError
        For any other arguments.
    """
    if len(items) == 1 and isinstance(items[0], me.RigidBody):
        return items[0].frame, items[0].masscenter
    if len(items) == 2:
        frame, origin = items
        if isinstance(origin, me.Particle):
            point = origin.point
        elif isinstance(origin, me.RigidBody):
            point = origin.masscenter
        else:
            point = origin
        if not isinstance(frame, me.ReferenceFrame):
            raise VisualizationError(f"{kind} {name!r}: {frame!r} is not a ReferenceFrame")
        if not isinstance(point, me.Point):
            raise VisualizationError(f"{kind} {name!r}: {point!r} is not a Point, Particle or "
                                     "RigidBody")
        return frame, point
    raise VisualizationError(f"{kind} takes {forms}, not {len(args)} argument(s): {args!r}")


def position_from(point: me.Point, reference_frame: me.ReferenceFrame, origin: me.Point,
                  what: str) -> sm.Matrix:
    """``point``'s position from ``origin`` as a 3x1 matrix of ``reference_frame`` components.

    Raises
    ------
    VisualizationError
        Starting with ``what``, if the position is not defined or cannot be
        expressed in ``reference_frame``.
    """
    try:
        vector = point.pos_from(origin)
    except ValueError as error:
        raise VisualizationError(
            f"{what}: the position of point {point} relative to the scene's origin {origin} "
            "is not defined") from error
    try:
        return vector.to_matrix(reference_frame) if vector != 0 else sm.zeros(3, 1)
    except ValueError as error:
        raise VisualizationError(
            f"{what}: the position of {point} cannot be expressed in the scene's frame "
            f"{reference_frame}") from error


class VisualizationFrame:
    """A :class:`~multibody.viz.shapes.Shape` attached to a frame and a point.

    Call it in one of the ways PyDy allows::

        VisualizationFrame([name,] frame, point, shape)
        VisualizationFrame([name,] frame, particle, shape)   # the particle's point
        VisualizationFrame([name,] rigid_body, shape)        # its frame and mass centre

    Parameters
    ----------
    name : str, optional
        The object's name in the scene (and in the viewer's
        ``multibodyViewer.matrix(name)``); defaults to the shape's name.
    frame : sympy.physics.vector.ReferenceFrame
        The shape's orientation: its local axes are this frame's x, y, z.
    point : Point, Particle or RigidBody
        The shape's centre.
    shape : Shape

    Examples
    --------
    >>> import sympy.physics.mechanics as me
    >>> from multibody.viz.shapes import Cube
    >>> N, O = me.ReferenceFrame('N'), me.Point('O')
    >>> VisualizationFrame('block', N, O, Cube(0.25)).name
    'block'
    """

    def __init__(self, *args):
        items = list(args)
        name = items.pop(0) if items and isinstance(items[0], str) else None
        if not items or not isinstance(items[-1], Shape):
            shape = items[-1] if items else None
            if len(items) in (2, 3) and not isinstance(shape, (me.ReferenceFrame, me.Point)):
                raise VisualizationError(f"VisualizationFrame {name!r}: {shape!r} is not a "
                                         "shape from multibody.viz.shapes")
            raise VisualizationError(
                "VisualizationFrame takes ([name,] frame, point | particle, shape) or "
                f"([name,] rigid_body, shape), not {len(args)} argument(s): {args!r}")
        shape = items.pop()
        frame, point = frame_and_point(items, name, type(self).__name__,
                                       "([name,] frame, point | particle, shape) or "
                                       "([name,] rigid_body, shape)", args)
        self.name = shape.name if name is None else name
        if not self.name.strip():
            raise VisualizationError("a VisualizationFrame's name must not be empty")
        self.frame = frame
        self.origin = point
        self.shape = shape

    @property
    def reference_frame(self) -> me.ReferenceFrame:
        """The frame (PyDy's name for :attr:`frame`); settable."""
        return self.frame

    @reference_frame.setter
    def reference_frame(self, frame: me.ReferenceFrame):
        if not isinstance(frame, me.ReferenceFrame):
            raise TypeError(f"reference_frame must be a ReferenceFrame, not {frame!r}")
        self.frame = frame

    def rotation(self, reference_frame: me.ReferenceFrame) -> sm.Matrix:
        """The 3x3 matrix taking local (frame) components to ``reference_frame`` components.

        Its columns are this frame's unit vectors expressed in ``reference_frame``:
        ``R[i, j] = n_i . f_j``, that is ``reference_frame.dcm(frame)``.
        """
        try:
            return reference_frame.dcm(self.frame)
        except ValueError as error:
            raise VisualizationError(
                f"VisualizationFrame {self.name!r}: the orientation of frame {self.frame} "
                f"relative to the scene's frame {reference_frame} is not defined") from error

    def position(self, reference_frame: me.ReferenceFrame, origin: me.Point) -> sm.Matrix:
        """The point's position from ``origin``, as components in ``reference_frame``."""
        return position_from(self.origin, reference_frame, origin,
                             f"VisualizationFrame {self.name!r}")

    def transform(self, reference_frame: me.ReferenceFrame, origin: me.Point) -> sm.Matrix:
        """The 4x4 homogeneous transform from local to scene coordinates (symbolic).

        ``[[R, p], [0, 1]]`` with ``R`` from :meth:`rotation` and ``p`` from
        :meth:`position`; three.js stores it column-major (``Matrix4.elements``).
        """
        matrix = sm.eye(4)
        matrix[:3, :3] = self.rotation(reference_frame)
        matrix[:3, 3] = self.position(reference_frame, origin)
        return matrix

    def __repr__(self) -> str:
        return (f"VisualizationFrame({self.name!r}, {self.frame}, {self.origin}, "
                f"{self.shape!r})")
