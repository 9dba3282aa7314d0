"""``System.sweep``: many runs of one system, as one labelled xarray Dataset.

The runs differ in the values swept (constants and initial states, see
:mod:`multibody.ensemble.parameters`); everything else is the system as it
is: its other constants, initial conditions, specified inputs and times, and
the integration options given (as for :meth:`multibody.System.integrate`).
Each run is the very computation ``integrate()`` does for its values (the
same compiled model, the same options).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from .._version import __version__
from ..codegen.c_engine import CEngine
from ..equations import symbol_name
from ..errors import InputError
from ..events import prepare_events
from ..integrators import IntegrationOptions
from ..integrators.c_run import BATCH_METHODS, C_METHODS
from ..integrators.run import run, run_block
from ..integrators.simulation import prepare, trajectory_functions
from ..model_numbers import constants_symbols
from .distributed import CONNECT_TIMEOUT
from .hybrid_runs import HybridSweep, check_names, event_variables, prepare_sweep
from .hybrid_runs import run_dask as run_hybrid_dask
from .hybrid_runs import run_here as run_hybrid_here
from .hybrid_runs import run_threads as run_hybrid_threads
from .local import Outcome, default_jobs, rerun_stiff, run_python, run_threads, warn_interrupted
from .parameters import RunsTable, runs_table

__all__ = ["sweep"]

def sweep(system, parameters: Mapping, grid: bool = True, client=None, n_jobs: int | None = None,
          progress: bool | None = None, output: str = "full",
          connect_timeout: float = CONNECT_TIMEOUT, **integration):
    """Integrate ``system`` once per set of swept values; see :meth:`multibody.System.sweep`."""
    if system._ode_solver is not None:
        raise InputError("sweep() runs multibody's own integrators, but this System has "
                         "an ode_solver set: set sys.ode_solver = None to sweep, or loop "
                         "over integrate() to use that solver")
    if output not in ("full", "final"):
        raise InputError(f"output must be 'full' or 'final', not {output!r}")
    if (not isinstance(connect_timeout, (int, float)) or isinstance(connect_timeout, bool)
            or not 0 < connect_timeout < np.inf):
        raise InputError("connect_timeout must be a positive number of seconds, not "
                         f"{connect_timeout!r}")
    if n_jobs is not None and (not isinstance(n_jobs, int) or isinstance(n_jobs, bool)
                               or n_jobs < 1):
        raise InputError(f"n_jobs must be a positive whole number, not {n_jobs!r}")
    table = runs_table(system, parameters, grid)
    _refuse_dependent(system, table)   # first: the checks below could fail on them
    taken = {"status", "run", "time", *table.names}
    clash = sorted(taken & set(system.outputs))
    if clash:
        raise InputError(f"the output name(s) {', '.join(clash)} would be a coordinate or the "
                         "status of the sweep's Dataset: rename the output(s)")
    clash = sorted(taken & {symbol_name(s) for s in system.states})
    if clash:
        raise InputError(f"{', '.join(clash)} names both a swept constant (a coordinate of "
                         "the sweep's Dataset) and a state (a variable of it): rename one")
    if getattr(system, "_contact_list", None):
        system._sync_contacts()             # one appended since the list was set too
    events = integration.pop("events", None)
    event_list = prepare_events(events, system.equations, tuple(constants_symbols(system)))
    # Runs that jump (events, impacts): each through the hybrid loop (.hybrid_runs).
    hybrid = bool(event_list) or bool(getattr(system, "_contacts", None))
    if hybrid:
        check_names(system, set(table.names))
    allowed = ("method", "rtol", "atol", "max_step", "max_steps")
    unknown = sorted(set(integration) - set(allowed))
    if unknown:
        raise InputError(f"sweep() got the unknown option(s) {', '.join(unknown)}: the "
                         f"integration options are {', '.join(allowed)}")
    options = IntegrationOptions(**integration)
    times, p, x0, plan, engine = prepare(system, warn=True)  # every check, before any run
    x0s, ps = _rows(table, system, engine, x0, p)
    inconsistent = (_consistent_rows(system, engine, x0s, ps, table)
                    if system.equations.constrained else {})
    final_only = output == "final"
    outcome = Outcome(table.runs, len(times), len(x0), final_only, x0s,
                      [symbol_name(s) for s in system.states])
    quiet = replace(options, progress=False)     # one bar for the sweep, none per run

    def one(i):
        return run(engine, times, x0s[i], ps[i], plan, quiet)
    compiled = (isinstance(engine, CEngine) and options.method in BATCH_METHODS
                and not plan.callbacks)
    runs = None
    if hybrid:
        runs = _hybrid(system, event_list, plan, engine, quiet, times, x0s, ps, outcome,
                       client, n_jobs, progress, connect_timeout)
    elif client is not None:
        if not compiled:
            raise InputError(
                "a sweep on a Dask cluster runs the compiled engine's own methods "
                f"({', '.join(BATCH_METHODS)}) with inputs that are constants, SymPy "
                "expressions or traced functions; this system has "
                + ("Python callback inputs" if plan.callbacks else
                   f"method {options.method!r}" if isinstance(engine, CEngine) else
                   "no compiled engine"))
        _distributed(client, engine, times, x0s, ps, plan, options, outcome, progress,
                     connect_timeout)
    elif compiled:
        assert isinstance(engine, CEngine)  # as compiled says: narrows the type for mypy

        def run_chunk(part, control):          # the states straight into the result
            return run_block(engine, times, x0s[part], ps[part], plan.constant, options,
                             final_only, control, outcome.states[part])
        run_threads(run_chunk, table.runs, outcome, options, n_jobs or default_jobs(),
                    progress)
    else:
        run_python(one, table.runs, outcome, progress)
    if not outcome.interrupted:
        rerun_stiff(one, outcome)
    for i, message in inconsistent.items():       # never integrated from a wrong start
        outcome.states[i] = np.nan
        outcome.failed(i, message)
    if runs is not None:
        runs.drop(list(inconsistent))
    if outcome.interrupted:
        warn_interrupted(outcome)
    outputs = _outputs(system, engine, plan, times, ps, outcome) if system.outputs else {}
    dataset = _dataset(system, table, times, outcome, options, engine, outputs)
    if runs is None:
        return dataset
    data, coords = event_variables(runs, system)
    return dataset.assign_coords(coords).assign(data)


def _hybrid(system, event_list, plan, engine, options, times, x0s, ps, outcome, client,
            n_jobs, progress, connect_timeout) -> HybridSweep:
    """Every run with its events and impacts (:mod:`.hybrid_runs`), here or on ``client``."""
    runs = prepare_sweep(system, plan, engine, options, event_list, times, x0s, ps,
                         trajectory_functions)
    if client is not None:
        from .distributed import connect

        client, cluster = connect(client, connect_timeout)
        try:
            run_hybrid_dask(client, runs, system, event_list, outcome, progress)
        finally:
            if cluster is not None:
                client.close()
                cluster.close()
    elif isinstance(engine, CEngine) and options.method in C_METHODS:
        # The segments' C releases the GIL; the Python between them (the jumps, each
        # segment's setup) does not, so threads gain less than for ordinary runs.
        run_hybrid_threads(runs, outcome, n_jobs or default_jobs(), progress)
    else:
        run_hybrid_here(runs, outcome, progress)
    return runs


def _outputs(system, engine, plan, times, ps, outcome: Outcome) -> dict:
    """``{name: values}`` of the system's outputs along every run (NaN where it has none).

    Evaluated here, run by run, from the states (as ``integrate()`` does for
    its results): a few microseconds a time per run, more if an output uses
    the state derivatives or an input is a Python callback.
    """
    from ..outputs import evaluate_along

    functions = trajectory_functions(system, engine, plan, [], [])
    names = list(system.outputs)
    shape = outcome.states.shape[:-1]
    values = {name: np.full(shape, np.nan) for name in names}
    at = np.asarray(times[-1:] if outcome.final_only else times, dtype=float)
    for i in range(len(outcome.code)):
        states = outcome.states[i][None, :] if outcome.final_only else outcome.states[i]
        rows = ~np.any(np.isnan(states), axis=1)
        if not rows.any():
            continue
        got = evaluate_along(functions, engine, at[rows], states[rows], ps[i], plan,
                             functions.needs_derivatives)
        for j, name in enumerate(names):
            if outcome.final_only:
                values[name][i] = got[0, j]
            else:
                values[name][i, rows] = got[:, j]
    return values


def _rows(table: RunsTable, system, engine, x0: np.ndarray, p: np.ndarray):
    """The initial state and constants of every run (engine order)."""
    x0s = np.tile(x0, (table.runs, 1))
    ps = np.tile(p, (table.runs, 1))
    state_index = {s: i for i, s in enumerate(system.states)}
    constant_index = {c: i for i, c in enumerate(engine.equations.constants)}
    for column, (symbol, kind) in enumerate(zip(table.symbols, table.kinds)):
        if kind == "state":
            x0s[:, state_index[symbol]] = table.values[:, column]
        else:
            ps[:, constant_index[symbol]] = table.values[:, column]
    return x0s, ps


def _refuse_dependent(system, table: RunsTable) -> None:
    """InputError for a swept dependent state: each run solves it from the constraints."""
    eom = system.equations
    dependent = set(eom.dependent_coordinates or ()) | set(eom.dependent_speeds or ())
    named = sorted(symbol_name(s) for s, kind in zip(table.symbols, table.kinds)
                   if kind == "state" and s in dependent)
    if named:
        raise InputError(f"{', '.join(named)}: dependent state(s), solved from the "
                         "constraints in every run; sweep the independent ones")


def _consistent_rows(system, engine, x0s, ps, table: RunsTable) -> dict:
    """Each run's dependent states solved from the constraints, as ``integrate()`` does.

    With the run's own constants and swept (independent) states, the
    dependent states are solved (from the given values, if any, as Newton's
    start). Returns ``{run: message}`` for the runs where that fails (their
    status: a failed run never stops the sweep).
    """
    from ..analysis.compiled import constraint_solver
    from ..analysis.points import state_at
    from ..errors import ConstraintError, ConvergenceError

    solver = constraint_solver(system)
    eom = system.equations
    swept = [s for s, kind in zip(table.symbols, table.kinds) if kind == "state"]
    index = [engine.equations.constants.index(c) for c in eom.constants]
    base = dict(system.initial_conditions)
    failures = {}
    for i in range(len(x0s)):
        for symbol in swept:
            base[symbol] = x0s[i, system.states.index(symbol)]
        try:
            # The dependent states solved for each run (the given ones are where
            # Newton starts): with other independent values, they change too. The
            # swept ones are never solved for: the others are guesses (Lagrange's
            # method chooses its dependent states among them).
            guesses = {s: v for s, v in base.items() if s not in swept}
            x0s[i] = state_at(system, solver, guesses, "the initial conditions", base=base,
                              solve_given=True, p=ps[i, index]).x
        except (ConstraintError, ConvergenceError) as error:
            failures[i] = f"not run: {error}"
    return failures


def _distributed(client, engine, times, x0s, ps, plan, options, outcome, progress,
                 connect_timeout) -> None:
    from .distributed import connect, pilot, run_dask

    client, cluster = connect(client, connect_timeout)
    try:
        binary = engine.binary(batch=True)   # the sweeps' library: built before the pilot
        per_run = pilot(lambda: run_block(engine, times, x0s[:1], ps[:1], plan.constant,
                                          options, outcome.final_only))
        run_dask(client, binary, times, x0s, ps, plan.constant, options, outcome,
                 per_run, progress)
    finally:
        if cluster is not None:
            client.close()
            cluster.close()


def _dataset(system, table: RunsTable, times, outcome: Outcome, options, engine,
             outputs: dict):
    try:
        import xarray as xr
    except ImportError as error:
        raise ImportError("System.sweep returns an xarray.Dataset: pip install xarray") \
            from error
    names = [symbol_name(s) for s in system.states]
    dims = ("run",) if outcome.final_only else ("run", "time")
    data = {name: (dims, outcome.states[..., j]) for j, name in enumerate(names)}
    data.update({name: (dims, values) for name, values in outputs.items()})
    data["status"] = (("run",), np.array(outcome.messages, dtype=object))
    coords = {"run": np.arange(table.runs)}
    if not outcome.final_only:
        coords["time"] = np.asarray(times, dtype=float)
    coords.update({name: ("run", table.values[:, j]) for j, name in enumerate(table.names)})
    attrs = {
        "method": options.method, "rtol": options.rtol, "atol": options.atol,
        "max_step": options.max_step, "model": getattr(engine, "_key", type(engine).__name__),
        "multibody_version": __version__, "grid": int(table.grid),
        "parameters": list(table.names), "shape": list(table.shape),
        "coordinate_names": [symbol_name(q) for q in system.coordinates], "output":
            "final" if outcome.final_only else "full",
        "interrupted": int(outcome.interrupted),
    }
    if outcome.final_only:
        attrs["time"] = float(times[-1])        # the time of the final states
    return xr.Dataset(data, coords=coords, attrs=attrs)
