"""The interface every numerical engine implements, and the names of the backends.

An engine evaluates the equations (:meth:`Engine.rhs`, :meth:`Engine.direct`);
running it is :mod:`multibody.integrators`' job
(:func:`multibody.integrators.run.run`), and which engine a backend name
builds is :func:`multibody.codegen.backends.build_engine`'s.
"""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from collections.abc import Callable

import numpy as np
import sympy as sm

from ..equations import EquationsOfMotion

__all__ = ["Direct", "Engine"]


@dataclasses.dataclass(frozen=True)
class Direct:
    """What :meth:`Engine.direct` returns: the buffers ``call(t)`` reads."""

    x: np.ndarray
    p: np.ndarray
    r: np.ndarray
    call: Callable[[float], np.ndarray]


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

    def state_names(self) -> tuple[str, ...]:
        """The states' names, for failure messages."""
        from ..equations import symbol_name

        return tuple(symbol_name(s) for s in self.equations.states)

    def plain_expressions(self) -> list[sm.Expr]:
        """The equations in plain symbols with the input expressions substituted."""
        eom = self.equations
        r = eom.plain_symbols["r"]
        rule = {r[slot]: eom.to_plain(expr) for slot, expr in self.expressions.items()}
        return [e.xreplace(rule) if rule else e for e in eom.plain()]

    def plain_program(self) -> list[tuple[sm.Symbol, sm.Expr]]:
        """The equations' program (if any) in plain symbols, input expressions substituted."""
        eom = self.equations
        if not eom.program:
            return []
        r = eom.plain_symbols["r"]
        rule = {r[slot]: eom.to_plain(expr) for slot, expr in self.expressions.items()}
        return [(s, e.xreplace(rule) if rule else e) for s, e in eom.plain_program()]

    @abstractmethod
    def rhs(self, t: float, x: np.ndarray, p: np.ndarray, r: np.ndarray) -> np.ndarray:
        """``dx/dt`` at time ``t``, state ``x``, constants ``p`` and inputs ``r``."""

    def direct(self) -> Direct:
        """Buffers for ``x``, ``p``, ``r`` and ``call(t)``: :meth:`rhs` of what they hold.

        For callers that evaluate many times from Python (a PyDy-style rhs
        driven by ``odeint``): they write the buffers in place and call, with
        no checks on the way (the buffers have the right sizes). Each caller
        gets its own buffers; one is not for concurrent threads.
        """
        eom = self.equations
        x, p, r = (np.zeros(len(eom.states)), np.zeros(len(eom.constants)),
                   np.zeros(len(eom.specifieds)))
        return Direct(x, p, r, lambda t: self.rhs(t, x, p, r))
