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

import functools
from collections.abc import Iterable, Mapping, Sequence

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me
from sympy.core.function import AppliedUndef

from .checked import Checked, non_empty_name, of_type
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


# The checks of the frame and point of what is placed (a visualization frame, camera, light).
_a_frame = of_type(me.ReferenceFrame,
                   "{owner._what}: reference_frame must be a ReferenceFrame, not {value!r}")
_a_point = of_type(me.Point, "{owner._what}: origin must be a Point, not {value!r}")


class _PyDyTransforms:
    """PyDy's transformation-matrix methods, shared by visualization frames, cameras and lights.

    Subclasses have ``name``, ``frame`` and ``origin``. PyDy's layout is the
    transpose of :meth:`VisualizationFrame.transform`: the rotation
    ``frame.dcm(reference_frame)`` in the upper left, the position as the
    last *row*, so its 16 numbers read row by row are three.js's
    ``Matrix4.elements`` (column-major).
    """

    name: str
    frame: me.ReferenceFrame
    origin: me.Point
    _transform: sm.Matrix | None = None
    _numeric_transform = None
    _visualization_matrix: list | None = None

    @property
    def _what(self) -> str:
        return f"{type(self).__name__} {self.name!r}"

    def _rotation(self, reference_frame: me.ReferenceFrame) -> sm.Matrix:
        """``reference_frame.dcm(frame)``: local components to ``reference_frame``'s."""
        try:
            return reference_frame.dcm(self.frame)
        except ValueError as error:
            raise VisualizationError(
                f"{self._what}: the orientation of frame {self.frame} relative to the "
                f"scene's frame {reference_frame} is not defined") from error

    def generate_transformation_matrix(self, reference_frame: me.ReferenceFrame,
                                       point: me.Point) -> sm.Matrix:
        """The 4x4 symbolic transform relative to ``reference_frame`` and ``point`` (PyDy's).

        Rows and columns 0 to 2 are ``frame.dcm(reference_frame)``; row 3 is
        the position of the origin from ``point`` in ``reference_frame``
        components, then 1.

        Raises
        ------
        VisualizationError
            If the orientation or position relative to them is not defined.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> from multibody.viz.shapes import Sphere
        >>> q = me.dynamicsymbols('q')
        >>> N = me.ReferenceFrame('N'); A = N.orientnew('A', 'Axis', (q, N.z))
        >>> O = me.Point('O'); P = O.locatenew('P', 2 * N.x)
        >>> VisualizationFrame(A, P, Sphere()).generate_transformation_matrix(N, O)
        Matrix([
        [ cos(q(t)), sin(q(t)), 0, 0],
        [-sin(q(t)), cos(q(t)), 0, 0],
        [         0,         0, 1, 0],
        [         2,         0, 0, 1]])
        """
        try:
            rotation = self.frame.dcm(reference_frame)
        except ValueError as error:
            raise VisualizationError(
                f"{self._what}: the orientation of frame {self.frame} relative to "
                f"{reference_frame} is not defined") from error
        matrix = sm.eye(4)
        matrix[:3, :3] = rotation
        matrix[3, :3] = position_from(self.origin, reference_frame, point, self._what).T
        self._transform = matrix
        self._numeric_transform = None
        self._visualization_matrix = None
        return matrix

    def generate_numeric_transform_function(self, dynamic_variables: Sequence,
                                            constant_variables: Iterable) -> list:
        """Compile :meth:`generate_transformation_matrix`'s result into numbers (PyDy's).

        Parameters
        ----------
        dynamic_variables : sequence of functions of time
            The states (or any functions of time, or their derivatives) the
            transform depends on, in the order of the values to come.
        constant_variables : iterable of symbols
            The constants it depends on, in order (``constants.keys()``).

        Returns
        -------
        list of 16 callables
            Element ``i`` of the flattened matrix as a function of the dynamic
            values then the constant values, ``f(*dynamic, *constants)``.
            :meth:`evaluate_transformation_matrix` evaluates all at once.

        Raises
        ------
        VisualizationError
            If there is no transform yet, or it depends on something that is
            neither among ``dynamic_variables`` nor ``constant_variables``.
        """
        if self._transform is None:
            raise VisualizationError(f"{self._what}: call generate_transformation_matrix("
                                     "reference_frame, point) first")
        dynamic = list(dynamic_variables)
        constants = list(constant_variables)
        x = [sm.Dummy(f"x{i}") for i in range(len(dynamic))]
        p = [sm.Dummy(f"p{i}") for i in range(len(constants))]
        rule = dict(zip(dynamic, x))
        rule.update(zip(constants, p))
        # top-down: a derivative given as a variable is replaced before the function in it
        exprs = [sm.sympify(e).xreplace(rule) for e in self._transform]
        leftover = set()
        for expr in exprs:
            leftover |= expr.atoms(sm.Derivative) | expr.atoms(AppliedUndef)
            leftover |= expr.free_symbols - set(x) - set(p)
        if leftover:
            raise VisualizationError(
                f"{self._what}: the transform depends on "
                f"{', '.join(sorted(map(str, leftover)))}, which is neither among the dynamic "
                "variables nor the constants given")
        compiled = sm.lambdify([x, p], exprs, modules="numpy", cse=True)
        self._numeric_transform = (compiled, len(dynamic), len(constants))
        self._visualization_matrix = None
        return [functools.partial(_element, compiled, len(dynamic), i) for i in range(16)]

    def evaluate_transformation_matrix(self, dynamic_values, constant_values) -> list:
        """The transform's 16 numbers at each time (PyDy's): a list of ``n`` lists.

        Parameters
        ----------
        dynamic_values : array_like, shape (m,) or (n, m)
            The dynamic variables' values, at one time or at each of ``n``.
        constant_values : iterable of float, length p
            The constants' values (``constants.values()``).

        Raises
        ------
        VisualizationError
            Before :meth:`generate_numeric_transform_function`, or for values
            of the wrong shape.
        """
        if self._numeric_transform is None:
            raise VisualizationError(f"{self._what}: call generate_numeric_transform_function("
                                     "dynamic_variables, constant_variables) first")
        compiled, m, k = self._numeric_transform
        states = np.asarray(dynamic_values, dtype=float)
        if states.ndim == 1 and states.size == m:
            states = states[None, :]
        if states.ndim != 2 or states.shape[1] != m:
            raise VisualizationError(f"{self._what}: dynamic_values must have shape ({m},) or "
                                     f"(n, {m}), not {states.shape}")
        constants = [float(v) for v in constant_values]
        if len(constants) != k:
            raise VisualizationError(f"{self._what}: {len(constants)} constant value(s) for "
                                     f"{k} constant variable(s)")
        n = states.shape[0]
        out = compiled(list(states.T), constants)
        # a constant element comes back as one number: one per time
        matrix = np.stack([np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in out],
                          axis=-1)
        self._visualization_matrix = matrix.tolist()
        return self._visualization_matrix

    def _evaluated(self) -> list:
        if self._visualization_matrix is None:
            raise RuntimeError(f"{self._what}: no numbers yet: call generate_transformation_"
                               "matrix, generate_numeric_transform_function and "
                               "evaluate_transformation_matrix first")
        return self._visualization_matrix

    def generate_simulation_dict(self) -> dict:
        """``{id(self): the evaluated matrices}``, PyDy's simulation data for this object."""
        return {id(self): self._evaluated()}


def _element(compiled, m: int, i: int, *args):
    return compiled(list(args[:m]), list(args[m:]))[i]


class VisualizationFrame(_PyDyTransforms):
    """A :class:`~multibody.viz.shapes.Shape` attached to a frame and a point.

    Call it in one of the ways PyDy allows::

        VisualizationFrame([name,] frame, point, shape)
        VisualizationFrame([name,] frame, particle, shape)   # the particle's point
        VisualizationFrame([name,] rigid_body, shape)        # its frame and mass centre

    Parameters
    ----------
    *args : name, frame, point, shape
        In one of the forms above:

        - ``name`` (str, optional): the object's name in the scene (and in
          the viewer's ``multibodyViewer.matrix(name)``); defaults to the
          shape's name.
        - ``frame`` (sympy.physics.vector.ReferenceFrame): the shape's
          orientation: its local axes are this frame's x, y, z.
        - ``point`` (Point, Particle or RigidBody): the shape's centre.
        - ``shape`` (Shape): what is drawn.

    Raises
    ------
    VisualizationError
        For arguments in none of these forms, or a last one that is no shape.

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
        self.frame = frame
        self.origin = point
        self.shape = shape

    name = Checked(non_empty_name("a VisualizationFrame's name must be a str, not {value!r}",
                                  "a VisualizationFrame's name must not be empty",
                                  VisualizationError),
                   "The object's name in the scene (a non-empty str); settable.")
    frame = Checked(_a_frame, "The shape's orientation (PyDy's :attr:`reference_frame`); "
                              "settable.")
    reference_frame = frame
    origin = Checked(_a_point, "The shape's centre; settable.")
    shape = Checked(of_type(Shape, "{owner._what}: shape must be a shape from "
                                   "multibody.viz.shapes, not {value!r}"),
                    "The shape drawn; settable.")

    def rotation(self, reference_frame: me.ReferenceFrame) -> sm.Matrix:
        """The 3x3 matrix taking local (frame) components to ``reference_frame`` components.

        Its columns are this frame's unit vectors expressed in ``reference_frame``:
        ``R[i, j] = n_i . f_j``, that is ``reference_frame.dcm(frame)``.

        Parameters
        ----------
        reference_frame : sympy.physics.vector.ReferenceFrame
            The scene's frame.

        Returns
        -------
        sympy.Matrix
            3x3.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> from multibody.viz import VisualizationFrame, Sphere
        >>> q = me.dynamicsymbols('q')
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> A = N.orientnew('A', 'Axis', (q, N.z))
        >>> ball = VisualizationFrame('ball', A, O.locatenew('P', 2 * A.x), Sphere(0.1))
        >>> ball.rotation(N)
        Matrix([
        [cos(q(t)), -sin(q(t)), 0],
        [sin(q(t)),  cos(q(t)), 0],
        [        0,          0, 1]])
        """
        return self._rotation(reference_frame)

    def position(self, reference_frame: me.ReferenceFrame, origin: me.Point) -> sm.Matrix:
        """The point's position from ``origin``, as components in ``reference_frame``.

        Parameters
        ----------
        reference_frame : sympy.physics.vector.ReferenceFrame
            The scene's frame.
        origin : sympy.physics.vector.Point
            The scene's origin.

        Returns
        -------
        sympy.Matrix
            3x1.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> from multibody.viz import VisualizationFrame, Sphere
        >>> q = me.dynamicsymbols('q')
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> A = N.orientnew('A', 'Axis', (q, N.z))
        >>> ball = VisualizationFrame('ball', A, O.locatenew('P', 2 * A.x), Sphere(0.1))
        >>> ball.position(N, O).T
        Matrix([[2*cos(q(t)), 2*sin(q(t)), 0]])
        """
        return position_from(self.origin, reference_frame, origin,
                             f"VisualizationFrame {self.name!r}")

    def transform(self, reference_frame: me.ReferenceFrame, origin: me.Point) -> sm.Matrix:
        """The 4x4 homogeneous transform from local to scene coordinates (symbolic).

        ``[[R, p], [0, 1]]`` with ``R`` from :meth:`rotation` and ``p`` from
        :meth:`position`; three.js stores it column-major (``Matrix4.elements``).

        Parameters
        ----------
        reference_frame : sympy.physics.vector.ReferenceFrame
            The scene's frame.
        origin : sympy.physics.vector.Point
            The scene's origin.

        Returns
        -------
        sympy.Matrix
            4x4.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> from multibody.viz import VisualizationFrame, Sphere
        >>> q = me.dynamicsymbols('q')
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> A = N.orientnew('A', 'Axis', (q, N.z))
        >>> ball = VisualizationFrame('ball', A, O.locatenew('P', 2 * A.x), Sphere(0.1))
        >>> ball.transform(N, O)[:, 3].T
        Matrix([[2*cos(q(t)), 2*sin(q(t)), 0, 1]])
        """
        matrix = sm.eye(4)
        matrix[:3, :3] = self.rotation(reference_frame)
        matrix[:3, 3] = self.position(reference_frame, origin)
        return matrix

    def generate_scene_dict(self, constant_map: Mapping | None = None) -> dict:
        """``{id(self): ...}``: PyDy's description of the object at the first time evaluated.

        The shape's :meth:`~multibody.viz.shapes.Shape.generate_dict` (with
        ``constant_map`` for sizes given as expressions), the name, the
        frame's name, ``simulation_id`` and ``init_orientation`` (the first
        matrix :meth:`evaluate_transformation_matrix` gave).

        Parameters
        ----------
        constant_map : dict, optional
            ``{symbol: value}`` for the shape's sizes given as expressions.

        Returns
        -------
        dict
            ``{id(self): description}``.

        Raises
        ------
        RuntimeError
            Before :meth:`evaluate_transformation_matrix`.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> from multibody.viz import VisualizationFrame, Sphere
        >>> q = me.dynamicsymbols('q')
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> A = N.orientnew('A', 'Axis', (q, N.z))
        >>> ball = VisualizationFrame('ball', A, O.locatenew('P', 2 * A.x), Sphere(0.1))
        >>> _ = ball.generate_transformation_matrix(N, O)
        >>> _ = ball.generate_numeric_transform_function([q], [])
        >>> _ = ball.evaluate_transformation_matrix([0.0], [])
        >>> ball.generate_scene_dict()[id(ball)]['name']
        'ball'
        """
        info = self.shape.generate_dict(constant_map=constant_map)
        info.update(name=self.name, reference_frame_name=str(self.frame),
                    simulation_id=id(self), init_orientation=self._evaluated()[0])
        return {id(self): info}

    def __str__(self) -> str:
        return f"VisualizationFrame {self.name}"

    def __repr__(self) -> str:
        return f"VisualizationFrame({self.name!r}, {self.frame}, {self.origin}, {self.shape})"
