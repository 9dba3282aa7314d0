"""The seed's animation: the block, both pendulums and the bob, as the seed draws them.

Examples
--------
>>> from multibody.models.multidof_holonomic import derive, multidof_holonomic
>>> model = derive()
>>> s = scene(model, multidof_holonomic(model))
>>> [v.name for v in s.visualization_frames]
['block', 'cpendulum', 'spendulum', 'bob']
"""

from __future__ import annotations

from types import SimpleNamespace

from .scene import Scene
from .shapes import Cube, Cylinder, Plane, Sphere
from .visualization_frame import VisualizationFrame

__all__ = ["scene"]


def scene(model: SimpleNamespace, system) -> Scene:
    """The seed's :class:`~multibody.viz.Scene` of the multidof holonomic system.

    Parameters
    ----------
    model : types.SimpleNamespace
        What :func:`multibody.models.multidof_holonomic.derive` returned.
    system : multibody.System
        The system built from that model (e.g. ``multidof_holonomic(model)``).

    Returns
    -------
    Scene
        A 0.25 m azure cube for the block, an ``l`` by ``l/4`` purple plate
        hanging along ``B.y`` for the compound pendulum, a thin ``l`` long
        cylinder along ``C.y`` for the simple pendulum and a 0.2 m purple
        sphere for the bob; then e.g. ``scene.save_html('animation.html',
        axes_arrow_length=1.0)``.

    Examples
    --------
    >>> from multibody.models.multidof_holonomic import derive, multidof_holonomic
    >>> model = derive()
    >>> scene(model, multidof_holonomic(model))
    Scene(N, O, objects: block, cpendulum, spendulum, bob)
    """
    m = model
    l = m.l
    block_shape = Cube(0.25, color="azure", name="block")
    cpendulum_shape = Plane(l, l / 4, color="mediumpurple", name="cpendulum")
    spendulum_shape = Cylinder(l, 0.02, color="azure", name="spendulum")
    bob_shape = Sphere(0.2, color="mediumpurple", name="bob")
    # The plate and the rod are centred on their geometric centres, not the mass centres.
    v1 = VisualizationFrame("block", m.N, m.Pab, block_shape)
    v2 = VisualizationFrame("cpendulum", m.B, m.Pab.locatenew("Bc", -l / 2 * m.B.y),
                            cpendulum_shape)
    v3 = VisualizationFrame("spendulum", m.C, m.Pbc.locatenew("Cc", -l / 2 * m.C.y),
                            spendulum_shape)
    v4 = VisualizationFrame("bob", m.C, m.Pc, bob_shape)
    return Scene(m.N, m.O, v1, v2, v3, v4, system=system, name="multidof holonomic")
