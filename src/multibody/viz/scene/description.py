"""What a scene is made of, checked: its frames, shapes, cameras and lights, and the symbols
they use.

:func:`checked_model` is the one check of the whole description against the
motion's states and constants: names unique, every frame and point defined
relative to the scene's frame and origin, every expression a function of the
states, the constants and time only, every shape's size fixed. It returns the
symbolic 4x4 transforms it computed (:class:`Model`), which are kept and
computed again only when SymPy's frames or points changed.

Examples
--------
>>> import sympy.physics.mechanics as me
>>> N = me.ReferenceFrame('N')
>>> [round(x, 9) for x in _up_rotation(N, N.z)[4:11]]        # z to the page's y
[0.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0]
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me
from sympy.core.function import AppliedUndef

from ..camera import OrthoGraphicCamera, PerspectiveCamera
from ..errors import VisualizationError, VisualizationTypeError
from ..visualization_frame import VisualizationFrame

__all__ = ["Model", "checked_model", "check_symbols"]

_T = me.dynamicsymbols._t
_CONSTANTS_HINT = " (give its value with Scene(..., constants={symbol: value}))"


@dataclass
class Model:
    """The scene's symbolic model, checked: what the numbers are computed from.

    ``states`` and ``constants`` are None where they are not known yet (a
    scene still being made); ``expressions`` maps each visualization frame's
    name to its 4x4 transform; ``transforms`` is the cache of every item's
    transform (see :func:`checked_model`).
    """

    states: list | None
    constants: set | None
    expressions: dict[str, sm.Matrix] = field(default_factory=dict)
    transforms: dict = field(default_factory=dict)


def checked_model(*, frames: list, cameras: Sequence, lights: Sequence,
                  default_camera: Any, reference_frame: me.ReferenceFrame, origin: me.Point,
                  symbols: tuple[list | None, set | None], require_motion: Callable[[], None],
                  complete: bool, transforms: dict) -> Model:
    """The scene's symbolic model, checked: states, constant symbols, expressions.

    ``symbols`` are the motion's states and constant symbols;
    ``complete``: everything needed to draw must be there (else only what is
    given is checked, as when the scene is made). ``transforms`` is the
    previous model's cache (see :func:`_expression`).

    Raises
    ------
    VisualizationError
        Naming what is missing, undefined or not determined.
    """
    _unique_names(frames)
    states, constant_symbols = symbols
    if complete:
        if not frames:
            raise VisualizationError("the scene has no VisualizationFrame to draw (give "
                                     "some, or set scene.visualization_frames)")
        require_motion()
        if constant_symbols is None:
            constant_symbols = set()
    model = Model(states=states, constants=constant_symbols)
    taken = {item.name for item in frames}
    cache: dict = {}               # the transforms of the items there are now
    for item in frames:
        expr = _expression(item, reference_frame, origin, transforms, cache)
        model.expressions[item.name] = expr
        check_symbols(model, expr, f"VisualizationFrame {item.name!r}")
        _check_shape(model, item)
    for item in [*cameras, *lights]:
        what = f"{type(item).__name__} {item.name!r}"
        if isinstance(item, (PerspectiveCamera, OrthoGraphicCamera)) \
                and item is not default_camera:
            if item.name in taken:
                raise VisualizationError(f"cameras: the name {item.name!r} is taken "
                                         "(each camera needs a name of its own)")
            taken.add(item.name)
        check_symbols(model, _expression(item, reference_frame, origin, transforms, cache),
                      what)
    model.transforms = cache
    return model


def _expression(item: Any, reference_frame: me.ReferenceFrame, origin: me.Point,
                previous: dict, cache: dict) -> sm.Matrix:
    """``item``'s 4x4 transform (symbolic), computed again when what it is made of changed.

    SymPy's frames and points change in place (``orient_axis``,
    ``set_pos``): the key holds their orientations and positions as they
    are now, compared by value, not only which frame and point.
    """
    key = (item.frame, item.origin, reference_frame, origin,
           _geometry(item.frame, "_dcm_dict"), _geometry(item.origin, "_pos_dict"))
    old = previous.get(item)
    cache[item] = old if old is not None and None not in key and old[0] == key else (
        key, item.transform(reference_frame, origin))
    return cache[item][1]


def check_symbols(model: Model, expr: sm.Matrix, what: str) -> None:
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


def _check_shape(model: Model, item: VisualizationFrame) -> None:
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


def _geometry(start: Any, links: str) -> tuple | None:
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


def _unique_names(frames: list) -> list:
    """``frames``, or a VisualizationError for two of the same name."""
    seen: set[str] = set()
    for item in frames:
        if item.name in seen:
            raise VisualizationError(f"two visualization frames are named {item.name!r}: "
                                     "each needs a unique name")
        seen.add(item.name)
    return frames


def _items_of(items: Any, kind: str, allowed: tuple) -> list:
    if isinstance(items, (str, bytes)) or not isinstance(items, Iterable):
        raise VisualizationTypeError(f"{kind} must be a list, not {items!r}")
    items = list(items)
    for item in items:
        if not isinstance(item, allowed):
            raise VisualizationTypeError(f"{kind}: {item!r} is not a "
                                         + " or ".join(cls.__name__ for cls in allowed))
    return items


def _checked_up(frame: me.ReferenceFrame, up: Any) -> Any:
    """``up`` if it can be the scene's up (see :func:`_up_rotation`), else a VisualizationError."""
    _up_rotation(frame, up)
    return up


def _up_rotation(frame: me.ReferenceFrame, up: Any) -> list:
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
