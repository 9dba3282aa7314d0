"""A catalog of ready-made models, each derived here with ``sympy.physics.mechanics``.

Each function returns a configured :class:`multibody.System` (constants,
initial conditions, inputs and times set) ready to ``integrate()``; each
model's ``derive()`` returns the SymPy objects behind it (symbols, frames,
points, bodies) for those who want to look inside or draw it. The catalog sits
above everything it uses (the System, the viewer's shapes for its scenes); only
the demos, the command line and the tests import it.

Examples
--------
>>> from multibody.models import multidof_holonomic
>>> sys = multidof_holonomic()
>>> sys.integrate().shape
(500, 6)
"""

from .chain_3d import chain_3d
from .contact_models import bouncing_ball, newtons_cradle, rimless_wheel
from .four_bar import four_bar
from .mass_spring_damper import mass_spring_damper
from .multi_mass_spring_damper import multi_mass_spring_damper
from .multidof_holonomic import multidof_holonomic
from .n_link_pendulum_on_cart import n_link_pendulum_on_cart
from .resting_ball import resting_ball
from .sliding_block import sliding_block
from .whipple_bicycle import whipple_bicycle

__all__ = ["bouncing_ball", "chain_3d", "four_bar", "mass_spring_damper",
           "multi_mass_spring_damper", "multidof_holonomic", "n_link_pendulum_on_cart",
           "newtons_cradle", "resting_ball", "rimless_wheel", "sliding_block",
           "whipple_bicycle"]
