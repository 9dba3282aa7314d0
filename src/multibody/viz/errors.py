"""The viewer's exceptions, in a module of their own so that every other one can raise them.

They are also importable from where they are used:
``multibody.viz.shapes.ShapeError`` and
``multibody.viz.visualization_frame.VisualizationError`` (and ``multibody.viz``).
"""

from __future__ import annotations

__all__ = ["VisualizationError", "VisualizationTypeError", "ShapeError"]


class VisualizationError(ValueError):
    """A scene or visualization frame was given something it cannot draw."""


class VisualizationTypeError(VisualizationError, TypeError):
    """A :class:`VisualizationError` for a value of the wrong type: also a ``TypeError``, as PyDy
    raises there."""


class ShapeError(ValueError):
    """A shape was given a bad colour, size, name or file."""
