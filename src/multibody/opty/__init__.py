"""opty 1.5's API on multibody's compiled collocation: ``from multibody.opty import Problem``.

Owns opty's ``Problem`` (:mod:`.problem`, with its ``eom_bounds`` and
``create_linear_initial_guess``, whose guess is :mod:`.guess`'s) and
``create_objective_function`` (:mod:`.utils`), so that opty's scripts run
with the import renamed. It may
import :mod:`multibody.optimize` (its C generation of constraints, Jacobian
and Hessian) and SymPy/NumPy/cyipopt; nothing in multibody imports it: only
the user does.

Examples
--------
>>> from multibody.opty import Problem, create_objective_function
>>> Problem.__name__
'Problem'
"""

from .problem import ConstraintCollocator, OptyInputError, Problem
from .utils import create_objective_function

__all__ = ["Problem", "ConstraintCollocator", "OptyInputError", "create_objective_function"]
