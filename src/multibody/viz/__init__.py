"""3D animation: shapes on frames and points, played back in one offline HTML page.

As in the seed (PyDy's API with ``pydy`` replaced by ``multibody``)::

    from multibody.viz.shapes import Cube, Cylinder, Sphere, Plane
    from multibody.viz.visualization_frame import VisualizationFrame
    from multibody.viz import Scene

    scene = Scene(N, O, v1, v2, v3, v4, system=sys)
    scene.display_jupyter(axes_arrow_length=1.0)   # in a notebook
    scene.display()                                 # in the web browser
    scene.save_html('animation.html')               # a file that works offline
    scene.save_html('live.html', live=True)         # ... that re-simulates when sliders move
    scene.save_video('animation.mp4')               # MP4 or GIF, from the same page
    scene.create_static_html()                      # PyDy's pydy-resources/: index.html, JSON

:mod:`~multibody.viz.shapes` the shapes, :mod:`~multibody.viz.visualization_frame`
a shape on a frame and point, :mod:`~multibody.viz.scene` the user's Scene and
the modules it hands each job to (its description and checks, the motion, the
transforms as numbers, the page's data, PyDy's files, the display),
:mod:`~multibody.viz.page` the HTML page, :mod:`~multibody.viz.live` what the
page computes with (poses, equations), :mod:`~multibody.viz.live_hybrid` what a
live page needs for motions that jump (events, resets, impacts),
:mod:`~multibody.viz.contact_arrows` the contact forces drawn, :mod:`~multibody.viz.camera` and
:mod:`~multibody.viz.light` PyDy's cameras and lights, :mod:`~multibody.viz.video`
videos, :mod:`~multibody.viz.browser` the headless browser,
:mod:`~multibody.viz.seed_scene` the seed's scene, :mod:`~multibody.viz.checked`
the checked properties they all use, :mod:`~multibody.viz.errors` the exceptions.

What it may import: :mod:`multibody.atomic` (files written whole),
:mod:`multibody.equations` and :mod:`multibody.codegen` (the JavaScript printer
and the plain equations of a live page), :mod:`multibody.events` and
:mod:`multibody.contact` (the events, impact laws and contact forces a page
draws or re-runs); a :class:`multibody.System` is given
to it, never imported. It never imports :mod:`multibody.cli`, which builds on it.
"""

from .camera import OrthoGraphicCamera, PerspectiveCamera
from .errors import VisualizationTypeError
from .light import PointLight
from .live import apply_values
from .scene import Scene
from .shapes import (
    Box,
    Circle,
    Cone,
    Cube,
    Cylinder,
    Icosahedron,
    Mesh,
    Octahedron,
    Plane,
    Shape,
    ShapeError,
    Sphere,
    Tetrahedron,
    Torus,
    TorusKnot,
    Tube,
)
from .video import VideoUnavailable
from .visualization_frame import VisualizationError, VisualizationFrame

# The shapes here too, as PyDy's pydy.viz has them (from pydy.viz import Sphere).
__all__ = ["Scene", "VisualizationFrame", "VisualizationError", "VisualizationTypeError",
           "ShapeError", "Shape", "Box", "Cube", "Cylinder", "Cone", "Sphere", "Circle",
           "Plane", "Tetrahedron", "Octahedron", "Icosahedron", "Torus", "TorusKnot", "Tube",
           "Mesh",
           "PerspectiveCamera", "OrthoGraphicCamera", "PointLight", "apply_values",
           "VideoUnavailable"]
