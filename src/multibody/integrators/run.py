"""Running a compiled model: :func:`run` (one run) and :func:`run_block` (a block of runs).

:mod:`multibody.codegen` makes an engine (the model compiled, or lambdified);
this module runs it. :func:`run` takes the compiled loops
(:mod:`.c_run`) for a C engine and a method they have, else SciPy's
solvers (on the C library's own right-hand side, or on the engine's
``rhs``); the specified inputs' callbacks are called on the way
(:func:`input_filler`). :func:`run_block` integrates many runs of a C
engine in one call (a sweep's chunk).

Examples
--------
>>> import numpy as np
>>> from multibody.codegen.numpy_engine import NumpyEngine
>>> from multibody.inputs import InputPlan
>>> from multibody.integrators import IntegrationOptions
>>> from multibody.models import mass_spring_damper
>>> engine = NumpyEngine(mass_spring_damper().equations, {})     # constants c, k, m
>>> x = run(engine, np.linspace(0.0, np.pi, 3), np.array([1.0, 0.0]),
...         np.array([0.0, 1.0, 1.0]), InputPlan(("F",), np.zeros(1)), IntegrationOptions())
>>> np.round(x[:, 0], 6) + 0.0               # x = cos t
array([ 1.,  0., -1.])
"""

from __future__ import annotations

import dataclasses
import sys
from typing import TYPE_CHECKING

import numpy as np

from ..errors import IntegrationError
from ..inputs import InputPlan
from .c_run import C_METHODS, Fill, run_batch, run_loop, run_scipy
from .c_runtime import RunControl
from .options import IntegrationOptions
from .scipy_ivp import integrate_scipy

if TYPE_CHECKING:
    from ..codegen.c_engine import CEngine
    from ..codegen.engine import Engine
    from ..events import EventRun

__all__ = ["input_filler", "run", "run_block"]

_C_ENGINE = __name__.rsplit(".", 2)[0] + ".codegen.c_engine"


def input_filler(inputs: InputPlan, r: np.ndarray, check_finite: bool = True) -> Fill:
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


def _input_note(inputs: InputPlan, r: np.ndarray) -> str:
    """After a failure: which callback's last values were not finite, if any."""
    for callback in inputs.callbacks:
        values = r[list(callback.slots)]
        if not np.all(np.isfinite(values)):
            return (f"; the specified input function for {', '.join(callback.names)} "
                    f"returned {values.tolist()}")
    return ""


def run(engine: Engine, times: np.ndarray, x0: np.ndarray, p: np.ndarray,
        inputs: InputPlan, options: IntegrationOptions, events: EventRun | None = None,
        stats: list | None = None, control: RunControl | None = None) -> np.ndarray:
    """States at ``times``, shape ``(len(times), len(x0))``: one run of ``engine``.

    A :class:`~multibody.codegen.c_engine.CEngine` runs the methods of
    :data:`~multibody.integrators.c_run.C_METHODS` in its compiled loops
    (``control``, a :class:`RunControl`, lets another thread stop the run or
    watch it) and the others with SciPy on its library; any other engine
    steps its ``rhs`` with SciPy. There 'auto' at tight tolerances takes
    SciPy's RK45, not its DOP853: that one's dense output is not checked
    (issue 12: 1e-6 off between steps on a driven oscillator at 1e-9, where
    RK45 is 3.5e-9 off). ``events`` (a :class:`multibody.events.EventRun`)
    are located along the way and recorded in it; a terminal one ends the run
    (fewer rows). The run's
    :class:`~multibody.integrators.stats.IntegrationStats` is appended to
    ``stats`` (a list), also when it fails.

    Raises
    ------
    IntegrationError
        If the run fails (with the outputs reached).
    ValueError
        If ``x0``, ``p`` or the inputs do not have the engine's sizes, or
        ``times`` is empty.
    """
    # Not imported: a NumPy-only run never loads the C side (and a C engine's
    # module is loaded; the import statement was a tenth of this function).
    c_engine = sys.modules.get(_C_ENGINE)
    if c_engine is None or not isinstance(engine, c_engine.CEngine):
        if options.auto and options.method == "DOP853":
            options = dataclasses.replace(options, method="RK45")
        fill = None
        if inputs.callbacks:
            r = np.array(inputs.constant, dtype=float)
            fill = input_filler(inputs, r)

            def rhs(t: float, x: np.ndarray) -> np.ndarray:
                fill(t, x.copy())  # a callback must not be able to edit the solver's state
                return engine.rhs(t, x, p, r)
        else:
            r = inputs.constant

            def rhs(t: float, x: np.ndarray) -> np.ndarray:
                return engine.rhs(t, x, p, r)
        if events is not None:
            events.bind(p, r, fill)
        return integrate_scipy(rhs, times, x0, options,
                               events=events if events is not None and events.n else None,
                               names=engine.state_names(), stats=stats)
    times = np.ascontiguousarray(times, dtype=float)
    x0 = np.ascontiguousarray(x0, dtype=float)
    p = np.ascontiguousarray(p, dtype=float)
    r = np.array(inputs.constant, dtype=float)  # our copy: callbacks write into it
    n_x, n_p, n_r = engine.dims
    if x0.shape != (n_x,) or p.shape != (n_p,) or r.shape != (n_r,):
        engine.check_sizes(x0, p, r)    # the error, naming the vector
    if times.ndim != 1 or len(times) == 0:
        raise ValueError(f"times must be a non-empty 1-d array, not shape {times.shape}")
    # No finite check in fill: the C loop reports the non-finite
    # derivative, and _input_note names the input.
    c_fill = input_filler(inputs, r, check_finite=False) if inputs.callbacks else None
    try:
        if options.method in C_METHODS:
            return run_loop(engine, times, x0, p, r, c_fill, options, control, events, stats)
        return run_scipy(engine, times, x0, p, r, c_fill, options, events, stats)
    except IntegrationError as error:
        note = _input_note(inputs, r) if inputs.callbacks else ""
        if not note:
            raise
        raise IntegrationError(error.message + note, error.time, error.times,
                               error.states) from None


def run_block(engine: CEngine, times: np.ndarray, x0s: np.ndarray, ps: np.ndarray,
              r: np.ndarray, options: IntegrationOptions, final_only: bool = False,
              control: RunControl | None = None, out: np.ndarray | None = None) -> dict:
    """Integrate a block of runs of ``engine`` in C, with the GIL released.

    See :func:`~multibody.integrators.c_run.run_batch` (what it returns, and
    ``out``: where the states go): the runs share ``times`` and the constant
    inputs ``r``; ``x0s`` and ``ps`` have a row per run. They go through the
    engine's batch library (:meth:`~multibody.codegen.c_engine.CEngine.batch_library`:
    DOP853 runs four at a time where the model has its vector form), built
    by the first block.
    """
    return run_batch(engine.batch_library(), engine.dims, times, x0s, ps, r, options, final_only,
                     control, out)
