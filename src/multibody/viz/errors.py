"""The viewer's exceptions, in a module of their own so that every other one can raise them.

Both are also importable from where they are used:
``multibody.viz.shapes.ShapeError`` and
``multibody.viz.visualization_frame.VisualizationError`` (and ``multibody.viz``).
"""

from __future__ import annotations

__all__ = ["VisualizationError", "ShapeError"]


class VisualizationError(ValueError):
    """A scene or visualization frame was given something it cannot draw."""


class ShapeError(ValueError):
    """A shape was given a bad colour, size, name or file."""
