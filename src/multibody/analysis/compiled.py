"""The compiled functions the analyses of a System use, made once per System and backend.

Its constraints (a :class:`~multibody.analysis.constraints.ConstraintSolver`
over their compiled residuals and Jacobians) and the Jacobians of its
right-hand side (for :func:`~multibody.analysis.linearize` and
:func:`~multibody.analysis.equilibrium`), kept in the System's
cache of analysis functions (dropped when it is pickled).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any, Protocol

import numpy as np

from ..codegen.functions import constraint_functions
from ..codegen.functions import linear_functions as compiled_linear
from ..equations import EquationsOfMotion
from .constraints import ConstraintSolver

__all__ = ["AnalysedSystem", "constraint_solver", "linear_functions"]


class AnalysedSystem(Protocol):
    """What the analyses read of a :class:`multibody.System` (a Protocol: that module
    imports this package)."""

    _analysis: dict  # the System's cache of compiled analysis functions

    @property
    def equations(self) -> EquationsOfMotion: ...
    @property
    def backend(self) -> str: ...
    @property
    def constants(self) -> Mapping: ...
    @property
    def constants_symbols(self) -> Iterable: ...
    @property
    def initial_conditions(self) -> Mapping: ...
    @property
    def specifieds(self) -> Mapping: ...
    @property
    def times(self) -> np.ndarray: ...


def constraint_solver(system: AnalysedSystem) -> ConstraintSolver | None:
    """The :class:`multibody.System`'s constraint solver, or None if it is unconstrained."""
    equations = system.equations
    if not equations.constrained:
        return None
    key = ("constraints", system.backend)
    if key not in system._analysis:
        system._analysis[key] = ConstraintSolver(
            equations, constraint_functions(equations, system.backend))
    return system._analysis[key]


def linear_functions(system: AnalysedSystem) -> Any:
    """The compiled Jacobians of the :class:`multibody.System`'s right-hand side."""
    key = ("linear", system.backend)
    if key not in system._analysis:
        system._analysis[key] = compiled_linear(system.equations, system.backend)
    return system._analysis[key]
