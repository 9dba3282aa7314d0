"""The compiled loops' C (compiled into every model library) and their structs in ctypes.

The integrators' loops are C: ``loop.c`` (what they share: the run
description ``mb_run``, the stop flag and progress ``mb_control``),
``dopri.c`` (RK45, DOP853), ``radau.c`` (Radau IIA), ``driver.c``
(``mb_integrate``) and ``batch.c`` (``mb_integrate_batch``), with the
coefficient tables :mod:`.tableaux` prints. Code generation compiles them
with each model (one translation unit: the model inlines into the loops)
but never imports this package: this module hands them in, once, when it is
imported (:func:`multibody.codegen.runtime.use_runtime`).

Examples
--------
>>> "mb_integrate" in runtime_source() and "dp8_a" in runtime_source()
True
"""

from __future__ import annotations

import ctypes
import re
from functools import lru_cache
from importlib import resources

import numpy as np

from ..codegen.runtime import CRuntime, use_runtime
from .tableaux import dop853_sums, dop853_tables, radau5_tables

__all__ = ["INTEGRATOR_FILES", "RUNTIME", "RunControl", "runtime_source"]

# The C signatures (pointers passed as addresses: the fastest way through ctypes):
#   int mb_integrate(mb_run *run);                      /* see integrators/loop.c */
#   int mb_radau_available(void);           /* 0 in the quick library (tcc: no complex) */
#   int mb_integrate_batch(const mb_run *run, int n_runs, const double *x0s,
#                          const double *ps, int final_only, double *out,
#                          int *status, double *t_end, double *h, long *counts,
#                          int *n_out, double *x_ends);
#                                                       /* see integrators/batch.c */
#   int mb_batch_lanes(void);        /* runs a DOP853 batch steps together: 4, or 1 */
_P = ctypes.c_void_p
_INPUT_FN = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_double, ctypes.c_void_p, ctypes.c_void_p)
_PROGRESS_FN = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_double, ctypes.c_long)
_LONG_MAX = 2 ** (8 * ctypes.sizeof(ctypes.c_long) - 1) - 1


class RunControl(ctypes.Structure):
    """``mb_control`` of ``integrators/loop.c``: a run's stop flag and progress.

    Setting ``stop = 1`` from any thread ends a run within a step (it then
    raises :class:`~multibody.errors.IntegrationError`, or KeyboardInterrupt
    if the stop came from Ctrl-C); ``t`` and ``steps`` show how far it is.
    Runs started from worker threads (with the GIL released) can share one
    or have one each.

    Examples
    --------
    >>> control = RunControl()
    >>> control.stop = 1            # from another thread: the run ends within a step
    >>> control.stop, control.steps
    (1, 0)
    """

    _fields_ = [("stop", ctypes.c_int), ("reserved", ctypes.c_int),
                ("interval", ctypes.c_double), ("progress", _PROGRESS_FN),
                ("t", ctypes.c_double), ("steps", ctypes.c_long)]


class _Run(ctypes.Structure):
    """``mb_run`` of ``integrators/loop.c``, field for field."""

    _fields_ = [("method", ctypes.c_int), ("n_times", ctypes.c_int),
                ("times", _P), ("x0", _P), ("p", _P), ("r", _P), ("inputs", _INPUT_FN),
                ("rtol", ctypes.c_double), ("atol", ctypes.c_double),
                ("max_step", ctypes.c_double), ("h0", ctypes.c_double),
                ("max_steps", ctypes.c_long), ("stiffness", ctypes.c_int),
                ("analytic_jacobian", ctypes.c_int), ("control", ctypes.POINTER(RunControl)),
                ("out", _P), ("x_end", _P),
                ("t_end", ctypes.c_double), ("h", ctypes.c_double), ("h_max", ctypes.c_double),
                ("stiff_t", ctypes.c_double), ("stiff_hrho", ctypes.c_double),
                ("steps", ctypes.c_long), ("rejected", ctypes.c_long), ("nfev", ctypes.c_long),
                ("njev", ctypes.c_long), ("nlu", ctypes.c_long), ("stiff", ctypes.c_int),
                ("n_out", ctypes.c_int), ("events", _P)]


def _ptr(array: np.ndarray) -> int:
    """Address of a C-contiguous array's data (the caller keeps the array alive)."""
    global _last_read_only
    last = _last_read_only
    if last[0] is array:        # a System's times, at every run (kept: they cannot move)
        return last[1]
    try:
        # A quarter of the time of __array_interface__ (which builds a dict):
        # six of these per run were a tenth of the Python around a small run.
        return _addressof(_from_buffer(array))  # type: ignore[arg-type]  # (a buffer)
    except (TypeError, ValueError, BufferError):   # read-only, shorter than 8 bytes
        address = int(array.__array_interface__["data"][0])
        if isinstance(array, np.ndarray) and not array.flags.writeable:
            _last_read_only = (array, address)
        return address


_from_buffer, _addressof = ctypes.c_double.from_buffer, ctypes.addressof
#: The last read-only array whose address was asked for, and that address.
_last_read_only: tuple = (None, 0)


#: The compiled integrators, in the order they are concatenated (see loop.c);
#: ``lanes.c`` goes into ``batch.c`` (see :func:`_lanes`).
INTEGRATOR_FILES = ("loop.c", "dopri.c", "radau.c", "driver.c", "batch.c")
_LANES_MARK = "/* @lanes.c@ */"


def _lanes(text: str) -> str:
    """``lanes.c`` as name_avx2 under target("avx2") on x86-64, else as name_generic.

    Only where the model's ``mb_eval`` has its vector form (``MB_EVAL_V``,
    :mod:`multibody.codegen.lanes`, which chooses the variant).
    """
    text = _vector_sums() + text
    return "\n".join([
        "#if defined(MB_EVAL_V) && (MB_SYMMETRIC || MB_IDENTITY)", "#define MB_LANES 1",
        "#ifdef MB_LANES_GENERIC", "#define MB_LANE(name) name##_generic", text,
        "#undef MB_LANE", "#endif", "#ifdef MB_LANES_AVX2", "#pragma GCC push_options",
        '#pragma GCC target("avx2")',
        "#define MB_LANE(name) name##_avx2", text, "#undef MB_LANE", "#pragma GCC pop_options",
        "#endif", "#endif"])


def _vector_sums() -> str:
    """DOP853's stage sums (:mod:`.tableaux`) over vectors of runs: ``MB_LANE(dp8_row_v)``, ...

    The very expressions of the scalar sums, so lane by lane the same
    operations in the same order.
    """
    text = re.sub(r"static inline void (dp8_\w+)\(", r"static inline void MB_LANE(\1_v)(",
                  dop853_sums())
    assert "= 0.0;" not in text        # every row has terms (a vector is not set from 0.0)
    return text.replace("const double *k, double *acc", "const mb_vd *k, mb_vd *acc")


@lru_cache(maxsize=1)
def runtime_source() -> str:
    """The integrators with their coefficient tables, as one text."""
    folder = resources.files("multibody") / "integrators"
    integrators = [dop853_tables(), radau5_tables()]
    integrators += [(folder / name).read_text() for name in INTEGRATOR_FILES]
    lanes = _lanes((folder / "lanes.c").read_text())
    return "\n".join(integrators).replace(_LANES_MARK, lanes)


def bind(lib: ctypes.CDLL) -> None:
    """Declare the signatures of the loops' functions on a loaded model library."""
    if hasattr(lib, "mb_integrate"):
        lib.mb_integrate.argtypes = [ctypes.POINTER(_Run)]
        lib.mb_integrate.restype = ctypes.c_int
        lib.mb_radau_available.argtypes, lib.mb_radau_available.restype = [], ctypes.c_int
    if hasattr(lib, "mb_integrate_batch"):
        lib.mb_integrate_batch.argtypes = [ctypes.POINTER(_Run), ctypes.c_int, _P, _P,
                                           ctypes.c_int, _P, _P, _P, _P, _P, _P, _P]
        lib.mb_integrate_batch.restype = ctypes.c_int
    if hasattr(lib, "mb_batch_lanes"):
        lib.mb_batch_lanes.argtypes, lib.mb_batch_lanes.restype = [], ctypes.c_int


#: What every model library is compiled with: these loops.
RUNTIME = CRuntime("multibody.integrators", runtime_source, bind)
use_runtime(RUNTIME)
