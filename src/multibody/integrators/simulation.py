"""One run of a System: its plan (numbers checked, inputs resolved, the engine) and its driver.

:func:`integrate` is :meth:`multibody.System.integrate` with multibody's own
integrators: it checks everything the user set (:func:`prepare`), runs the
engine once and returns the states with their :class:`~multibody.results.Trajectory`
(outputs, constraint residuals and events along the run). :func:`plan` is
what any generated code needs from the System: the input plan at a state,
the equations the code computes (the constants of the input expressions
taken in) and the parameter vector ``p``.

Each function takes the System as its first argument. It is not imported
here (it imports this module), nor is :mod:`multibody.analysis` (which
builds on the runs): a constrained System's dependent initial states and its
constraint residuals come from the System's ``_initial_state`` and
``_residuals``, which hand them to :mod:`multibody.analysis`.
"""

from __future__ import annotations

import contextlib
import warnings
from typing import Any

import numpy as np
import sympy as sm

from ..codegen import Engine, build_engine
from ..equations import EquationsOfMotion
from ..errors import InputError, MissingConstantError, UnspecifiedInputWarning, outside_multibody
from ..events import EventRun, expression_templates, prepare_events
from ..inputs import InputPlan, resolve_inputs, still_holds
from ..keys import names_of
from ..model_numbers import (
    check_specified_keys,
    constants_symbols,
    input_constants,
    read_only,
    recheck,
)
from ..outputs import evaluate_along
from ..results import Trajectory
from .hybrid import integrate_hybrid, merged_stats, needs_hybrid
from .options import DEFAULT_MAX_STEPS, IntegrationOptions
from .run import run as run_engine

__all__ = ["engine_for", "inputs_and_engine", "integrate", "keep", "plan", "prepare", "rhs",
           "rhs_at_start", "start_plan", "trajectory", "trajectory_functions"]

# ``system`` is a multibody.System throughout (typed Any: that module imports this one).
System = Any


def integrate(system: System, method: str = "auto", rtol: float | None = None,
              atol: float | None = None, max_step: float | None = None,
              max_steps: int | None = DEFAULT_MAX_STEPS, progress: bool = True,
              events: Any = None) -> tuple[np.ndarray, Trajectory]:
    """One run from ``times[0]``: the states at ``times`` and the run's Trajectory.

    See :meth:`multibody.System.integrate`; an input left at 0.0 is warned
    about in its caller's caller (the user's line that called ``integrate()``).
    """
    options = _options(method, rtol, atol, max_step, max_steps, progress)
    if getattr(system, "_contact_list", None):
        system._sync_contacts()             # one appended since the list was set too
    event_list = [] if events is None else prepare_events(
        events, system.equations, tuple(constants_symbols(system)))
    times, p, x0, plan, engine = prepare(system, warn=True)
    functions, run = None, None
    if event_list or system.outputs:
        templates, values = expression_templates(event_list)
        functions = trajectory_functions(system, engine, plan, templates, list(values))
        if event_list:
            run = EventRun(event_list, functions, np.array(list(values.values())),
                           tuple(system.equations.states))
            run.check(float(times[0]), x0)
    report: list = []
    if needs_hybrid(system, event_list):
        # Resets and contacts: segment by segment (integrators.hybrid).
        states, found = integrate_hybrid(system, times, x0, p, plan, engine, options,
                                         event_list, report, trajectory_functions)
        return states, trajectory(system, times[:len(states)], states, plan, engine, p,
                                  functions, found, merged_stats(report))
    states = run_engine(engine, times, x0, p, plan, options, events=run, stats=report)
    return states, trajectory(system, times[:len(states)], states, plan, engine, p,
                              functions, run, report[-1] if report else None)


def _options(method: Any, rtol: Any, atol: Any, max_step: Any, max_steps: Any,
             progress: Any) -> IntegrationOptions:
    """The checked options of these arguments (frozen: the last ones are reused)."""
    # The types too: True == 1 == 1.0, but rtol=True is an error.
    key = (method, rtol, atol, max_step, max_steps, progress, type(method), type(rtol),
           type(atol), type(max_step), type(max_steps), type(progress))
    try:
        return _OPTIONS[key]
    except (KeyError, TypeError):   # new, or unhashable (checked, and refused, below)
        pass
    given: dict[str, Any] = {"rtol": rtol, "atol": atol, "max_step": max_step}
    options = IntegrationOptions(method, **{k: v for k, v in given.items() if v is not None},
                                 max_steps=max_steps, progress=progress)
    with contextlib.suppress(TypeError):
        if len(_OPTIONS) > 64:
            _OPTIONS.clear()
        _OPTIONS[key] = options
    return options


#: Arguments of integrate() (with their types) -> their IntegrationOptions.
_OPTIONS: dict = {}


def prepare(system: System, warn: bool = False
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, InputPlan, Engine]:
    """Check everything the user set, in one place, before any work.

    With ``warn``, an input left at 0.0 is warned about, at the user's line
    that called multibody.
    """
    # The last one again when nothing it depends on changed (the same key: the
    # stamps of the dicts, the objects; and its user functions still_hold):
    # the checks, the plan and the engine of start_plan and engine_for at once.
    key = _prepare_key(system)
    memo = system.__dict__.get("_prepare_memo")
    if key is not None and memo is not None and memo[0] == key and still_holds(
            memo[4], tuple(system._equations.states), system._equations.time, memo[3],
            key[-2], system.trace_inputs, key[-1]):
        p, x0, plan, engine = memo[2].copy(), memo[3].copy(), memo[4].copy(), memo[5]
    else:
        plan, equations, p, x0 = start_plan(system)
        engine = engine_for(system, plan, equations)
        if key is not None and not system._equations.constrained:
            # (with the objects of the key's ids, so that those stay theirs)
            system.__dict__["_prepare_memo"] = (
                key, system._times, p.copy(), x0.copy(), plan.copy(), engine,
                (system._equations, system._engines, system._equations_with,
                 system.__dict__.get("_contacts")))
    if warn and plan.missing:
        warnings.warn(
            f"no value for the specified input(s) {names_of(plan.missing)}: they are "
            "0.0. Give them in sys.specifieds (0.0 too, to silence this warning)",
            UnspecifiedInputWarning, stacklevel=outside_multibody())
    return system._times, p, x0, plan, engine


def _prepare_key(system: System) -> tuple | None:
    """What :func:`prepare` depends on besides the user functions (None without times).

    Objects by their ids (the memo keeps them, so that the ids stay theirs):
    the dicts' stamps, the times and their ends, the equations, engines,
    backend and contacts.
    """
    times = system._times
    if times is None:
        return None
    outputs = system.__dict__.get("_outputs")
    return (system._specifieds.stamp, system._constants.stamp,
            system._initial_conditions.stamp, None if outputs is None else outputs.stamp,
            bool(system.trace_inputs), id(system._equations), id(system._engines),
            id(system._equations_with), system._backend,
            tuple(map(id, system.__dict__.get("_contacts") or ())), id(times),
            float(times[0]), float(times[-1]))


def inputs_and_engine(system: System, x0: np.ndarray, t0: float, t_end: float | None
                      ) -> tuple[InputPlan, Engine, np.ndarray]:
    """The input plan at ``(x0, t0)``, the engine for it and its parameter vector."""
    plan_, equations, p = plan(system, x0, t0, t_end)
    return plan_, engine_for(system, plan_, equations), p


def plan(system: System, x0: np.ndarray, t0: float, t_end: float | None
         ) -> tuple[InputPlan, EquationsOfMotion, np.ndarray]:
    """The input plan at ``(x0, t0)``, the equations the code computes, and ``p``.

    The equations have every constant of the system and the numbers taken
    out of the input expressions (:attr:`EquationsOfMotion.extra_constants`);
    ``p`` is their values, in their order. What any generated code (C, or
    the viewer's JavaScript) needs.

    Every dictionary is checked again first: items written into them are
    checked only here (and the constants of the system change with the
    input expressions).
    """
    # Nothing written since the last plan at this point: its user functions are
    # called again (still_holds) and the rest is reused. Half the Python around
    # a small model's run was redoing this plan. (The checks of the dicts that
    # follow are skipped too: they passed for the stamps of the key.)
    key = _plan_key(system, x0, t0, t_end)
    memo = system.__dict__.get("_plan_memo")
    if memo is not None and memo[0] == key and memo[4] is system._equations and still_holds(
            memo[1], tuple(system._equations.states), system._equations.time, x0, float(t0),
            system.trace_inputs, t_end):
        return memo[1].copy(), memo[2], memo[3].copy()
    check_specified_keys(system, system._specifieds)
    for what in ("constants", "initial_conditions"):
        recheck(system, what)
    constants = tuple(constants_symbols(system))
    missing = [s for s in constants if not dict.__contains__(system._constants, s)]
    if missing:
        raise MissingConstantError(
            f"no value for the constant(s) {names_of(missing)}: set "
            "sys.constants[symbol] = value (there is no default)")
    eom = system._equations
    plan = resolve_inputs(system._specifieds, eom.specifieds, eom.states, constants,
                          eom.time, x0, t0, system.trace_inputs, t_end)
    extra = frozenset(input_constants(system)) | frozenset(plan.parameters)
    if extra not in system._equations_with:
        system._equations_with[extra] = (eom.with_constants(
            sorted(extra, key=sm.default_sort_key)) if extra else eom)
    equations = system._equations_with[extra]
    values = {**plan.parameters, **system._constants}
    p = np.array([dict.__getitem__(values, s) for s in equations.constants], dtype=float)
    system.__dict__["_plan_memo"] = (key, plan.copy(), equations, p.copy(), system._equations)
    return plan, equations, p


def _plan_key(system: System, x0: np.ndarray, t0: float, t_end: float | None) -> tuple:
    """What a plan depends on besides its user functions: the stamps of the dicts.

    And what the checks of the dicts depend on: the initial conditions' stamp
    and the contacts (their symbols are constants too).
    """
    outputs = system.__dict__.get("_outputs")
    return (system._specifieds.stamp, system._constants.stamp,
            None if outputs is None else outputs.stamp, bool(system.trace_inputs),
            np.asarray(x0, dtype=float).tobytes(), float(t0),
            None if t_end is None else float(t_end), system._initial_conditions.stamp,
            tuple(map(id, system.__dict__.get("_contacts") or ())))


def start_plan(system: System
               ) -> tuple[InputPlan, EquationsOfMotion, np.ndarray, np.ndarray]:
    """:func:`plan` at the initial conditions and the first time, and the initial state."""
    times = system._times
    if times is None:
        raise InputError("times is not set: give the output times, e.g. "
                         "sys.times = np.linspace(0.0, 10.0, 500)")
    t0, t_end = float(times[0]), float(times[-1])
    # The initial state of the same dicts, equations and start is the same:
    # the checks passed for these stamps and the constraints were solved.
    given = system._initial_conditions
    key = (given.stamp, system._equations, system._constants.stamp,
           tuple(map(id, system.__dict__.get("_contacts") or ())))
    memo = system.__dict__.get("_x0_memo")
    if memo is not None and memo[0] == key:
        x0 = memo[1].copy()
    else:
        recheck(system, "initial_conditions")
        x0 = np.array([dict.get(given, s, 0.0) for s in system._equations.states],
                      dtype=float)
        if system._equations.constrained:
            # Dependent states not given are solved from the constraints (the given
            # ones checked), before anything is compiled; not remembered (the
            # constraints may involve the inputs' functions).
            x0 = system._initial_state(x0, t0)
        else:
            system.__dict__["_x0_memo"] = (key, x0.copy())
    return (*plan(system, x0, t0, t_end), x0)


def engine_for(system: System, plan: InputPlan, equations: EquationsOfMotion) -> Engine:
    """The System's engine for ``equations`` and the input expressions, built once."""
    # Keyed by what is compiled: the input expressions with their numbers
    # taken out (plan.parameters), so new numbers reuse the engine.
    # The last one found, by identity (hashing the expressions was a tenth of
    # the Python around the seed's run): same engines, equations and expressions.
    last = system.__dict__.get("_engine_memo")
    items = tuple(plan.expressions.items())
    if (last is not None and last[0] is system._engines and last[1] is equations
            and last[2] == system._backend and len(last[3]) == len(items)
            and all(a[0] == b[0] and a[1] is b[1] for a, b in zip(last[3], items))):
        return last[4]
    key = (system._backend, equations.extra_constants, frozenset(items))
    if key not in system._engines:
        system._engines[key] = build_engine(equations, plan.expressions, system._backend)
    engine = system._engines[key]
    system.__dict__["_engine_memo"] = (system._engines, equations, system._backend, items, engine)
    return engine


def rhs(system: System, x: Any, t: float) -> np.ndarray:
    """``dx/dt`` at ``(x, t)`` with the System's constants and inputs."""
    x = np.asarray(x, dtype=float)
    if x.shape != (len(system._equations.states),):
        raise InputError(
            f"x must have shape ({len(system._equations.states)},), not {x.shape}")
    t_end = None if system._times is None else float(system._times[-1])
    plan_, engine, p = inputs_and_engine(system, x, float(t), t_end)
    return engine.rhs(t, x, p, plan_.values(x, t))


def rhs_at_start(system: System) -> np.ndarray:
    """``dx/dt`` at the initial conditions and ``times[0]``, every number checked first."""
    times, p, x0, plan_, engine = prepare(system, warn=True)
    return engine.rhs(times[0], x0, p, plan_.values(x0, times[0]))


def keep(system: System, times: np.ndarray, states: Any) -> Trajectory:
    """Results of a run made by an odeint-style solver (no events there)."""
    plan_, equations, p, _ = start_plan(system)
    engine = engine_for(system, plan_, equations)
    functions = None
    if system._outputs:
        functions = trajectory_functions(system, engine, plan_, [], [])
    return trajectory(system, times, np.asarray(states, dtype=float), plan_, engine, p,
                      functions, None)


def trajectory(system: System, times: np.ndarray, states: np.ndarray, plan: InputPlan,
               engine: Engine, p: np.ndarray, functions: Any, run: Any,
               stats: Any = None) -> Trajectory:
    """The results of a run: states, outputs and constraint residuals along it, events."""
    outputs = {}
    if system._outputs:
        values = evaluate_along(functions, engine, times, states, p, plan,
                                functions.needs_derivatives)
        outputs = {name: read_only(values[:, i].copy())
                   for i, name in enumerate(system._outputs)}
    residuals, names = system._residuals(times, states) if system._equations.constrained \
        else (None, ())
    if residuals is not None:
        residuals = read_only(residuals)
    # The results keep their own copy: editing the returned array leaves them be.
    eom = system._equations
    return Trajectory._of(times, read_only(states.copy()), tuple(eom.states),
                      dict(system._constants), eom.coordinates, eom.angle_coordinates,
                      outputs, residuals, names,
                      run.to_dataframe() if run is not None else None,
                      run.stopped if run is not None else None, stats,
                      tuple(getattr(run, "jumps", ())))


def trajectory_functions(system: System, engine: Engine, plan: InputPlan, events: list,
                         parameters: list) -> Any:
    """Outputs and event functions compiled beside ``engine`` (same ``p`` and ``r``)."""
    from ..codegen.c_engine import CEngine
    from ..codegen.functions import trajectory_functions as compiled_trajectory_functions

    outputs = tuple(system._outputs.items())
    key = ("trajectory", id(engine), outputs, tuple(events))
    if key not in system._analysis:
        functions = compiled_trajectory_functions(
            engine.equations, plan.expressions, [e for _, e in outputs], list(events),
            parameters, compiled=isinstance(engine, CEngine))
        functions.needs_derivatives = any(
            e.atoms(sm.Derivative) - set(system._equations.states) for _, e in outputs)
        system._analysis[key] = (engine, functions)  # the engine kept alive with its id
    return system._analysis[key][1]
