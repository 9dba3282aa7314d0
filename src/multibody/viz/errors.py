"""The viewer's exceptions, in a module of their own so that every other one can raise them.

They are also importable from where they are used:
``multibody.viz.shapes.ShapeError`` and
``multibody.viz.visualization_frame.VisualizationError`` (and ``multibody.viz``).
"""

from __future__ import annotations

__all__ = ["VisualizationError", "VisualizationTypeError", "ShapeError"]


class VisualizationError(ValueError):
    """A scene or visualization frame was given something it cannot draw.

    Examples
    --------
    >>> import sympy.physics.mechanics as me
    >>> from multibody.viz import VisualizationFrame
    >>> VisualizationFrame('ball', me.ReferenceFrame('N'), me.Point('O'), 'sphere')
    Traceback (most recent call last):
    ...
    multibody.viz.errors.VisualizationError: VisualizationFrame 'ball': 'sphere' is not a shape ...
    """


class VisualizationTypeError(VisualizationError, TypeError):
    """A :class:`VisualizationError` for a value of the wrong type: also a ``TypeError``.

    As PyDy raises there.

    Examples
    --------
    >>> import sympy.physics.mechanics as me
    >>> from multibody.viz import Scene
    >>> Scene('N', me.Point('O'))
    Traceback (most recent call last):
    ...
    multibody.viz.errors.VisualizationTypeError: the scene's frame must be a ReferenceFrame, not 'N'
    """


class ShapeError(ValueError):
    """A shape was given a bad colour, size, name or file.

    Examples
    --------
    >>> from multibody.viz import Sphere
    >>> Sphere(-1.0)
    Traceback (most recent call last):
    ...
    multibody.viz.errors.ShapeError: ...
    """
