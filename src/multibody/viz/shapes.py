"""Shapes to draw: the geometry and look of one object of a :class:`~multibody.viz.Scene`.

Each shape is drawn as the three.js geometry of the same name, in the local
coordinates of the frame it is attached to (see
:class:`~multibody.viz.visualization_frame.VisualizationFrame`), centred on the
frame's point, with the conventions PyDy uses:

=================  ==========================================================
Box, Cube          edges along the local x, y, z axes
Cylinder, Cone     axis along local y (a cone's tip at +y)
Plane, Circle      in the local xy plane; a Plane's ``length`` along y
Torus, TorusKnot   ring in the local xy plane
Tube               through the given points (local coordinates)
Mesh               the vertices of an STL or OBJ file, times ``scale``
=================  ==========================================================

Dimensions may be numbers or SymPy expressions of the system's constants (the
seed's ``Plane(l, l/4)``); they are evaluated with the constants of the
simulation when the scene is drawn. Colours are CSS colour names (the names
three.js knows, e.g. ``'azure'``, ``'mediumpurple'``) or hex strings
(``'#8a2be2'``, ``'#fff'``). A material (PyDy's names, :data:`MATERIALS`) says
how the surface looks over its colour: ``'metal'`` and ``'foil'`` shine,
``'water'`` is glossy and translucent, ``'dirt'`` and ``'grass'`` are matte and
mottled, ``'checkerboard'`` is checked in the colour and a contrasting shade.
As in PyDy, ``str()`` describes a shape, ``repr()`` is its class name and
:meth:`Shape.generate_dict` is PyDy's description of it.

Examples
--------
>>> import sympy as sm
>>> from multibody.viz.shapes import Cylinder, Plane
>>> l = sm.Symbol('l')
>>> Plane(l, l / 4, color='mediumpurple', name='cpendulum').evaluated({l: 2.0})
{'length': 2.0, 'width': 0.5}
>>> Cylinder(2.0, 0.02, color='azure', material='metal').spec()['color']
'#f0ffff'
>>> str(Cylinder(2.0, 0.02, color='azure', material='metal'))
'Cylinder unnamed color:azure material:metal length:2.0 radius:0.02'
"""

from __future__ import annotations

import math
import re
import struct
from collections.abc import Mapping, Sequence
from functools import lru_cache
from os import PathLike
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import sympy as sm

from .checked import Checked, non_empty_name
from .errors import ShapeError
from .page import b64

__all__ = [
    "Shape", "Box", "Cube", "Cylinder", "Cone", "Sphere", "Circle", "Plane",
    "Tetrahedron", "Octahedron", "Icosahedron", "Torus", "TorusKnot", "Tube", "Mesh",
    "ShapeError", "css_color", "MATERIALS",
]

#: PyDy's material names (:attr:`Shape.material`); the page draws each over the shape's colour.
MATERIALS = ("default", "checkerboard", "metal", "dirt", "foil", "water", "grass")


@lru_cache(maxsize=1)
def _css_colors() -> dict[str, str]:
    # The CSS Color Module Level 4 named colours: exactly the names three.js's Color accepts.
    from matplotlib.colors import CSS4_COLORS

    return {name.lower(): str(value).lower() for name, value in CSS4_COLORS.items()}


_HEX = re.compile(r"^#(?:[0-9a-fA-F]{3}|[0-9a-fA-F]{6})$")


def css_color(color: str) -> str:
    """The ``#rrggbb`` hex of a CSS colour name or hex string.

    Parameters
    ----------
    color : str
        A CSS colour name (case-insensitive, e.g. ``'MediumPurple'``),
        ``'#rgb'`` or ``'#rrggbb'``.

    Raises
    ------
    ShapeError
        If ``color`` is not one of those.

    Examples
    --------
    >>> css_color('azure'), css_color('#ABC')
    ('#f0ffff', '#aabbcc')
    """
    if not isinstance(color, str):
        raise ShapeError(f"color must be a CSS colour name or hex string, not {color!r}")
    text = color.strip()
    if _HEX.match(text):
        digits = text[1:].lower()
        if len(digits) == 3:
            digits = "".join(d * 2 for d in digits)
        return "#" + digits
    colors = _css_colors()
    key = text.lower().replace(" ", "")
    if key in colors:
        return colors[key]
    raise ShapeError(
        f"unknown color {color!r}: use a CSS colour name (e.g. 'azure', 'mediumpurple', "
        f"'grey') or a hex string like '#8a2be2'")


def _real(value: Any, what: str, constants: Mapping) -> float:
    """``value`` (a number or SymPy expression of ``constants``) as a finite float."""
    expr = sm.sympify(value)
    missing = sorted(map(str, expr.free_symbols - set(constants)))
    if missing:
        raise ShapeError(f"{what} = {value} depends on {', '.join(missing)}, which has no "
                         "numerical value among the constants")
    try:
        number = float(expr.subs(dict(constants)) if expr.free_symbols else expr)
    except TypeError as error:
        raise ShapeError(f"{what} = {value} is not a real number") from error
    if not math.isfinite(number):
        raise ShapeError(f"{what} must be finite, but it is {number:g}"
                         + (f" (= {value} with the constants)" if expr.free_symbols else ""))
    return number


def _number(value: Any, what: str, constants: Mapping) -> float:
    """``value`` (a number or SymPy expression of ``constants``) as a positive float."""
    number = _real(value, what, constants)
    if number <= 0.0:
        expr = sm.sympify(value)
        raise ShapeError(f"{what} must be positive, but it is {number:g}"
                         + (f" (= {value} with the constants)" if expr.free_symbols else ""))
    return number


def _check_dimension(value: Any, what: str) -> Any:
    """Reject a bad size as soon as it is given (expressions are checked when drawn)."""
    if isinstance(value, (str, bool)):
        raise ShapeError(f"{what} must be a number or SymPy expression, not {value!r}")
    try:
        expr = sm.sympify(value)
    except (sm.SympifyError, TypeError) as error:
        raise ShapeError(f"{what} must be a number or SymPy expression, not {value!r}") from error
    if not isinstance(expr, sm.Expr):
        raise ShapeError(f"{what} must be a number or SymPy expression, not {value!r}")
    if not expr.free_symbols:
        _number(expr, what, {})
    return value


def _color(value: str) -> str:
    css_color(value)                # a ShapeError (a ValueError) for an unknown one
    return value


def _material(value: str) -> str:
    if not isinstance(value, str):
        raise TypeError(f"material must be a str (one of {', '.join(MATERIALS)}), "
                        f"not {value!r}")
    if value.lower() not in MATERIALS:
        raise ShapeError(f"unknown material {value!r}: use one of {', '.join(MATERIALS)}")
    return value


def _opacity(value: float) -> float:
    if isinstance(value, (bool, str)):      # float(True) is 1.0, float('1') is 1.0
        raise ShapeError(f"opacity must be a number from 0 to 1, not {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError) as error:
        raise ShapeError(f"opacity must be a number from 0 to 1, not {value!r}") from error
    if not 0.0 <= number <= 1.0:
        raise ShapeError(f"opacity must be from 0 to 1, not {number:g}")
    return number


class Shape:
    """Base class: a name, a colour, a material, an opacity and some dimensions.

    Parameters
    ----------
    name : str, default 'unnamed'
        A label for the shape (the viewer names objects by their
        :class:`VisualizationFrame`).
    color : str, default 'grey'
        A CSS colour name or hex string; :attr:`color` returns it as given.
    material : str, default 'default'
        How the surface looks, one of :data:`MATERIALS` (PyDy's names, in
        any case: ``'METAL'`` is ``'metal'``); the page draws it over the colour.
    opacity : float, default 1.0
        From 0 (invisible) to 1 (opaque).

    Attributes
    ----------
    geometry_attrs : list of str
        The attributes that describe the geometry (PyDy's): what
        :meth:`generate_dict` and ``str()`` show. Append to it to carry an
        attribute of your own.

    Examples
    --------
    >>> shape = Shape(name='shape', color='blue', material='DIRT')
    >>> str(shape), repr(shape), shape.color
    ('Shape shape color:blue material:DIRT', 'Shape', 'blue')
    """

    #: The three.js geometry drawn for this shape.
    geometry: ClassVar[str] = ""
    #: The names of the size attributes, in constructor order.
    dimensions: ClassVar[tuple[str, ...]] = ()

    def __init__(self, name: str = "unnamed", color: str = "grey",
                 material: str = "default", opacity: float = 1.0):
        self.geometry_attrs = list(type(self).dimensions)
        self.name = name
        self.color = color
        self.material = material
        self.opacity = opacity

    name = Checked(non_empty_name("a shape's name must be a str, not {value!r}",
                                  "a shape's name must not be empty, not {value!r}",
                                  ShapeError),
                   "The shape's label (a non-empty str).")
    color = Checked(lambda shape, value: _color(value),
                    "The colour as given: a CSS name (``'azure'``) or a hex string "
                    "(``'#8a2be2'``).")
    material = Checked(lambda shape, value: _material(value),
                       "The material as given: one of :data:`MATERIALS`, in any case.")
    opacity = Checked(lambda shape, value: _opacity(value), "Opacity from 0 to 1.")

    def __setattr__(self, key: str, value: Any):
        if key in type(self).dimensions:
            value = _check_dimension(value, f"{type(self).__name__} {key}")
        super().__setattr__(key, value)

    @property
    def free_symbols(self) -> set:
        """The symbols the dimensions depend on.

        Examples
        --------
        >>> import sympy as sm
        >>> r = sm.Symbol('r')
        >>> ball = Sphere(r)
        >>> ball.free_symbols
        {r}
        """
        symbols: set = set()
        for value in self.size_expressions():
            symbols |= value.free_symbols
        return symbols

    def size_expressions(self) -> list[sm.Expr]:
        """The dimensions (and a tube's points), as SymPy expressions.

        Returns
        -------
        list of sympy.Expr
            In ``dimensions`` order.

        Examples
        --------
        >>> import sympy as sm
        >>> r = sm.Symbol('r')
        >>> ball = Sphere(r)
        >>> ball.size_expressions()
        [r]
        """
        return [sm.sympify(getattr(self, key)) for key in self.dimensions]

    def evaluated(self, constants: Mapping | None = None) -> dict[str, float]:
        """The dimensions as positive floats, with ``constants`` substituted.

        Parameters
        ----------
        constants : dict, optional
            ``{symbol: value}`` for the symbols of the dimensions.

        Returns
        -------
        dict
            ``{dimension name: float}``.

        Raises
        ------
        ShapeError
            If a dimension is not positive, or depends on a symbol without a value.

        Examples
        --------
        >>> import sympy as sm
        >>> r = sm.Symbol('r')
        >>> ball = Sphere(r)
        >>> ball.evaluated({r: 0.5})
        {'radius': 0.5}
        """
        constants = {} if constants is None else constants
        return {key: _number(getattr(self, key), f"{self._label} {key}", constants)
                for key in self.dimensions}

    def generate_dict(self, constant_map: Mapping | None = None) -> dict:
        """The shape as PyDy describes it: name, colour, material, type and ``geometry_attrs``.

        Parameters
        ----------
        constant_map : dict, optional
            ``{symbol: value}`` for the symbols of dimensions given as SymPy
            expressions (which become floats); other values are as given.

        Returns
        -------
        dict
            ``name``, ``color``, ``material``, ``type`` and each of ``geometry_attrs``.

        Raises
        ------
        ShapeError
            If an expression depends on a symbol ``constant_map`` has no value for.

        Examples
        --------
        >>> import sympy as sm
        >>> Cube(sm.Symbol('V') ** (1 / 3)).generate_dict(constant_map={sm.Symbol('V'): 27.0})
        {'name': 'unnamed', 'color': 'grey', 'material': 'default', 'type': 'Cube', 'length': 3.0}
        """
        constants = {} if constant_map is None else constant_map
        data = {"name": self.name, "color": self.color, "material": self.material,
                "type": repr(self)}
        for key in self.geometry_attrs:
            data[key] = _plain(getattr(self, key), f"{self._label} {key}", constants)
        return data

    @property
    def _label(self) -> str:
        return f"{type(self).__name__} {self.name!r}"

    def _args(self, size: dict[str, float]) -> list:
        """The three.js geometry constructor's arguments."""
        return [size[key] for key in self.dimensions]

    def _live_args(self, size: dict) -> list:
        """The arguments a live page recomputes when a constant moves (SymPy expressions)."""
        return self._args(size)

    def bounding_radius(self, constants: Mapping | None = None) -> float:
        """The radius of a sphere about the shape's centre that contains it.

        Parameters
        ----------
        constants : dict, optional
            ``{symbol: value}`` for the symbols of the dimensions.

        Returns
        -------
        float
            The radius (the page frames the scene with it).

        Raises
        ------
        ShapeError
            As for :meth:`evaluated`.

        Examples
        --------
        >>> import sympy as sm
        >>> r = sm.Symbol('r')
        >>> ball = Sphere(r)
        >>> ball.bounding_radius({r: 0.5})
        0.5
        """
        size = self.evaluated(constants)
        return math.sqrt(sum(v * v for v in size.values()))

    def spec(self, constants: Mapping | None = None) -> dict:
        """What the viewer page needs to build the shape: a JSON-able dict.

        Parameters
        ----------
        constants : dict, optional
            ``{symbol: value}`` for the symbols of the dimensions.

        Returns
        -------
        dict
            The three.js geometry and its arguments, colour, material,
            opacity, the shape's class and name.

        Raises
        ------
        ShapeError
            As for :meth:`evaluated`.

        Examples
        --------
        >>> import sympy as sm
        >>> r = sm.Symbol('r')
        >>> ball = Sphere(r)
        >>> spec = ball.spec({r: 0.5})
        >>> spec['geometry'], spec['args'][0], spec['color']
        ('SphereGeometry', 0.5, '#808080')
        """
        size = self.evaluated(constants)
        return {"geometry": self.geometry, "args": self._args(size),
                "color": css_color(self.color), "material": self.material.lower(),
                "opacity": self.opacity, "doubleSided": False, "shape": type(self).__name__,
                "name": self.name}

    def __str__(self) -> str:
        # PyDy's: the class, name, colour and material, then each geometry attribute, sorted
        words = [type(self).__name__, self.name, f"color:{self.color}",
                 f"material:{self.material}"]
        return " ".join(words + sorted(f"{key}:{getattr(self, key)}"
                                       for key in self.geometry_attrs))

    def __repr__(self) -> str:
        return type(self).__name__


def _plain(value: Any, what: str, constants: Mapping) -> Any:
    """``value`` with each SymPy expression in it a float (lists and arrays element-wise)."""
    if isinstance(value, sm.Basic):
        return _real(value, what, constants)
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v, what, constants) for v in value]
    return value


class Box(Shape):
    """A box: ``width`` along local x, ``height`` along y, ``depth`` along z.

    Parameters
    ----------
    width, height, depth : float or sympy.Expr
        Sizes along the local x, y and z axes.
    **kwargs
        ``name``, ``color``, ``material``, ``opacity`` (:class:`Shape`).

    Examples
    --------
    >>> Box(1.0, 2.0, 0.5, color='tan').evaluated()
    {'width': 1.0, 'height': 2.0, 'depth': 0.5}
    """

    geometry = "BoxGeometry"
    dimensions = ("width", "height", "depth")

    def __init__(self, width, height, depth, **kwargs):
        super().__init__(**kwargs)
        self.width, self.height, self.depth = width, height, depth

    def bounding_radius(self, constants=None) -> float:
        return 0.5 * super().bounding_radius(constants)


class Cube(Shape):
    """A cube of edge ``length``, edges along the local axes.

    Parameters
    ----------
    length : float or sympy.Expr
        The edge.
    **kwargs
        ``name``, ``color``, ``material``, ``opacity`` (:class:`Shape`).

    Examples
    --------
    >>> Cube(0.25, color='azure', name='block').evaluated()
    {'length': 0.25}
    """

    geometry = "BoxGeometry"
    dimensions = ("length",)

    def __init__(self, length, **kwargs):
        super().__init__(**kwargs)
        self.length = length

    def _args(self, size):
        return [size["length"]] * 3

    def bounding_radius(self, constants=None) -> float:
        return 0.5 * math.sqrt(3.0) * self.evaluated(constants)["length"]


class Cylinder(Shape):
    """A cylinder of ``length`` along the local y axis and ``radius``.

    Parameters
    ----------
    length : float or sympy.Expr
        Along the local y axis.
    radius : float or sympy.Expr
        Of the cross-section.
    **kwargs
        ``name``, ``color``, ``material``, ``opacity`` (:class:`Shape`).

    Examples
    --------
    >>> Cylinder(2.0, 0.02).evaluated()
    {'length': 2.0, 'radius': 0.02}
    """

    geometry = "CylinderGeometry"
    dimensions = ("length", "radius")

    def __init__(self, length, radius, **kwargs):
        super().__init__(**kwargs)
        self.length, self.radius = length, radius

    def _args(self, size):
        return [size["radius"], size["radius"], size["length"], 48]

    def bounding_radius(self, constants=None) -> float:
        size = self.evaluated(constants)
        return math.hypot(size["length"] / 2, size["radius"])


class Cone(Cylinder):
    """A cone of ``length`` along the local y axis (tip at +y) and base ``radius``.

    Parameters
    ----------
    length : float or sympy.Expr
        Along the local y axis, the tip at +y.
    radius : float or sympy.Expr
        Of the base.
    **kwargs
        ``name``, ``color``, ``material``, ``opacity`` (:class:`Shape`).

    Examples
    --------
    >>> Cone(1.0, 0.5).evaluated()
    {'length': 1.0, 'radius': 0.5}
    """

    geometry = "ConeGeometry"

    def _args(self, size):
        return [size["radius"], size["length"], 48]


class Sphere(Shape):
    """A sphere of ``radius``.

    Parameters
    ----------
    radius : float or sympy.Expr, default 10.0
        The radius (10 by default, as in PyDy).
    **kwargs
        ``name``, ``color``, ``material``, ``opacity`` (:class:`Shape`).

    Examples
    --------
    >>> Sphere(0.2, color='mediumpurple', name='bob').evaluated()
    {'radius': 0.2}
    """

    geometry = "SphereGeometry"
    dimensions = ("radius",)

    def __init__(self, radius=10.0, **kwargs):
        super().__init__(**kwargs)
        self.radius = radius

    def _args(self, size):
        return [size["radius"], 32, 16]

    def bounding_radius(self, constants=None) -> float:
        return self.evaluated(constants)["radius"]


class Circle(Sphere):
    """A flat disc of ``radius`` in the local xy plane, seen from both sides.

    Parameters
    ----------
    radius : float or sympy.Expr, default 10.0
        Of the disc.
    **kwargs
        ``name``, ``color``, ``material``, ``opacity`` (:class:`Shape`).

    Examples
    --------
    >>> Circle(0.5, color='black').evaluated()
    {'radius': 0.5}
    """

    geometry = "CircleGeometry"

    def _args(self, size):
        return [size["radius"], 48]

    def spec(self, constants=None) -> dict:
        return {**super().spec(constants), "doubleSided": True}


class Plane(Shape):
    """A rectangle, by default in the local xy plane: ``length`` along y, ``width`` along x.

    Seen from both sides. As in PyDy, the rectangle's normal is the local z
    axis, so with the page's y up (the default ``Scene(up=N.y)``) a plane on a
    frame that is not rotated stands as a wall. Give ``normal='y'`` for a
    floor there (or rotate the frame): the rectangle is turned by the
    smallest rotation taking local z to ``normal`` (for ``'y'``: ``length``
    along -z, ``width`` along x).

    Parameters
    ----------
    length, width : float or sympy expression
        The sides (along local y and x for the default normal).
    normal : {'x', 'y', 'z', '-x', '-y', '-z'} or sequence of 3 numbers, default 'z'
        The rectangle's normal in the frame's local coordinates.
    **kwargs
        ``name``, ``color``, ``material``, ``opacity`` (:class:`Shape`).

    Examples
    --------
    >>> Plane(2.0, 0.5).spec()['args']      # three.js PlaneGeometry(width, height)
    [0.5, 2.0]
    >>> floor = Plane(4.0, 4.0, normal='y')   # horizontal in a y-up scene
    >>> floor.normal
    (0.0, 1.0, 0.0)
    """

    geometry = "PlaneGeometry"
    dimensions = ("length", "width")

    def __init__(self, length=10.0, width=5.0, normal="z", **kwargs):
        super().__init__(**kwargs)
        self.length, self.width = length, width
        self.normal = normal

    @property
    def normal(self) -> tuple[float, float, float]:
        """The unit normal in local coordinates (set it as an axis name or three numbers).

        Examples
        --------
        >>> floor = Plane(4.0, 4.0, normal='y')
        >>> floor.normal
        (0.0, 1.0, 0.0)
        """
        return self._normal

    @normal.setter
    def normal(self, value):
        axes = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
        if isinstance(value, str):
            name = value.strip().lower()
            sign = -1.0 if name.startswith("-") else 1.0
            if name.lstrip("+-") not in axes:
                raise ShapeError(f"Plane normal must be 'x', 'y', 'z' (or '-x', ...) or three "
                                 f"numbers, not {value!r}")
            vector = sign * np.array(axes[name.lstrip("+-")])
        else:
            try:
                vector = np.array([float(v) for v in value])
            except (TypeError, ValueError):
                raise ShapeError(f"Plane normal must be 'x', 'y', 'z' (or '-x', ...) or three "
                                 f"numbers, not {value!r}") from None
            if vector.shape != (3,) or not np.all(np.isfinite(vector)) or \
                    not np.linalg.norm(vector) > 0:
                raise ShapeError(f"Plane normal must be three finite numbers, not all zero, "
                                 f"not {value!r}")
        x, y, z = (float(v) for v in vector / np.linalg.norm(vector))
        self._normal = (x, y, z)

    def _args(self, size):
        return [size["width"], size["length"]]

    def bounding_radius(self, constants=None) -> float:
        return 0.5 * super().bounding_radius(constants)

    def spec(self, constants=None) -> dict:
        spec = {**super().spec(constants), "doubleSided": True}
        if self.normal != (0.0, 0.0, 1.0):
            # PlaneGeometry's normal is +z: the page turns the geometry by this (column-major)
            turn = np.eye(4)
            turn[:3, :3] = _turn_z_to(np.array(self.normal))
            spec["geometryMatrix"] = turn.T.ravel().tolist()
        return spec


def _turn_z_to(n: np.ndarray) -> np.ndarray:
    """The smallest rotation taking +z to the unit vector ``n`` (half a turn about x for -z)."""
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, n)
    s, c = np.linalg.norm(axis), float(z @ n)
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = axis / s
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * kx + (1 - c) * kx @ kx                   # Rodrigues


class Tetrahedron(Sphere):
    """A regular tetrahedron inscribed in a sphere of ``radius``.

    Parameters
    ----------
    radius : float or sympy.Expr, default 10.0
        Of the circumscribed sphere.
    **kwargs
        ``name``, ``color``, ``material``, ``opacity`` (:class:`Shape`).

    Examples
    --------
    >>> Tetrahedron(0.5).evaluated()
    {'radius': 0.5}
    """

    geometry = "TetrahedronGeometry"

    def _args(self, size):
        return [size["radius"]]


class Octahedron(Tetrahedron):
    """A regular octahedron inscribed in a sphere of ``radius``.

    Parameters
    ----------
    radius : float or sympy.Expr, default 10.0
        Of the circumscribed sphere.
    **kwargs
        ``name``, ``color``, ``material``, ``opacity`` (:class:`Shape`).

    Examples
    --------
    >>> Octahedron(0.5).evaluated()
    {'radius': 0.5}
    """

    geometry = "OctahedronGeometry"


class Icosahedron(Tetrahedron):
    """A regular icosahedron inscribed in a sphere of ``radius``.

    Parameters
    ----------
    radius : float or sympy.Expr, default 10.0
        Of the circumscribed sphere.
    **kwargs
        ``name``, ``color``, ``material``, ``opacity`` (:class:`Shape`).

    Examples
    --------
    >>> Icosahedron(0.5).evaluated()
    {'radius': 0.5}
    """

    geometry = "IcosahedronGeometry"


class Torus(Shape):
    """A torus in the local xy plane: ``radius`` of the ring, ``tube_radius`` of the tube.

    Parameters
    ----------
    radius : float or sympy.Expr
        Of the ring (to the tube's centre).
    tube_radius : float or sympy.Expr
        Of the tube.
    **kwargs
        ``name``, ``color``, ``material``, ``opacity`` (:class:`Shape`).

    Examples
    --------
    >>> Torus(1.0, 0.1).evaluated()
    {'radius': 1.0, 'tube_radius': 0.1}
    """

    geometry = "TorusGeometry"
    dimensions = ("radius", "tube_radius")

    def __init__(self, radius, tube_radius, **kwargs):
        super().__init__(**kwargs)
        self.radius, self.tube_radius = radius, tube_radius

    def _args(self, size):
        return [size["radius"], size["tube_radius"], 24, 64]

    def bounding_radius(self, constants=None) -> float:
        size = self.evaluated(constants)
        return size["radius"] + size["tube_radius"]


class TorusKnot(Torus):
    """A (2, 3) torus knot of ``radius`` and ``tube_radius``.

    Parameters
    ----------
    radius : float or sympy.Expr
        Of the knot.
    tube_radius : float or sympy.Expr
        Of the tube.
    **kwargs
        ``name``, ``color``, ``material``, ``opacity`` (:class:`Shape`).

    Examples
    --------
    >>> TorusKnot(1.0, 0.1).evaluated()
    {'radius': 1.0, 'tube_radius': 0.1}
    """

    geometry = "TorusKnotGeometry"

    def _args(self, size):
        return [size["radius"], size["tube_radius"], 128, 16]

    def bounding_radius(self, constants=None) -> float:
        size = self.evaluated(constants)
        return 1.5 * size["radius"] + size["tube_radius"]


class Tube(Shape):
    """A tube of ``radius`` along a smooth curve through ``points`` (local coordinates).

    Parameters
    ----------
    radius : float or sympy.Expr
        The tube's radius.
    points : sequence of (x, y, z)
        At least two points; the coordinates may be SymPy expressions of constants.
    **kwargs
        ``name``, ``color``, ``material``, ``opacity`` (:class:`Shape`).

    Examples
    --------
    >>> Tube(0.1, [(0, 0, 0), (1, 0, 0), (1, 1, 0)]).spec()['points'][2]
    [1.0, 1.0, 0.0]
    """

    geometry = "TubeGeometry"
    dimensions = ("radius",)

    def __init__(self, radius, points: Sequence, **kwargs):
        super().__init__(**kwargs)
        self.geometry_attrs.append("points")
        self.radius = radius
        self.points = points

    @property
    def points(self) -> list:
        """The curve's points, as a new list of ``[x, y, z]`` (numbers as floats).

        Examples
        --------
        >>> Tube(0.1, [(0, 0, 0), (1, 0, 0)]).points
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]
        """
        return [[x if isinstance(x, sm.Basic) and x.free_symbols else float(x) for x in point]
                for point in self._points]

    @points.setter
    def points(self, value: Sequence):
        try:
            points = [tuple(p) for p in value]
        except TypeError as error:
            raise ShapeError(f"Tube points must be a sequence of (x, y, z), not {value!r}") \
                from error
        if len(points) < 2 or any(len(p) != 3 for p in points):
            raise ShapeError(f"Tube points must be at least two (x, y, z) triples, not {value!r}")
        for point in points:            # numbers now; expressions when drawn
            for x in point:
                if isinstance(x, (str, bool)):
                    raise ShapeError(f"Tube point {point} has {x!r}, which is not a number")
                try:
                    expr = sm.sympify(x)
                except (sm.SympifyError, TypeError) as error:
                    raise ShapeError(f"Tube point {point} has {x!r}, which is not a number") \
                        from error
                if not expr.free_symbols:
                    _real(expr, f"Tube point {point} coordinate", {})
        self._points = points

    def size_expressions(self) -> list[sm.Expr]:
        return super().size_expressions() + [sm.sympify(v) for point in self._points
                                             for v in point]

    def _points_evaluated(self, constants) -> list[list[float]]:
        constants = {} if constants is None else constants
        return [[_real(value, f"{self._label} point {point} coordinate", constants)
                 for value in point] for point in self._points]

    def _args(self, size):
        return [size["radius"], 64, 12]

    def _live_args(self, size):
        # the points too: the page builds the curve again from them
        return self._args(size) + [sm.sympify(v) for point in self._points for v in point]

    def bounding_radius(self, constants=None) -> float:
        points = np.array(self._points_evaluated(constants))
        return float(np.linalg.norm(points, axis=1).max()) + self.evaluated(constants)["radius"]

    def spec(self, constants=None) -> dict:
        return {**super().spec(constants), "points": self._points_evaluated(constants)}


class Mesh(Shape):
    """The triangles of an STL (binary or ASCII) or Wavefront OBJ file.

    Parameters
    ----------
    filepath : str or path-like
        The ``.stl`` or ``.obj`` file; it is read now and its triangles go
        into the page (the page never loads a file).
    scale : float, default 1.0
        Multiplies the file's coordinates (e.g. 0.001 for millimetres to metres).
    **kwargs
        ``name``, ``color``, ``material``, ``opacity`` (:class:`Shape`).

    Examples
    --------
    >>> import tempfile, os
    >>> path = os.path.join(tempfile.mkdtemp(), 'tri.obj')
    >>> _ = open(path, 'w').write('v 0 0 0\\nv 1 0 0\\nv 0 1 0\\nf 1 2 3\\n')
    >>> Mesh(path, color='tan').triangles.shape
    (1, 3, 3)
    """

    geometry = "BufferGeometry"
    dimensions = ("scale",)

    def __init__(self, filepath: str | PathLike, scale=1.0, **kwargs):
        super().__init__(**kwargs)
        self.filepath = Path(filepath)
        self.scale = scale
        self.triangles = _read_mesh(self.filepath)

    def _args(self, size):
        return []

    def _live_args(self, size):
        return [size["scale"]]          # the page scales the positions it has

    def bounding_radius(self, constants=None) -> float:
        scale = self.evaluated(constants)["scale"]
        return scale * float(np.linalg.norm(self.triangles.reshape(-1, 3), axis=1).max())

    def spec(self, constants=None) -> dict:
        scale = self.evaluated(constants)["scale"]
        positions = (self.triangles.reshape(-1) * scale).astype("<f4")
        return {**super().spec(constants), "doubleSided": True, "positions": b64(positions),
                "scale": scale}


def _read_mesh(path: Path) -> np.ndarray:
    """Triangles, shape ``(n, 3, 3)``, from an STL or OBJ file."""
    if not path.is_file():
        raise ShapeError(f"Mesh file {str(path)!r} does not exist")
    suffix = path.suffix.lower()
    data = path.read_bytes()
    if suffix == ".stl":
        triangles = _read_stl(data, path)
    elif suffix == ".obj":
        triangles = _read_obj(data.decode("utf-8", errors="replace"), path)
    else:
        raise ShapeError(f"Mesh file {str(path)!r} is neither .stl nor .obj")
    if triangles.size == 0:
        raise ShapeError(f"Mesh file {str(path)!r} has no triangles")
    if not np.all(np.isfinite(triangles)):
        raise ShapeError(f"Mesh file {str(path)!r} has coordinates that are not finite")
    return triangles


def _read_stl(data: bytes, path: Path) -> np.ndarray:
    # A binary STL's 80-byte header may itself start with "solid" (some exporters write
    # one), and some files carry bytes after the last facet: trust the facet count when
    # the size fits it exactly, else the ASCII keywords, else a count that fits.
    count = struct.unpack_from("<I", data, 80)[0] if len(data) >= 84 else None
    ascii_like = data.lstrip()[:5].lower() == b"solid" and b"\0" not in data \
        and re.search(rb"\bfacet\b", data) is not None
    if count is not None and (len(data) == 84 + 50 * count
                              or (not ascii_like and count > 0 and 84 + 50 * count <= len(data))):
        record = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)),
                           ("attribute", "<u2")])
        return np.frombuffer(data, dtype=record, count=count, offset=84)["vertices"] \
            .astype(float)
    text = data.decode("ascii", errors="replace")
    if not ascii_like:
        raise ShapeError(f"Mesh file {str(path)!r} is not a valid STL file")
    numbers = re.findall(r"vertex\s+(\S+)\s+(\S+)\s+(\S+)", text)
    try:
        vertices = np.array(numbers, dtype=float)
    except ValueError as error:
        raise ShapeError(f"Mesh file {str(path)!r} has a vertex that is not a number") \
            from error
    if len(vertices) % 3:
        raise ShapeError(f"Mesh file {str(path)!r} has facets without three vertices")
    return vertices.reshape(-1, 3, 3)


def _read_obj(text: str, path: Path) -> np.ndarray:
    vertices: list[list[float]] = []
    triangles: list[list[int]] = []
    for number, line in enumerate(text.splitlines(), start=1):
        parts = line.split()
        if not parts:
            continue
        try:
            if parts[0] == "v":
                if len(parts) < 4:
                    raise ValueError("a vertex needs x, y and z")
                vertices.append([float(x) for x in parts[1:4]])
            elif parts[0] == "f":
                corners = []
                for item in parts[1:]:
                    index = int(item.split("/")[0])
                    corners.append(index - 1 if index > 0 else len(vertices) + index)
                triangles.extend([corners[0], corners[i], corners[i + 1]]   # a fan of them
                                 for i in range(1, len(corners) - 1))
        except ValueError as error:
            raise ShapeError(f"Mesh file {str(path)!r} line {number} is not valid OBJ: "
                             f"{line.strip()!r}") from error
    if not triangles:
        return np.zeros((0, 3, 3))
    faces = np.array(triangles)
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise ShapeError(f"Mesh file {str(path)!r} has a face with a vertex index out of range")
    return np.array(vertices, dtype=float)[faces]
