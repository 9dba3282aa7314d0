"""multibody: simulate, plot and animate ``sympy.physics.mechanics`` models.

Describe a mechanism with SymPy (frames, points, bodies, loads, Kane's or
Lagrange's method), then hand the formed method to :class:`System`::

    from multibody import System
    sys = System(kane, constants={...}, initial_conditions={...},
                 times=np.linspace(0, 20, 500))
    x = sys.integrate()

The path a model takes shows in the subpackages: :mod:`multibody.equations`
(from SymPy to one explicit form), :mod:`multibody.codegen` (code that
evaluates it), :mod:`multibody.integrators` (stepping it),
:mod:`multibody.results` (the trajectory), :mod:`multibody.plot`,
:mod:`multibody.analysis` (constraints, linearization, modes, equilibria),
:mod:`multibody.outputs` and :mod:`multibody.events`.

Imports run one way, from :class:`System` (a facade that hands each verb to
the package that owns it) down to the equations: :mod:`multibody.codegen`
never imports the packages that run its code, :mod:`multibody.integrators`
never imports the System, and :mod:`multibody.equations` none of its formers
(``tests/test_architecture.py`` checks it; the guide *How it works*,
``docs/guides/how-it-works.md``, is the map).
"""

from ._version import __version__
from .events import Event
from .system import System
from .tabulated import Tabulated

__all__ = ["Event", "System", "Tabulated", "__version__"]
