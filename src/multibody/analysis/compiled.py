"""The compiled functions the analyses of a System use, made once per System and backend.

Its constraints (a :class:`~multibody.analysis.constraints.ConstraintSolver`
over their compiled residuals and Jacobians) and the Jacobians of its
right-hand side (for :func:`~multibody.analysis.linear.linearize` and
:func:`~multibody.analysis.equilibrium.equilibrium`), kept in the System's
cache of analysis functions (dropped when it is pickled).
"""

from __future__ import annotations

from typing import Any

from ..codegen.functions import constraint_functions
from ..codegen.functions import linear_functions as compiled_linear
from .constraints import ConstraintSolver

__all__ = ["constraint_solver", "linear_functions"]


def constraint_solver(system: Any) -> ConstraintSolver | None:
    """The :class:`multibody.System`'s constraint solver, or None if it is unconstrained."""
    equations = system.equations
    if not equations.constrained:
        return None
    key = ("constraints", system.backend)
    if key not in system._analysis:
        system._analysis[key] = ConstraintSolver(
            equations, constraint_functions(equations, system.backend))
    return system._analysis[key]


def linear_functions(system: Any) -> Any:
    """The compiled Jacobians of the :class:`multibody.System`'s right-hand side."""
    key = ("linear", system.backend)
    if key not in system._analysis:
        system._analysis[key] = compiled_linear(system.equations, system.backend)
    return system._analysis[key]
