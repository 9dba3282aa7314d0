"""The JavaScript a viewer page computes with: the poses always, the equations when live.

Every page draws the motion at any time, not only at the output times: it
interpolates the states (a not-a-knot cubic spline through the Python
result, or the integrator's dense output after a re-simulation) and computes
every object's transform from them with generated JavaScript
(:func:`poses_source`). A live page (``scene.to_html(live=True)``) also
carries the equations of motion (:func:`multibody.codegen.js_printer.model_source`),
the specified inputs that are constants or expressions (traced functions
included) or tables of time (:class:`multibody.tabulated.Tabulated`, e.g. an
optimal control problem's found controls), and the Dormand-Prince
integrator, so moving a slider for a constant or an initial condition
re-simulates in the page.

What a page can and cannot re-simulate is decided here, once:
:func:`live_spec` returns the parameters, or the reason it cannot (an input
given as a Python function that could not be traced; a function JavaScript
does not have). A constrained system re-simulates too: the page solves its
dependent coordinates and speeds from the constraints (:func:`constraints_source`)
before each run, as :meth:`multibody.System.integrate` does, and integrates
with the Python run's method (DOP853 or RK45), in a Web Worker
(:func:`runtime_source`).

:func:`apply_values` takes the values the page copies (``{name: value}``)
back into a :class:`multibody.System`.

Examples
--------
>>> from multibody.models import mass_spring_damper
>>> sys = mass_spring_damper()
>>> apply_values(sys, {'k': 9.0, 'x': 0.5})
>>> sys.constants[sys.constants_symbols[1]], sys.initial_conditions[sys.states[0]]
(9.0, 0.5)
"""

from __future__ import annotations

import json
import math
import types
from collections.abc import Mapping
from functools import lru_cache
from importlib import resources

from ..codegen.c_printer import prepare
from ..codegen.engine import Engine
from ..codegen.js_printer import (
    JSPrintError,
    hybrid_source,
    js_function,
    model_source,
    plain_names,
    tables_source,
)
from ..codegen.js_printer import runtime_source as js_runtime_source
from ..equations import symbol_name
from ..integrators.options import DEFAULT_MAX_STEPS
from ..integrators.tableaux import dop853_js
from ..tabulated import Tabulated
from .errors import VisualizationError
from .live_hybrid import contact_ranges, hybrid_spec, page_events

__all__ = ["apply_values", "live_spec", "poses_source", "default_range", "LiveUnavailable"]

#: Tolerances of the page's integrator, as integrate()'s defaults.
RTOL = 1e-9
ATOL = 1e-9
#: The page's methods (codegen/dopri.js, dop853.js), as the C engine's.
METHODS = ("DOP853", "RK45")


class LiveUnavailable(Exception):
    """The page cannot re-simulate this system; the message says why (shown in the page)."""


def poses_source(exprs: list, names: dict) -> str:
    """``function poses(t, x, p, out)`` filling ``out`` with ``exprs`` (see :func:`js_function`)."""
    return js_function("poses", "t, x, p, out", [f"out[{i}]" for i in range(len(exprs))],
                       exprs, names, "v")


def default_range(value: float, kind: str) -> tuple[float, float]:
    """A slider's range for a constant (``'constant'``), an angle or another state.

    Constants keep their sign and span a tenth to three times their value
    (a mass or length never reaches zero); angles a full turn, -180 to 180
    degrees, or a turn about the value when it lies outside; other states
    the value plus or minus the larger of 1 and its size.

    Examples
    --------
    >>> default_range(60.0, 'constant'), default_range(0.0, 'state')
    ((6.0, 180.0), (-1.0, 1.0))
    """
    if kind == "constant":
        if value > 0:
            return 0.1 * value, 3.0 * value
        if value < 0:
            return 3.0 * value, 0.1 * value
        return -1.0, 1.0
    if kind == "angle":
        if -math.pi <= value <= math.pi:
            return -math.pi, math.pi
        return value - math.pi, value + math.pi
    half = max(1.0, abs(value))
    return value - half, value + half


def _plain_expressions(equations, expressions: dict) -> tuple[list, list]:
    """The equations (and their program, if any) with the input expressions substituted:
    the engines' :meth:`~multibody.codegen.engine.Engine.plain_expressions` and
    ``plain_program``, without building an engine."""
    holder = types.SimpleNamespace(equations=equations, expressions=dict(expressions))
    # the two methods read only .equations and .expressions, which holder has
    return (Engine.plain_expressions(holder),  # type: ignore[arg-type]
            Engine.plain_program(holder))  # type: ignore[arg-type]


def live_spec(system, controls: Mapping | None, events=None) -> tuple[str, dict]:
    """The equations as JavaScript and what the page's sliders need.

    Returns
    -------
    source : str
        :func:`~multibody.codegen.js_printer.model_source` of the system.
    spec : dict
        ``{'parameters': [...], 'r': [...], 'rtol', 'atol', 'method', 'x0'}``:
        one parameter per constant then per state (the dependent states of a
        constrained system excepted: the page solves them), ``{name, kind,
        index, value, min, max, angle}``, ``kind`` ``'constant'`` (``index``
        into ``p``) or ``'state'`` (into ``x``); ``r`` the inputs given as
        numbers; ``tables`` those given as :class:`~multibody.tabulated.Tabulated`
        (its ``spec()`` and the ``slots`` of ``r`` it fills); ``method`` the
        Python run's (``'DOP853'`` or ``'RK45'``; DOP853 before any run);
        ``maxSteps`` integrate()'s default; ``x0`` the whole initial state.
    events : list of Event, optional
        The scene's events: those with a reset and the terminal ones re-run
        in the page, with the system's :class:`~multibody.contact.Impact` contacts.

    Raises
    ------
    LiveUnavailable
        If an input is a Python function that could not be traced, the
        equations use a function JavaScript does not have, or a constraint
        uses an input given as a table.
    VisualizationError
        For ``controls`` naming something that is neither a constant nor a
        state, or with a range that is not two increasing finite numbers.
    """
    # The inputs as the engines see them, and the equations with every constant
    # (the input expressions' gains and numbers too): what the page computes.
    plan, eom, p, x0 = system._start_plan()
    p_values = p       # (p names each parameter's dict below)
    partition = _partition(system) if eom.constrained else None
    # The page solves the dependent states from the constraints before each run, as
    # integrate() does: they get no slider.
    dependent = set(partition.dependent) if partition is not None else set()
    jumping = page_events(events)
    if partition is not None and (jumping or getattr(system, "_contacts", None)):
        # The page solves the constraints at the start of a run only; after a reset or an
        # impulse they would have to be solved again, which the page does not do.
        raise LiveUnavailable(
            "the system has configuration or velocity constraints and events that reset "
            "the state or impacts: the page solves the constraints at the start only, not "
            "after each jump, so it shows the Python result")
    own = set(system.constants_symbols)
    parameters = []
    for j, symbol in enumerate(eom.constants):
        if symbol not in own:            # a number taken out of an input: no slider
            continue
        value = float(p[j])
        lo, hi = default_range(value, "constant")
        parameters.append({"name": symbol_name(symbol), "kind": "constant", "index": j,
                           "value": value, "min": lo, "max": hi, "angle": False,
                           "symbol": symbol})
    angles = set(eom.angle_coordinates)
    for i, symbol in enumerate(eom.states):
        if i in dependent:
            continue
        value = float(x0[i])
        angle = symbol in angles
        lo, hi = default_range(value, "angle" if angle else "state")
        parameters.append({"name": symbol_name(symbol), "kind": "state", "index": i,
                           "value": value, "min": lo, "max": hi, "angle": angle,
                           "symbol": symbol})
    for p_ in parameters:      # a restitution stays in [0, 1], a friction >= 0
        low, high = contact_ranges(system).get(p_["symbol"], (-math.inf, math.inf))
        p_["min"], p_["max"] = max(p_["min"], low), min(p_["max"], high)
        if p_["min"] >= p_["max"]:
            p_["max"] = p_["min"] + 1.0
    names = [p["name"] for p in parameters]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise VisualizationError(f"live: {', '.join(repeated)} names both a constant and a "
                                 "state, so the page could not tell their sliders apart")
    for key, bounds in (controls or {}).items():
        match = [p for p in parameters if key == p["symbol"] or key == p["name"]]
        if not match:
            raise VisualizationError(
                f"controls: {key!r} is neither a constant nor a state of the system (they "
                f"are: {', '.join(names)})")
        try:
            if isinstance(bounds, str) or any(isinstance(b, (bool, str)) for b in bounds):
                raise TypeError
            lo, hi = (float(b) for b in bounds)
        except (TypeError, ValueError):
            raise VisualizationError(f"controls: the range of {key} must be (min, max), "
                                     f"two numbers, not {bounds!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise VisualizationError(f"controls: the range of {key} must be two finite "
                                     f"numbers, min < max, not {bounds!r}")
        value = match[0]["value"]
        if not lo <= value <= hi:       # the slider could not show the value the page starts at
            raise VisualizationError(
                f"controls: the range of {key} ({lo:g}, {hi:g}) does not hold its value, "
                f"{value:g}: widen the range or change the value first")
        match[0].update(min=lo, max=hi)
    for p in parameters:
        del p["symbol"]

    # Inputs given as tables of time (multibody.tabulated.Tabulated) are played by the
    # page with the same interpolation; any other Python function cannot be.
    tables = [{**c.function.spec(), "slots": list(c.slots)} for c in plan.callbacks
              if isinstance(c.function, Tabulated)]
    functions = [c for c in plan.callbacks if not isinstance(c.function, Tabulated)]
    if functions:
        given = ", ".join(", ".join(c.names) for c in functions)
        raise LiveUnavailable(
            f"the specified input {given} is a Python function that could not be turned into "
            "an expression, so this page cannot re-simulate: it shows the Python result "
            "(give the input as a SymPy expression of time and the states, or a "
            "multibody.Tabulated table of time, to make it live)")
    try:
        flat, program = _plain_expressions(eom, plan.expressions)
        source = model_source(eom, flat, prepare(eom, flat, program))
        if partition is not None:
            source += constraints_source(eom, plan, partition)
    except JSPrintError as error:
        raise LiveUnavailable(f"the equations cannot run in the browser: {error}") from None
    spec = {"parameters": parameters, "r": [float(v) for v in plan.constant],
            "tables": tables, "rtol": RTOL, "atol": ATOL, "method": _method(system),
            "maxSteps": DEFAULT_MAX_STEPS, "x0": [float(v) for v in x0]}
    functions_ = [e.label for e in jumping if not e.is_expression]
    if functions_:
        raise LiveUnavailable(
            f"the event {', '.join(map(repr, functions_))} is a Python function, which the "
            "page cannot evaluate, so it shows the Python result (give the event as a SymPy "
            "expression of the states to make it live)")
    if jumping or getattr(system, "_contacts", None):
        # Resets and impacts: the page runs segment by segment (codegen/hybrid.js).
        try:
            more, spec["hybrid"] = hybrid_spec(system, eom, plan, p_values, jumping, ATOL,
                                               _plain_expressions)
        except JSPrintError as error:
            raise LiveUnavailable(f"the events or contacts cannot run in the browser: "
                                  f"{error}") from None
        source += more
    return source, spec


def _partition(system):
    """The dependent states of a constrained system at its initial conditions (as
    integrate() chooses them)."""
    from ..analysis.compiled import constraint_solver
    from ..analysis.points import state_at

    return state_at(system, constraint_solver(system), {}, "the initial conditions").partition


def _method(system) -> str:
    """The method the page integrates with: the Python run's, if it was one the page has."""
    results = system.__dict__.get("_results")
    stats = getattr(results, "stats", None)
    methods = getattr(stats, "methods", ()) or ()
    return methods[0] if methods and methods[0] in METHODS else "DOP853"


def constraints_source(eom, plan, partition) -> str:
    """JavaScript of the constraints the page solves: ``model.constraints``.

    ``constraintValues(t, x, p, r, out)`` gives ``[f_c; f_v]`` (the input
    expressions substituted, as in the equations), ``constraintJacobian``
    their derivatives with respect to the dependent coordinates (rows of
    ``f_c``), then the dependent speeds (rows of ``f_v``), each block
    row-major; ``codegen/simulate.js`` solves them.

    Raises
    ------
    LiveUnavailable
        If a constraint uses an input the page gives as a table of time.
    """
    plain = eom.plain_symbols
    r = plain["r"]
    rule = {r[slot]: eom.to_plain(expr) for slot, expr in plan.expressions.items()}
    configuration = [eom.to_plain(e).xreplace(rule) for e in eom.configuration_constraints]
    velocity = [eom.to_plain(e).xreplace(rule) for e in eom.velocity_constraints]
    tabled = {r[slot] for c in plan.callbacks for slot in c.slots}
    if any(e.free_symbols & tabled for e in configuration + velocity):
        raise LiveUnavailable("a constraint uses an input given as a table or a function, "
                              "which the page does not solve with: it shows the Python result")
    x = plain["x"]
    dq, du = list(partition.dependent_q), list(partition.dependent_u)
    names = plain_names(eom)
    values = configuration + velocity
    jac = [e.diff(x[j]) for e in configuration for j in dq]
    jac += [e.diff(x[j]) for e in velocity for j in du]
    state_names = [symbol_name(s) for s in eom.states]
    return "\n".join([
        js_function("constraintValues", "t, x, p, r, out",
                    [f"out[{i}]" for i in range(len(values))], values, names, "g"),
        js_function("constraintJacobian", "t, x, p, r, out",
                    [f"out[{i}]" for i in range(len(jac))], jac, names, "j"),
        (f"model.constraints = {{L: {len(configuration)}, M: {len(velocity)}, DQ: {dq}, "
         f"DU: {du}, names: {json.dumps(state_names)}, values: constraintValues, "
         "jacobian: constraintJacobian};"), ""])


def apply_values(system, values: Mapping[str, float]) -> None:
    """Set a system's constants and initial conditions from ``{name: value}`` (a page's copy).

    Parameters
    ----------
    system : multibody.System
        The copy to change (in place).
    values : dict
        Names as the page shows them: a constant's symbol name (``'k'``,
        ``'m_a'``) or a state's (``'q1'``); values in the model's units
        (radians for angles).

    Raises
    ------
    VisualizationError
        For a name that is neither a constant nor a state of the system.

    Examples
    --------
    >>> from multibody.models import mass_spring_damper
    >>> sys = mass_spring_damper()
    >>> apply_values(sys, {'k': 9.0, 'x': 0.5})
    >>> sys.constants['k'], sys.initial_conditions['x']
    (9.0, 0.5)
    """
    constants = {symbol_name(s): s for s in system.constants_symbols}
    states = {symbol_name(s): s for s in system.states}
    for name, value in values.items():
        if name in constants:
            system.constants[constants[name]] = float(value)
        elif name in states:
            system.initial_conditions[states[name]] = float(value)
        else:
            raise VisualizationError(
                f"{name!r} is neither a constant nor a state of the system (they are: "
                f"{', '.join([*constants, *states])})")


@lru_cache(maxsize=2)
def runtime_source(live: bool = True) -> str:
    """The page's static JavaScript: the linear solve, Dormand-Prince 5(4) and the
    splines (``codegen/dopri.js``, what every page draws with); for a page that
    re-simulates (``live``) also DOP853 (its tables from
    :func:`multibody.integrators.tableaux.dop853_js`, then ``codegen/dop853.js``)
    and the runs on the main thread or in a Web Worker (``codegen/simulate.js``).

    Examples
    --------
    >>> text = runtime_source()
    >>> 'multibodyRuntime.Dop853 =' in text and 'serveWorker' in text
    True
    >>> 'serveWorker' in runtime_source(live=False)
    False
    """
    if not live:
        return js_runtime_source()
    files = resources.files("multibody").joinpath("codegen")
    return "\n".join([js_runtime_source(), dop853_js(),
                      files.joinpath("dop853.js").read_text("utf-8"),
                      files.joinpath("simulate.js").read_text("utf-8")])


def live_source() -> str:
    """The static JavaScript of a page that re-simulates: its sliders and runs
    (``viz/static/live.js``, ``multibodyLive``), which other pages do not carry.

    Examples
    --------
    >>> 'var multibodyLive' in live_source()
    True
    """
    return resources.files("multibody").joinpath("viz", "static", "live.js").read_text("utf-8")


__all__ += ["JSPrintError", "hybrid_source", "live_source", "js_function", "plain_names",
            "runtime_source", "tables_source", "constraints_source"]
