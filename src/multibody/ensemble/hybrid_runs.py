"""Sweeps whose runs jump: events and impacts, each run through the hybrid segment loop.

A sweep with ``events=`` or with :class:`~multibody.contact.Impact` contacts
runs every run as :meth:`multibody.System.integrate` runs one with them:
:class:`~multibody.integrators.hybrid.HybridModel` (the contacts' modes, an
engine per mode, the compiled event functions and jump maps, built once and
shared by all the runs), segment by segment, each run with its own constants
and initial state. On this machine the runs go in chunks to a thread pool
(:func:`run_threads`): the compiled segments release the GIL, so the threads
share the cores; on a Dask cluster the System itself goes to the workers,
which build the model once per sweep (:func:`run_dask`).

Every event of every run goes into the Dataset as one table along the
dimension ``event`` (:func:`event_variables`; :func:`events_table` gives it
as a pandas DataFrame, the columns of ``sys.results.events`` and ``run``).
"""

from __future__ import annotations

import threading
import uuid
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..equations import symbol_name
from ..errors import InputError, IntegrationError
from ..integrators.hybrid import HybridEvents, HybridModel, check_contact_numbers
from ..progress import progress_bar
from .local import NOT_RUN, Outcome, thread_chunks

__all__ = ["EVENT_NAMES", "HybridSweep", "event_variables", "events_table", "run_dask",
           "run_threads", "run_here"]

#: The Dataset's names for the events' table (and the per-run stop), taken when events are.
EVENT_NAMES = ("event", "state", "event_run", "event_name", "event_time", "event_contact",
               "event_impulse", "event_states", "stop_event", "stop_time")


class HybridSweep:
    """The runs of an event or impact sweep: the shared model and what each run found.

    ``found[i]`` is run ``i``'s :class:`~multibody.integrators.hybrid.HybridEvents`
    (None for a run not made).
    """

    def __init__(self, model: HybridModel, times: np.ndarray, x0s: np.ndarray,
                 ps: np.ndarray) -> None:
        self.model, self.times, self.x0s, self.ps = model, times, x0s, ps
        self.found: list[HybridEvents | None] = [None] * len(x0s)

    def one(self, i: int, control: Any = None) -> tuple:
        """Run ``i``: ``(code, message, states, found)``; a failure is code 1, never raised."""
        return run_one(self.model, self.times, self.x0s[i], self.ps[i], control)

    def store(self, i: int, result: tuple, outcome: Outcome) -> None:
        """Put run ``i``'s result into ``outcome`` (states NaN past a terminal event)."""
        code, message, states, found = result
        if code == NOT_RUN:
            outcome.code[i] = NOT_RUN
            return
        if states is not None and len(states):
            if outcome.final_only:
                if len(states) == len(self.times):   # not stopped before the last time
                    outcome.states[i] = states[-1]
            else:
                outcome.states[i, :len(states)] = states
        self.found[i] = found
        if code == 0:
            outcome.ok(i)
        else:
            outcome.failed(i, message, code)

    def drop(self, runs: Sequence[int]) -> None:
        """Forget what these runs found (they were not valid runs)."""
        for i in runs:
            self.found[i] = None


def run_one(model: HybridModel, times: np.ndarray, x0: np.ndarray, p: np.ndarray,
            control: Any = None) -> tuple:
    """One run of ``model``: ``(code, message, states, found)``; stopped: ``NOT_RUN``."""
    found = HybridEvents(model.found_states)
    try:
        states, found = model.run(times, x0, p, [], control, found=found)
    except IntegrationError as error:
        if control is not None and control.stop:
            return NOT_RUN, "", None, None
        return 1, str(error), error.states, found
    return 0, "ok", states, found


def prepare_sweep(system, plan, engine, options, events: list, times: np.ndarray,
                  x0s: np.ndarray, ps: np.ndarray, trajectory_functions: Callable
                  ) -> HybridSweep:
    """The shared model, every run's numbers checked before any run.

    Raises
    ------
    InputError
        A contact's number out of range in some run (e outside [0, 1], ...),
        or a run that starts inside a contact: naming the run and the value.
    """
    distinct = np.unique(ps, axis=0)      # the contacts' numbers: checked once per value
    for p in distinct:
        try:
            check_contact_numbers(system, engine.equations, p)
        except InputError as error:
            run = int(np.flatnonzero((ps == p).all(axis=1))[0])
            raise InputError(f"run {run}: {error}") from None
    model = HybridModel(system, plan, engine, options, events, trajectory_functions)
    t0 = float(times[0])
    for i in range(len(x0s)):
        try:
            model.check_start(t0, x0s[i], ps[i])
        except InputError as error:
            raise InputError(f"run {i}: {error}") from None
    return HybridSweep(model, times, x0s, ps)


def run_here(sweep: HybridSweep, outcome: Outcome, progress) -> None:
    """Every run in this thread (a NumPy engine, SciPy's methods, Python inputs)."""
    with progress_bar(len(sweep.x0s), "sweep", unit="run", show=progress) as bar:
        i = 0
        try:
            for i in range(len(sweep.x0s)):
                sweep.store(i, sweep.one(i), outcome)
                bar.update(1)
        except KeyboardInterrupt:
            outcome.interrupted = True
            outcome.code[i] = NOT_RUN                  # the one in progress: not finished


def run_threads(sweep: HybridSweep, outcome: Outcome, jobs: int, progress) -> None:
    """The runs in chunks on a thread pool; Ctrl-C stops them within a step, keeping the rest.

    As :func:`multibody.ensemble.local.run_threads` (its pool:
    :func:`~multibody.ensemble.local.thread_chunks`): one
    :class:`~multibody.integrators.c_runtime.RunControl` the compiled
    segments poll; runs that finished before or after the interruption are
    kept, the others are not run.
    """
    def chunk(part: slice, control) -> list[tuple]:
        results = []
        for i in range(part.start, part.stop):
            if control.stop:
                results.append((NOT_RUN, "", None, None))
            else:
                results.append(sweep.one(i, control))
        return results

    def store(part: slice, results: list[tuple]) -> None:
        for i, result in zip(range(part.start, part.stop), results):
            sweep.store(i, result, outcome)

    thread_chunks(chunk, store, len(sweep.x0s), outcome, jobs, progress)


#: The models of the sweeps in progress on this process, by the sweep's token: a
#: worker in the client's own process uses the client's; another builds its own.
_MODELS: dict[str, HybridModel] = {}
_MODELS_LOCK = threading.Lock()
#: The tokens whose models a worker of this process built (the last one kept).
_BUILT: list[str] = []


def _worker_model(token: str, payload: tuple) -> tuple[HybridModel, np.ndarray]:
    with _MODELS_LOCK:
        model = _MODELS.get(token)
        if model is None:
            from ..integrators.simulation import prepare, trajectory_functions

            system, events, options = payload
            _, _, _, plan, engine = prepare(system)
            model = HybridModel(system, plan, engine, options, events, trajectory_functions)
            for old in _BUILT:
                _MODELS.pop(old, None)          # a finished sweep's
            _BUILT[:] = [token]
            _MODELS[token] = model
        return model, model.system._times


def _dask_task(token: str, payload: tuple, x0s: np.ndarray, ps: np.ndarray) -> list[tuple]:
    model, times = _worker_model(token, payload)
    return [run_one(model, times, x0, p) for x0, p in zip(x0s, ps)]


def run_dask(client, sweep: HybridSweep, system, events: list, outcome: Outcome,
             progress) -> None:
    """The runs on ``client``'s cluster in tasks of a fraction of a second each.

    The System (which pickles without its compiled engines) goes to the
    workers once; each worker builds the model (its engines compiled, or
    found in its cache) for its first task of the sweep, and reuses it.
    """
    from dask.distributed import as_completed

    from .distributed import chunk_size, pilot

    runs = len(sweep.x0s)
    token = uuid.uuid4().hex
    with _MODELS_LOCK:
        _MODELS[token] = sweep.model             # a worker in this process takes it as it is
    try:
        first: list = []
        per_run = pilot(lambda: first.append(sweep.one(0)))
        sweep.store(0, first[0], outcome)
        threads = max(1, sum(w.get("nthreads", 1)
                             for w in client.scheduler_info()["workers"].values()))
        size = chunk_size(per_run, runs - 1, threads)
        payload = client.scatter((system, events, sweep.model.options), broadcast=True)
        futures = {}
        for start in range(1, runs, size):
            part = slice(start, min(runs, start + size))
            future = client.submit(_dask_task, token, payload, sweep.x0s[part],
                                   sweep.ps[part], retries=3, pure=False)
            futures[future] = part
        stored: set = set()

        def collect(future) -> None:
            part = futures[future]
            stored.add(future)
            for i, result in zip(range(part.start, part.stop), future.result()):
                sweep.store(i, result, outcome)
            bar.update(part.stop - part.start)
        with progress_bar(runs, "sweep", unit="run", show=progress) as bar:
            bar.update(1)
            try:
                for future in as_completed(futures):
                    collect(future)
            except KeyboardInterrupt:
                outcome.interrupted = True
                for future in futures:             # keep what finished, cancel the rest
                    if future.status == "finished" and future not in stored:
                        collect(future)
                client.cancel([f for f in futures if f.status != "finished"])
    finally:
        with _MODELS_LOCK:
            _MODELS.pop(token, None)


def event_variables(sweep: HybridSweep, system) -> tuple[dict, dict]:
    """``(data variables, coordinates)`` of every run's events for the Dataset.

    Along ``event`` (one row per event of every run, runs in order, each
    run's events in time order): ``event_run``, ``event_name`` (the event's
    label, or 'impact', 'rest', 'release', 'slip' for a contact),
    ``event_time``, ``event_contact`` (the contact's name, '' for a user's
    event), ``event_impulse`` (NaN for a user's event), ``event_states``
    (``(event, state)``: the state just before). Along ``run``:
    ``stop_event`` (the terminal event that ended the run, '' for none) and
    ``stop_time`` (NaN for none).
    """
    names = [symbol_name(s) for s in system.states]
    run, label, t, contact, impulse, states = [], [], [], [], [], []
    stop_event = np.array([""] * len(sweep.found), dtype=object)
    stop_time = np.full(len(sweep.found), np.nan)
    for i, found in enumerate(sweep.found):
        if found is None:
            continue
        for row_label, row_t, row_x, row_contact, row_impulse in found.rows:
            run.append(i)
            label.append(row_label)
            t.append(row_t)
            contact.append(row_contact)
            impulse.append(row_impulse)
            states.append(row_x)
        if found.stopped is not None:
            stop_event[i], stop_time[i] = found.stopped
    data = {
        "event_run": (("event",), np.array(run, dtype=int)),
        "event_name": (("event",), np.array(label, dtype=object)),
        "event_time": (("event",), np.array(t, dtype=float)),
        "event_contact": (("event",), np.array(contact, dtype=object)),
        "event_impulse": (("event",), np.array(impulse, dtype=float)),
        "event_states": (("event", "state"),
                         np.array(states, dtype=float).reshape(len(run), len(names))),
        "stop_event": (("run",), stop_event),
        "stop_time": (("run",), stop_time),
    }
    return data, {"state": np.array(names, dtype=object)}


def events_table(dataset, run: int | None = None) -> Any:
    """The events of a sweep's runs as a pandas DataFrame, one row per event.

    Columns ``run``, ``event``, ``t``, one per state (just before the
    event), ``contact``, ``impulse``: those of ``sys.results.events`` with
    the run's index first; ``run=`` keeps one run's rows.

    Parameters
    ----------
    dataset : xarray.Dataset
        What :meth:`multibody.System.sweep` returned, with ``events=`` or
        impacts.
    run : int, optional
        Only this run's events.

    Examples
    --------
    >>> from multibody.models import bouncing_ball
    >>> sys = bouncing_ball(height=1.0, restitution=0.5)
    >>> ds = sys.sweep({'e': [0.5, 0.8]}, progress=False)
    >>> first = events_table(ds, run=0)
    >>> list(first.columns)
    ['run', 'event', 't', 'x', 'z', 'v_x', 'v_z', 'contact', 'impulse']
    >>> first['event'].iloc[0], round(float(first['t'].iloc[0]), 9)   # t1 = sqrt(2 h / g)
    ('impact', 0.451523641)
    """
    import pandas as pd

    if "event_run" not in dataset:
        raise InputError("this Dataset has no events: sweep with events= or with impacts "
                         "in sys.contacts")
    states = dataset["event_states"].values
    columns = {"run": dataset["event_run"].values, "event": dataset["event_name"].values,
               "t": dataset["event_time"].values}
    columns.update({str(name): states[:, j]
                    for j, name in enumerate(dataset["state"].values)})
    columns.update({"contact": dataset["event_contact"].values,
                    "impulse": dataset["event_impulse"].values})
    frame = pd.DataFrame(columns)
    if run is not None:
        frame = frame[frame["run"] == run].reset_index(drop=True)
    return frame


def check_names(system, names: set) -> None:
    """InputError if an output or a state is named like a variable of the events' table."""
    taken = set(EVENT_NAMES)
    clash = sorted(taken & (set(system.outputs) | {symbol_name(s) for s in system.states}
                            | names))
    if clash:
        raise InputError(f"{', '.join(clash)} would name both a variable of the sweep's "
                         "events (in the Dataset) and an output, state or swept value: "
                         "rename it")
