"""The interface every numerical engine implements, and how one is chosen."""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from collections.abc import Callable

import numpy as np
import sympy as sm

from ..equations import EquationsOfMotion
from ..inputs import InputPlan
from ..errors import IntegrationError
from ..integrators import IntegrationOptions, integrate_scipy

__all__ = ["BACKENDS", "Engine", "build_engine", "check_backend", "input_filler"]


def input_filler(inputs: InputPlan, r: np.ndarray, check_finite: bool = True):
    """Python function ``fill(t, x)`` that writes the callbacks' values into ``r``.

    Used by every engine during a run. The inputs were checked at the start
    (``resolve_inputs``), so a callback going bad *mid-run* is a failure of
    this integration: :class:`IntegrationError` at that time, naming the
    input, on every engine.

    Parameters
    ----------
    inputs : InputPlan
        Its ``callbacks`` are called.
    r : numpy.ndarray
        The input vector the engine evaluates with; written in place.
    check_finite : bool, default True
        Also raise for non-finite values. The C engine passes False: the
        check would cost more than the rest of ``fill``, and its integrator
        reports the non-finite derivative that follows (with a note saying
        which input it came from).

    Returns
    -------
    callable
        ``fill(t, x) -> None``.

    Raises
    ------
    IntegrationError
        From ``fill``: a callback raised, returned the wrong shape (or, with
        ``check_finite``, a non-finite value); the callback's own exception is
        its ``__cause__``.
    """
    # Per callback: the function, where its values go (a slice when the slots
    # are consecutive: cheaper than fancy indexing), its size, its names.
    plan = []
    for callback in inputs.callbacks:
        slots = callback.slots
        consecutive = list(slots) == list(range(slots[0], slots[0] + len(slots)))
        where = slice(slots[0], slots[0] + len(slots)) if consecutive else list(slots)
        plan.append((callback.function, where, len(slots), ", ".join(callback.names)))

    def fill(t: float, x: np.ndarray) -> None:
        for function, where, size, names in plan:
            try:
                value = np.asarray(function(x, t), dtype=float)
            except Exception as error:
                # The user's exception stays attached (``from error``); this
                # one says when, and which input.
                raise IntegrationError(
                    f"the specified input function for {names} raised {error!r}",
                    float(t)) from error
            if value.size != size or value.ndim > 1:
                expected = "a scalar" if size == 1 else f"{size} values"
                raise IntegrationError(
                    f"the specified input function for {names} returned shape "
                    f"{value.shape}; expected {expected}", float(t))
            if check_finite and not np.all(np.isfinite(value)):
                raise IntegrationError(
                    f"the specified input function for {names} returned "
                    f"{value.reshape(-1).tolist()}: not finite", float(t))
            r[where] = value.reshape(-1) if isinstance(where, list) else value
    return fill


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

    def _state_names(self) -> tuple[str, ...]:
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

    def direct(self) -> "Direct":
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

    def integrate(self, times: np.ndarray, x0: np.ndarray, p: np.ndarray,
                  inputs: InputPlan, options: IntegrationOptions, events=None,
                  stats: list | None = None) -> np.ndarray:
        """States at ``times``, shape ``(len(times), len(x0))``.

        The default steps :meth:`rhs` with SciPy; compiled engines override it
        with a loop that runs in compiled code. Here 'auto' at tight
        tolerances takes SciPy's RK45, not its DOP853: that one's dense output
        is not checked (issue 12: 1e-6 off between steps on a driven
        oscillator at 1e-9, where RK45 is 3.5e-9 off). ``events`` (a
        :class:`multibody.events.EventRun`) are located along the way and
        recorded in it; a terminal one ends the run (fewer rows). The run's
        :class:`~multibody.integrators.stats.IntegrationStats` is appended to
        ``stats`` (a list), also when it fails.
        """
        if options.auto and options.method == "DOP853":
            options = dataclasses.replace(options, method="RK45")
        fill = None
        if inputs.callbacks:
            r = np.array(inputs.constant, dtype=float)
            fill = input_filler(inputs, r)

            def rhs(t, x):
                fill(t, x.copy())  # a callback must not be able to edit the solver's state
                return self.rhs(t, x, p, r)
        else:
            r = inputs.constant

            def rhs(t, x):
                return self.rhs(t, x, p, r)
        if events is not None:
            events.bind(p, r, fill)
        return integrate_scipy(rhs, times, x0, options,
                               events=events if events is not None and events.n else None,
                               names=self._state_names(), stats=stats)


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
        from .compile import compiler_search, find_compiler

        compiler = find_compiler()
        if compiler is not None or backend == "c":
            return CEngine(equations, expressions, compiler)
        import warnings

        warnings.warn(
            f"multibody: no working C compiler ({compiler_search()}), so the slower NumPy "
            "engine is used", RuntimeWarning, stacklevel=3)
    from .numpy_engine import NumpyEngine
    return NumpyEngine(equations, expressions)


def check_backend(backend: str) -> str:
    """``backend`` if it is one of :data:`BACKENDS`, else a clear ValueError."""
    if backend not in BACKENDS:
        raise ValueError(f"backend {backend!r} is not one of: "
                         + ", ".join(repr(b) for b in BACKENDS))
    return backend
