"""Trajectory optimization by direct collocation on the compiled equations of motion.

Owns the collocation schemes (:mod:`.collocation`), the problem's
variables, bounds and constraint layout (:mod:`.problem`), the generated C
of its constraints, sparse Jacobian and exact sparse Hessian of the
Lagrangian (:mod:`.c_problem`), the solvers (:mod:`.solvers`: IPOPT through
cyipopt, SciPy's trust-constr), the results (:mod:`.results`) and parameter
identification (:mod:`.identification`: constants and initial states fitted to data).

It may import :mod:`multibody.equations`, :mod:`multibody.codegen`,
:mod:`multibody.integrators` and :mod:`multibody.results`; nothing may
import it but :mod:`multibody.system` and :mod:`multibody.cli`.

Examples
--------
>>> from multibody.optimize import optimal_control, METHODS
>>> METHODS
('backward_euler', 'midpoint', 'trapezoid', 'hermite_simpson')
"""

from .collocation import DEFAULT_METHOD, SCHEMES
from .identification import IdentificationResult, identify
from .problem import OptimalControlProblem, OptimizeInputError, optimal_control
from .results import OptimalControlResult
from .solvers import ipopt_available

#: The collocation methods by name.
METHODS = tuple(SCHEMES)

__all__ = ["optimal_control", "OptimalControlProblem", "OptimalControlResult",
           "identify", "IdentificationResult", "OptimizeInputError", "METHODS",
           "DEFAULT_METHOD", "ipopt_available"]
