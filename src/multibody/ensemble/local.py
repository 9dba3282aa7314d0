"""Running a block of runs on this machine: C threads, or Python when it must.

:func:`run_threads` splits the runs into chunks and integrates each chunk in
one call of the compiled ``mb_integrate_batch`` from a thread pool: ctypes
releases the GIL for the call, so the chunks run on every core at once.
:func:`run_python` is for what cannot run in C alone (inputs that are Python
callbacks, SciPy's methods, the NumPy engine): one
:func:`~multibody.integrators.run.run` per run, in this thread.

Both feed one progress bar per chunk (never per run) and stop on Ctrl-C,
keeping the runs that finished and marking the others as not run.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from itertools import pairwise

import numpy as np

from ..errors import IntegrationError, outside_multibody
from ..progress import progress_bar

__all__ = ["Outcome", "run_threads", "thread_chunks", "run_python", "default_jobs"]

#: Status of a run a stopped sweep did not get to.
NOT_RUN = -1


class Outcome:
    """What a sweep's runs gave: states, and per run a status code and message.

    ``states`` is ``(runs, times, n)`` (``(runs, n)`` for final states only);
    rows a run did not reach are NaN. ``x0s`` and ``names`` (each run's
    initial state, the states' names) let a failure say which state ran away.
    """

    def __init__(self, runs: int, n_times: int, n_states: int, final_only: bool,
                 x0s=None, names: Sequence[str] = ()):
        shape = (runs, n_states) if final_only else (runs, n_times, n_states)
        self.states = np.full(shape, np.nan)
        self.code = np.full(runs, NOT_RUN, dtype=int)
        self.messages = ["not run (the sweep was stopped)"] * runs
        self.final_only = final_only
        self.interrupted = False
        self.x0s, self.names = x0s, tuple(names)

    def ok(self, i: int) -> None:
        self.code[i] = 0
        self.messages[i] = "ok"

    def failed(self, i: int, message: str, code: int = 1) -> None:
        self.code[i] = code
        self.messages[i] = message


def default_jobs() -> int:
    """Threads to use: the cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


#: Runs the compiled batch steps together (integrators/lanes.c): chunks hold
#: whole groups of them.
LANES = 4


def _chunks(runs: int, jobs: int) -> list[slice]:
    """About ten chunks per thread (that keeps every core busy when some runs are
    slower), each but the last a whole number of LANES runs.

    >>> [(s.start, s.stop) for s in _chunks(30, 1)]
    [(0, 4), (4, 8), (8, 12), (12, 16), (16, 20), (20, 24), (24, 28), (28, 30)]
    """
    count = min(-(-runs // LANES), max(1, jobs * 10))
    edges = (np.linspace(0, runs / LANES, count + 1).round() * LANES).astype(int)
    edges[-1] = runs
    return [slice(a, b) for a, b in pairwise(edges.tolist()) if b > a]


def run_threads(run_chunk, runs: int, outcome: Outcome, options, jobs: int,
                progress) -> None:
    """Run ``run_chunk(slice, control) -> batch result`` over the runs in a thread pool.

    ``control`` is one :class:`~multibody.integrators.c_runtime.RunControl` the C
    loops poll at every step: set on Ctrl-C (or when a chunk raises), the
    runs in progress stop within a step and those not started are skipped;
    every chunk that finished, before or after the interruption, is kept.
    """
    thread_chunks(run_chunk, lambda part, result: store_batch(outcome, part, result, options),
                  runs, outcome, jobs, progress)


def thread_chunks(work, store, runs: int, outcome: Outcome, jobs: int, progress) -> None:
    """``work(slice, control)`` for chunks of the runs on a thread pool, ``store(slice, result)``.

    The pool, the progress bar and Ctrl-C of :func:`run_threads` (and of the
    event sweeps' :func:`multibody.ensemble.hybrid_runs.run_threads`): each
    chunk's result is stored once, in this thread, as it finishes or after an
    interruption.
    """
    from ..integrators.c_runtime import RunControl

    control = RunControl()
    stored: set = set()

    def collect(future, part, bar) -> None:
        if future not in stored:
            stored.add(future)
            store(part, future.result())
            bar.update(part.stop - part.start)

    with progress_bar(runs, "sweep", unit="run", show=progress) as bar, \
            ThreadPoolExecutor(max_workers=jobs, thread_name_prefix="multibody-sweep") as pool:
        futures = {pool.submit(work, part, control): part for part in _chunks(runs, jobs)}
        pending = set(futures)
        try:
            while pending:
                done, pending = wait(pending, timeout=0.1, return_when=FIRST_COMPLETED)
                for future in done:
                    collect(future, futures[future], bar)
        except KeyboardInterrupt:
            control.stop = 1
            outcome.interrupted = True
            for future, part in futures.items():   # what finished, or stops within a step
                if not future.cancel():
                    collect(future, part, bar)
        except BaseException:
            control.stop = 1                        # a chunk failed: do not run the rest
            raise


def store_batch(outcome: Outcome, part: slice, result: dict, options) -> None:
    """Put one chunk's batch result into ``outcome``, NaN past each run's failure.

    A run that was stopped mid-way (Ctrl-C) counts as not run; one that the
    stiffness test stopped under 'auto' is left for :func:`rerun_stiff`.
    """
    from ..integrators.c_run import STIFF
    from ..integrators.failures import failure_message

    states, status, t_stop = result["states"], result["status"], result["t_stop"]
    # Written by C straight into outcome.states (the local threads): only the
    # rows of runs that did not end well are to be set (NaN) here.
    direct = states.base is outcome.states
    ok = np.flatnonzero(status == 0)
    if not direct:
        outcome.states[part.start + ok] = states[ok]
    for j in ok:
        outcome.ok(part.start + int(j))
    for j in np.flatnonzero(status != 0):
        i, code = part.start + int(j), int(status[j])
        if code in (NOT_RUN, _STOPPED, STIFF):
            outcome.code[i] = STIFF if code == STIFF else NOT_RUN
            if direct:
                outcome.states[i] = np.nan
        else:
            if outcome.final_only:
                if direct:
                    outcome.states[i] = np.nan
            else:
                reached = int(result["n_out"][j])
                if direct:
                    outcome.states[i, reached:] = np.nan
                else:
                    outcome.states[i, :reached] = states[j, :reached]
            x0 = None if outcome.x0s is None else outcome.x0s[i]
            message = failure_message(int(code), options.step_limit, float(result["h"][j]),
                                      result["x_end"][j], x0, outcome.names)
            outcome.failed(i, f"integration failed at t = {t_stop[j]:.9g}: {message}", int(code))


#: mb_integrate's status of a run stopped by its control (Ctrl-C).
_STOPPED = 7


def rerun_stiff(integrate_one, outcome: Outcome) -> None:
    """Integrate again, as ``integrate()`` does, the runs the stiffness test stopped.

    Under 'auto', ``integrate()`` goes on with Radau where the test fires;
    a batch has no Jacobian library for that, so those runs (rare: a sweep
    that reaches a stiff region) are made here, one by one.
    """
    from ..integrators.c_run import STIFF

    stiff = np.flatnonzero(outcome.code == STIFF)
    try:
        for i in stiff:
            _one(integrate_one, int(i), outcome)
    except KeyboardInterrupt:
        outcome.interrupted = True
        outcome.code[stiff[outcome.code[stiff] == STIFF]] = NOT_RUN   # the rest, not run


def run_python(integrate_one, runs: int, outcome: Outcome, progress) -> None:
    """Run ``integrate_one(i) -> states`` for each run in this thread."""
    with progress_bar(runs, "sweep", unit="run", show=progress) as bar:
        _run_each(integrate_one, runs, outcome, bar)


def _run_each(integrate_one, runs: int, outcome: Outcome, bar) -> None:
    i = 0
    try:
        for i in range(runs):
            _one(integrate_one, i, outcome)
            bar.update(1)
    except KeyboardInterrupt:
        outcome.interrupted = True
        outcome.code[i] = NOT_RUN                   # the one in progress: not finished


def _one(integrate_one, i: int, outcome: Outcome) -> None:
    try:
        states = integrate_one(i)
    except IntegrationError as error:
        if not outcome.final_only and error.states is not None:
            outcome.states[i, :len(error.states)] = error.states
        outcome.failed(i, str(error))
    else:
        outcome.states[i] = states[-1] if outcome.final_only else states
        outcome.ok(i)


def warn_interrupted(outcome: Outcome) -> None:
    from ..integrators.c_run import STIFF

    done = int(np.sum((outcome.code != NOT_RUN) & (outcome.code != STIFF)))
    warnings.warn(f"the sweep was stopped: {done} of {len(outcome.code)} runs finished; the "
                  "others have the status 'not run'", RuntimeWarning,
                  stacklevel=outside_multibody())
