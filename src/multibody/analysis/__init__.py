"""Analysis of a system: constrained states, linear models, modes, equilibria.

Behind thin methods on :class:`multibody.System`:

- :meth:`~multibody.System.consistent_initial_conditions`: the dependent
  states of a constrained system solved from its constraints
  (:mod:`multibody.analysis.constraints`, :mod:`multibody.analysis.points`);
- :meth:`~multibody.System.linearize`: a :class:`LinearModel` ``x' = A x + B r``
  from compiled, exact Jacobians, with its eigenvalues, modes, state-space
  form and LQR gain (:mod:`multibody.analysis.linear`);
- :meth:`~multibody.System.equilibrium`: where the speeds stop changing
  (:mod:`multibody.analysis.equilibrium`);

and the compiled functions they share, made once per System
(:mod:`multibody.analysis.compiled`). Each function takes the System as an
argument: the package may import the equations, the inputs and the generated
code (:mod:`multibody.codegen`), never :mod:`multibody.system` (which
imports it) nor :mod:`multibody.integrators`' runs, which reach the
constraints through the System.
"""

from .constraints import ConstraintSolver, Partition
from .equilibrium import equilibrium
from .linear import LinearModel, linearize
from .points import consistent_initial_conditions, initial_state

__all__ = ["ConstraintSolver", "LinearModel", "Partition", "consistent_initial_conditions",
           "equilibrium", "initial_state", "linearize"]
