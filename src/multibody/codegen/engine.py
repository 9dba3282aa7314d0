"""The interface every numerical engine implements, and how one is chosen."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
import sympy as sm

from ..equations import EquationsOfMotion
from ..inputs import InputPlan
from ..errors import InputError, IntegrationError
from ..integrators import IntegrationOptions, integrate_scipy

__all__ = ["BACKENDS", "Engine", "build_engine", "check_backend"]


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
                try:
                    r = inputs.values(x, t)
                except InputError as error:
                    # Checked fine at the start: going bad mid-run is a failure of
                    # this integration, reported as the compiled engines do.
                    raise IntegrationError(str(error), t) from error
                return self.rhs(t, x, p, r)
        else:
            r = inputs.constant

            def rhs(t, x):
                return self.rhs(t, x, p, r)
        return integrate_scipy(rhs, times, x0, options)


#: The backends :func:`build_engine` (and ``System(backend=...)``) accepts.
BACKENDS = ("auto", "c", "numpy")


def build_engine(equations: EquationsOfMotion, expressions: dict[int, sm.Expr],
                 backend: str = "auto") -> Engine:
    """Build the engine named ``backend`` for ``equations``.

    Parameters
    ----------
    equations : EquationsOfMotion
    expressions : dict
        Input expressions to compile in, ``{slot: expr}``.
    backend : {'auto', 'c', 'numpy'}
        'c': generated C, compiled and cached
        (:class:`~multibody.codegen.c_engine.CEngine`); 'numpy': lambdify
        (:class:`~multibody.codegen.numpy_engine.NumpyEngine`); 'auto': C if
        a C compiler works, else NumPy with one warning.

    Raises
    ------
    ValueError
        For an unknown ``backend``.
    CompilerNotFoundError
        For 'c' without a compiler.
    CompilerError
        If the compiler rejects the generated code (never silently ignored).

    Examples
    --------
    >>> import sympy as sm, sympy.physics.mechanics as me
    >>> from multibody.models import mass_spring_damper
    >>> sys = mass_spring_damper()
    >>> engine = build_engine(sys.equations, {}, backend="numpy")
    >>> type(engine).__name__
    'NumpyEngine'
    """
    check_backend(backend)
    if backend in ("c", "auto"):
        from .c_engine import CEngine
        from .compile import find_compiler

        compiler = find_compiler()
        if compiler is not None or backend == "c":
            return CEngine(equations, expressions, compiler)
        import warnings

        warnings.warn(
            "multibody: no working C compiler (tried $MULTIBODY_CC, $CC, cc; or "
            "MULTIBODY_DISABLE_C is set), so the slower NumPy engine is used",
            RuntimeWarning, stacklevel=3)
    from .numpy_engine import NumpyEngine
    return NumpyEngine(equations, expressions)


def check_backend(backend: str) -> str:
    """``backend`` if it is one of :data:`BACKENDS`, else a clear ValueError."""
    if backend not in BACKENDS:
        raise ValueError(f"backend {backend!r} is not one of: "
                         + ", ".join(repr(b) for b in BACKENDS))
    return backend
