"""The interface every numerical engine implements, and how one is chosen."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
import sympy as sm

from ..equations import EquationsOfMotion
from ..inputs import InputPlan
from ..integrators import IntegrationOptions, integrate_scipy

__all__ = ["Engine", "build_engine"]


class Engine(ABC):
    """Equations of motion turned into numbers.

    An engine is built once per system and per set of input *expressions*
    (those are compiled in); constants and numeric inputs are passed at each
    call, so changing them never rebuilds anything.

    Parameters
    ----------
    equations : EquationsOfMotion
        What to evaluate.
    expressions : dict
        ``{slot: sympy.Expr}``: specified inputs given as expressions of time,
        states and constants, compiled in place of ``r[slot]``.
    """

    def __init__(self, equations: EquationsOfMotion, expressions: dict[int, sm.Expr]):
        self.equations = equations
        self.expressions = dict(expressions)

    def plain_expressions(self) -> list[sm.Expr]:
        """The equations in plain symbols with the input expressions substituted."""
        eom = self.equations
        r = eom.plain_symbols["r"]
        rule = {r[slot]: eom.to_plain(expr) for slot, expr in self.expressions.items()}
        return [e.xreplace(rule) if rule else e for e in eom.plain()]

    @abstractmethod
    def rhs(self, t: float, x: np.ndarray, p: np.ndarray, r: np.ndarray) -> np.ndarray:
        """``dx/dt`` at time ``t``, state ``x``, constants ``p`` and inputs ``r``."""

    def integrate(self, times: np.ndarray, x0: np.ndarray, p: np.ndarray,
                  inputs: InputPlan, options: IntegrationOptions) -> np.ndarray:
        """States at ``times``, shape ``(len(times), len(x0))``.

        The default steps :meth:`rhs` with SciPy; compiled engines override it
        with a loop that runs in compiled code.
        """
        if inputs.callbacks:
            def rhs(t, x):
                return self.rhs(t, x, p, inputs.values(x, t))
        else:
            r = inputs.constant

            def rhs(t, x):
                return self.rhs(t, x, p, r)
        return integrate_scipy(rhs, times, x0, options)


def build_engine(equations: EquationsOfMotion, expressions: dict[int, sm.Expr],
                 backend: str = "numpy") -> Engine:
    """Build the engine named ``backend`` for ``equations``.

    Parameters
    ----------
    equations : EquationsOfMotion
    expressions : dict
        Input expressions to compile in, ``{slot: expr}``.
    backend : {'numpy'}
        Which engine.

    Examples
    --------
    >>> import sympy as sm, sympy.physics.mechanics as me
    >>> from multibody.models import mass_spring_damper
    >>> sys = mass_spring_damper()
    >>> engine = build_engine(sys.equations, {})
    >>> type(engine).__name__
    'NumpyEngine'
    """
    if backend == "numpy":
        from .numpy_engine import NumpyEngine
        return NumpyEngine(equations, expressions)
    raise ValueError(f"backend {backend!r} is not one of: 'numpy'")
