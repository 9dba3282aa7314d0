"""Runs of a compiled model through its C loops: one run, a block of runs, Ctrl-C, progress.

The loops are compiled into the model's library (:mod:`.c_runtime`); this
module fills their ``mb_run``, calls ``mb_integrate`` (one run; 'auto' goes
on with Radau where the stiffness test fires) or ``mb_integrate_batch`` (a
block of runs, the GIL released), wires Ctrl-C and the progress bar to the
run's :class:`~multibody.integrators.c_runtime.RunControl`, and turns a
status into the run's error. A method the loops do not have is stepped by
SciPy on the library's own ``mb_rhs_k`` (:func:`run_scipy`).
:func:`multibody.integrators.run.run` picks between them.
"""

from __future__ import annotations

import contextlib
import ctypes
import signal
import threading
import time
from collections.abc import Callable
from types import FrameType
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from ..errors import IntegrationError
from .c_runtime import _INPUT_FN, _LONG_MAX, _PROGRESS_FN, RunControl, _ptr, _Run
from .failures import failure_message
from .notices import stiff_hint, warn_stiff
from .options import IntegrationOptions
from .progress import CALL_INTERVAL, Progress
from .scipy_ivp import integrate_scipy
from .stats import IntegrationStats

if TYPE_CHECKING:
    from ..codegen.c_engine import CEngine
    from ..events import EventRun

__all__ = ["BATCH_METHODS", "C_METHODS", "STIFF", "run_batch", "run_loop", "run_scipy"]

_C_METHODS = {"RK45": 0, "DOP853": 1, "Radau": 2}
#: The methods whose whole loop runs in C.
C_METHODS = tuple(_C_METHODS)
#: Those a batch of runs (a sweep) can use: the explicit loops need no Jacobian library.
BATCH_METHODS = ("RK45", "DOP853")
_STIFF = ("LSODA", "BDF", "scipy-Radau")
_OK, _STOPPED, _STIFF_STATUS, _EVENT_STOP, _EVENT_FAILED = 0, 7, 8, 10, 11

#: Status of a run of a batch that was stiff under 'auto': integrate() would go on
#: with Radau from there, so the sweep integrates that run through integrate()'s path.
STIFF = 8

Fill = Callable[[float, np.ndarray], None]

# signal's own functions without the module's conversion of every handler to an
# enum (three calls of it per run were a tenth of the Python around a small run).
_raw_signal: Any = getattr(signal, "_signal", signal)


def _run_settings(method: str, options: IntegrationOptions, stiffness: int,
                  control: RunControl | None, h0: float = 0.0, steps_done: int = 0,
                  analytic: bool = False) -> _Run:
    """An ``mb_run`` with the settings of a run (what to integrate is filled in after)."""
    # Keyed by the options' identity (hashing them was half of this) and kept
    # with them, so that the id is theirs.
    key = (method, id(options), stiffness, h0, steps_done, analytic)
    kept = _SETTINGS.get(key)
    if kept is not None and kept[0] is options:
        template = kept[1]
    else:
        max_step = options.max_step if np.isfinite(options.max_step) else 1e300
        template = bytes(_Run(method=_C_METHODS[method], rtol=float(options.rtol),
                              atol=float(options.atol), max_step=float(max_step),
                              h0=float(h0),
                              max_steps=min(max(options.step_limit - steps_done, 0), _LONG_MAX),
                              stiffness=stiffness, analytic_jacobian=int(analytic)))
        if len(_SETTINGS) > 64:
            _SETTINGS.clear()
        _SETTINGS[key] = (options, template)
    # A copy of the settings' bytes: a fifth of the time of building the struct.
    run = _Run.from_buffer_copy(template)
    if control is not None:
        run.control = ctypes.pointer(control)
    return run


#: The settings of a run (method, id of the options, ...) -> the options and the
#: bytes of its ``mb_run``.
_SETTINGS: dict = {}


def run_batch(lib: ctypes.CDLL, dims: tuple[int, int, int], times: np.ndarray,
              x0s: np.ndarray, ps: np.ndarray, r: np.ndarray, options: IntegrationOptions,
              final_only: bool = False, control: RunControl | None = None,
              out: np.ndarray | None = None) -> dict:
    """A block of runs through ``lib``'s ``mb_integrate_batch`` (integrators/batch.c).

    Every run has the settings :func:`~multibody.integrators.run.run` gives
    it (the same ``mb_run``, the same stiffness test), so a run that ends
    ``ok`` is exactly the run ``integrate()`` makes. A run that the stiffness
    test stopped under ``'auto'`` has the status :data:`STIFF`: the caller
    integrates it again through :func:`~multibody.integrators.run.run`
    (which goes on with Radau).

    Parameters
    ----------
    lib : ctypes.CDLL
        A loaded model library.
    dims : tuple
        ``(n_states, n_constants, n_inputs)`` it was generated for.
    times : numpy.ndarray
        Output times, shared by every run.
    x0s, ps : numpy.ndarray
        Shapes ``(runs, n_states)`` and ``(runs, n_constants)``.
    r : numpy.ndarray
        The constant inputs, shared.
    options : IntegrationOptions
        Its method must be one of :data:`BATCH_METHODS`.
    final_only : bool
        Keep only each run's final state.
    control : RunControl, optional
        Its ``stop`` set (from another thread) ends the run in progress within
        a step and skips the ones not started (status -1).
    out : numpy.ndarray, optional
        Where the states go (C-contiguous doubles of the shape of
        ``states``; e.g. the sweep's own result array), instead of a new
        array. Rows a run did not reach are left as they are.

    Returns
    -------
    dict
        ``states`` (``(runs, len(times), n)`` or ``(runs, n)``), ``status``
        (0 ok, -1 not run, :data:`STIFF`, else a code of
        :func:`~multibody.integrators.failures.failure_message`), ``t_stop``
        (``(runs,)``: the time reached), ``h`` (the last step size), ``n_out``
        (outputs written), ``x_end`` (``(runs, n)``: the state at ``t_stop``,
        NaN for a run not made) and ``stats`` (``(runs, 4)``: steps,
        rejected, evaluations, stiff).
    """
    if options.method not in BATCH_METHODS:
        raise ValueError(f"a batch runs the methods {BATCH_METHODS}, not {options.method!r}")
    n_x, n_p, n_r = dims
    times = np.ascontiguousarray(times, dtype=float)
    x0s = np.ascontiguousarray(x0s, dtype=float).reshape(-1, n_x)
    ps = np.ascontiguousarray(ps, dtype=float).reshape(len(x0s), n_p)
    r = np.ascontiguousarray(r, dtype=float)
    if r.shape != (n_r,) or times.ndim != 1 or len(times) == 0:
        raise ValueError(f"r must have shape ({n_r},) and times be 1-D and non-empty")
    runs = len(x0s)
    shape = (runs, n_x) if final_only else (runs, len(times), n_x)
    if out is None:
        out = np.empty(shape)
    elif (out.shape != shape or out.dtype != np.float64 or not out.flags.c_contiguous
          or not out.flags.writeable):
        raise ValueError(f"out must be a writeable C-contiguous float64 array of shape {shape}")
    status = np.zeros(runs, dtype=np.intc)
    t_stop, h, n_out = np.zeros(runs), np.zeros(runs), np.zeros(runs, dtype=np.intc)
    x_end = np.full((runs, n_x), np.nan)
    counts = np.zeros((runs, 4), dtype=np.dtype(f"i{ctypes.sizeof(ctypes.c_long)}"))
    control = control if control is not None else RunControl()
    run = _run_settings(options.method, options, 1 if options.auto else 2, control)
    run.n_times, run.times, run.r = len(times), _ptr(times), _ptr(r)
    # All bound to names here: C reads them while the GIL is released.
    code = lib.mb_integrate_batch(ctypes.byref(run), runs, _ptr(x0s), _ptr(ps),
                                  int(final_only), _ptr(out), _ptr(status), _ptr(t_stop),
                                  _ptr(h), _ptr(counts), _ptr(n_out), _ptr(x_end))
    if code != 0:
        raise MemoryError("mb_integrate_batch: out of memory")
    return {"states": out, "status": status, "t_stop": t_stop, "h": h, "n_out": n_out,
            "x_end": x_end, "stats": counts}


def run_loop(engine: CEngine, times: np.ndarray, x0: np.ndarray, p: np.ndarray,
             r: np.ndarray, fill: Fill | None, options: IntegrationOptions,
             control: RunControl | None = None, events: EventRun | None = None,
             report: list | None = None) -> np.ndarray:
    """The compiled loops; 'auto' goes on with Radau where the stiffness test fires."""
    n_x = engine.dims[0]
    raised: list[BaseException] = []
    callback = _INPUT_FN()  # NULL: no Python in the loop
    if fill is not None:
        state_type = ctypes.c_double * n_x
        filling = fill

        def c_inputs(t: float, x_address: int, _r_address: int) -> int:
            # r is the array handed to C, so writing it is enough. Every
            # exception is caught here (ctypes would print and drop it)
            # and re-raised once C has returned.
            try:
                x = np.frombuffer(state_type.from_address(x_address),  # type: ignore[call-overload]
                                  dtype=float).copy()
                filling(t, x)
                return 0
            except BaseException as error:
                raised.append(error)
                return 1
        callback = _INPUT_FN(c_inputs)
    out = np.empty((len(times), n_x))
    written = 0          # outputs written, for the partial trajectory of a failure
    method = options.method
    # Explicit methods always run Hairer's stiffness test: 'auto' stops there
    # and goes on with Radau, an explicit choice gets one warning.
    stiffness = (1 if options.auto else 2) if method != "Radau" else 0
    # Zero crossings located in the loop; the events' own callbacks report
    # failures through the same list as the inputs'.
    event_struct = events.c_struct(p, r, raised) if events is not None and events.n \
        else None
    with _Interruptible(control, Progress(times[0], times[-1], options.progress,
                                          method)) as guard:
        run, status = _call_loop(engine, method, times, x0, p, r, callback, options,
                                 stiffness, out, guard.control, events=event_struct)
        written = run.n_out
        stats = _stats(run, method)
        if status == _STIFF_STATUS:
            # Stiff from t_end on: Radau from the state there, on the outputs left.
            done, t_switch = run.n_out, run.t_end
            rest = np.concatenate(([t_switch], times[done:]))
            x_switch = np.frombuffer((ctypes.c_double * n_x).from_address(run.x_end),
                                     dtype=float).copy()  # type: ignore[call-overload]
            rest_out = np.empty((len(rest), n_x))
            explicit = stats
            run, status = _call_loop(engine, "Radau", rest, x_switch, p, r, callback, options,
                                     0, rest_out, guard.control, h0=run.h,
                                     steps_done=run.steps, events=event_struct)
            out[done:] = rest_out[1:]
            written = done + max(run.n_out - 1, 0)
            stats = _stats(run, "Radau")
            for key in ("steps", "rejected", "evaluations"):
                stats[key] += explicit[key]
            stats["largest_step"] = max(stats["largest_step"], explicit["largest_step"])
            stats["method"] = f"{method}, then Radau"
            stats["stiff_at"] = explicit["stiff_at"]
            stats["stiff_h_rho"] = explicit["stiff_h_rho"]
            stats["switched_at"] = float(t_switch)
            stats["wall"] += explicit["wall"]
        engine.last_stats = stats
        if report is not None:
            report.append(_public_stats(stats))
    if guard.interrupted:  # even if the run ended before it saw the flag
        guard.deliver()  # KeyboardInterrupt (or the user's own SIGINT handler)
    if status in (_OK, _EVENT_STOP):
        if stiffness == 2 and stats.get("stiff_at") is not None:
            warn_stiff(method, stats["stiff_at"], stats["stiff_h_rho"], stats["steps"],
                       stats["evaluations"])
        # A terminal event: the outputs up to it.
        return out if status == _OK else out[:written].copy()
    # Nothing computed is lost: the outputs written go with the error.
    partial = (times[:written].copy(), out[:written].copy())
    if status in (4, _EVENT_FAILED) and raised:   # an input's or an event's own error
        if isinstance(raised[0], IntegrationError):
            raise raised[0].with_partial(*partial)
        raise raised[0]
    x_end = run._keep[2]                # the state at run.t_end
    message = failure_message(status, options.step_limit, run.h, x_end, x0,
                              engine.state_names())
    if status == 2 and stats.get("stiff_at") is not None:
        message += stiff_hint(method, stats["stiff_at"], stats["stiff_h_rho"])
    raise IntegrationError(message, float(run.t_end), *partial)


def _call_loop(engine: CEngine, method: str, times: np.ndarray, x0: np.ndarray,
               p: np.ndarray, r: np.ndarray, callback: Any, options: IntegrationOptions,
               stiffness: int, out: np.ndarray, control: RunControl | None, h0: float = 0.0,
               steps_done: int = 0, events: int | None = None) -> tuple[_Run, int]:
    """One call of ``mb_integrate``; returns the filled ``_Run`` and the status."""
    analytic = method == "Radau" and not callback  # callbacks: differences (they see them)
    lib = engine.jacobian_library() if analytic else engine.library
    if method == "Radau" and not lib.mb_radau_available():
        engine.wait_optimized()   # the quick library (tcc) has no Radau: the optimized one has
        lib = engine.library
    x_end = np.empty(engine.dims[0])
    run = _run_settings(method, options, stiffness, control, h0, steps_done,
                        analytic=analytic)
    run.n_times, run.times, run.x0, run.p, run.r = len(times), _ptr(times), _ptr(x0), \
        _ptr(p), _ptr(r)
    run.inputs, run.out, run.x_end = callback, _ptr(out), _ptr(x_end)
    run.events = events                # the address of an mb_events, or None
    run._keep = (times, x0, x_end)  # alive while C may read them
    start = time.perf_counter()
    status = lib.mb_integrate(ctypes.byref(run))
    run._wall = time.perf_counter() - start      # the loop alone: no compile, no load
    return run, status


def _stats(run: _Run, method: str) -> dict:
    # "steps" here are attempted steps (what max_steps counts), as in mb_run.
    return {"method": method, "steps": int(run.steps), "rejected": int(run.rejected),
            "evaluations": int(run.nfev), "jacobians": int(run.njev),
            "factorizations": int(run.nlu), "largest_step": float(run.h_max),
            "stiff_at": float(run.stiff_t) if run.stiff else None,
            "stiff_h_rho": float(run.stiff_hrho) if run.stiff else None,
            "wall": getattr(run, "_wall", 0.0), "switched_at": None}


def run_scipy(engine: CEngine, times: np.ndarray, x0: np.ndarray, p: np.ndarray,
              r: np.ndarray, fill: Fill | None, options: IntegrationOptions,
              events: EventRun | None = None, report: list | None = None) -> np.ndarray:
    """SciPy's solvers stepping the library's ``mb_rhs_k`` (and ``mb_jac_k`` when stiff)."""
    engine.last_stats = {"method": f"{options.method} (SciPy)"}
    lib = engine.library
    n_x, n_q = engine.dims[0], len(engine.equations.coordinates)
    _k_alive, k_ptr = engine.constants_of(p)  # _k_alive: kept referenced during the run
    p_ptr, r_ptr = _ptr(p), _ptr(r)

    # Fixed buffers: an address lookup costs more than copying x.
    x_buffer, out, jac_out = np.empty(n_x), np.empty(n_x), np.empty((n_x, n_x))
    x_ptr, out_ptr, jac_ptr = _ptr(x_buffer), _ptr(out), _ptr(jac_out)

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        x_buffer[:] = x
        if fill is not None:
            fill(t, x_buffer.copy())
        if lib.mb_rhs_k(t, x_ptr, p_ptr, k_ptr, r_ptr, out_ptr) != 0:
            out[n_q:] = np.nan
        return out.copy()

    jacobian = None
    # The compiled Jacobian holds the inputs fixed; a callback may depend on
    # the state (feedback), and then that Jacobian is wrong (Newton stalls,
    # steps collapse: 100 times the work for F = -c u). With callbacks, SciPy
    # takes finite differences of rhs, which see the callbacks.
    if options.method in _STIFF and fill is None:
        jac_lib = engine.jacobian_library()
        _jac_k_alive, jac_k_ptr = engine.constants_of(p, jac_lib)

        def jacobian(t: float, x: np.ndarray) -> np.ndarray:
            x_buffer[:] = x
            if jac_lib.mb_jac_k(t, x_ptr, p_ptr, jac_k_ptr, r_ptr, jac_ptr) != 0:
                jac_out[:] = np.nan
            return jac_out.copy()
    if events is not None:
        events.bind(p, r, fill)
    return integrate_scipy(rhs, times, x0, options, jacobian=jacobian,
                           events=events if events is not None and events.n else None,
                           names=engine.state_names(), stats=report)


def _public_stats(stats: dict) -> IntegrationStats:
    """``sys.results.stats`` from the counters of the compiled loop(s) (attempted steps)."""
    switched = stats.get("switched_at")
    methods = (stats["method"].split(",")[0], "Radau") if switched is not None \
        else (stats["method"],)
    return IntegrationStats._of(
        methods=methods, engine="C", steps=stats["steps"] - stats["rejected"],
        rejected=stats["rejected"], evaluations=stats["evaluations"],
        jacobians=stats["jacobians"], factorizations=stats["factorizations"],
        wall_time=stats["wall"], switched_at=switched, stiff_at=stats["stiff_at"],
        largest_step=stats["largest_step"])


class _Interruptible:
    """A run's :class:`RunControl`, with Ctrl-C and progress wired to it.

    The loop calls back every ``CALL_INTERVAL`` seconds (for the progress
    bar); on the main thread a SIGINT handler is installed for the run that
    sets the stop flag, so Ctrl-C (which Python only acts on when the main
    thread runs Python code, as in that callback) stops the loop within a
    step of the next call back. Afterwards the previous handler is back, and
    KeyboardInterrupt is raised (or the previous handler called, if it was
    another Python function).
    """

    def __init__(self, control: RunControl | None, progress: Progress):
        self.control = control if control is not None else RunControl()
        self.progress = progress
        self.interrupted = False
        self._previous: Callable[[int, FrameType | None], Any] | None = None

    def _on_progress(self, t: float, steps: int) -> int:
        with contextlib.suppress(BaseException):  # a failing bar must not kill the run
            self.progress.update(t)
        return 0

    def _on_sigint(self, signum: int, frame: FrameType | None) -> None:
        self.interrupted = True
        self.control.stop = 1

    def __enter__(self) -> _Interruptible:
        # One C thunk for every run (making one per run, from a bound method,
        # was a tenth of the Python around a small run): it calls the run in
        # progress on its thread, the innermost (an input may integrate too).
        stack = _RUNNING.__dict__.setdefault("stack", [])
        stack.append(self)
        self.control.progress = _PROGRESS_THUNK
        self.control.interval = CALL_INTERVAL
        if threading.current_thread() is threading.main_thread():
            previous = _raw_signal.getsignal(signal.SIGINT)
            if callable(previous):  # not SIG_IGN / SIG_DFL / None: leave those alone
                self._previous = previous
                _raw_signal.signal(signal.SIGINT, self._on_sigint)
        return self

    def __exit__(self, kind: object, value: object, traceback: object) -> Literal[False]:
        stack = _RUNNING.stack
        if stack and stack[-1] is self:
            stack.pop()
        self.progress.close()
        if self._previous is not None:
            _raw_signal.signal(signal.SIGINT, self._previous)
        return False

    def deliver(self) -> None:
        """After the run: hand the Ctrl-C to the handler it was meant for."""
        handler = self._previous or signal.default_int_handler
        handler(signal.SIGINT, None)  # Python's default raises KeyboardInterrupt


#: Per thread, the runs in progress (:class:`_Interruptible`), innermost last.
_RUNNING = threading.local()


def _progress_callback(t: float, steps: int) -> int:
    stack = getattr(_RUNNING, "stack", None)
    if stack:
        return stack[-1]._on_progress(t, steps)
    return 0


_PROGRESS_THUNK = _PROGRESS_FN(_progress_callback)
