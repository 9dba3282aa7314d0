"""What a live page needs to re-simulate a motion that jumps: events, resets and impacts as
JavaScript.

A system with :class:`~multibody.contact.Impact` contacts, or a scene with
events (:attr:`multibody.viz.Scene.events`: the terminal ones, and those with a
``reset``), re-simulates in the page segment by segment, as
:mod:`multibody.integrators.hybrid` does in Python: the page's driver
(``codegen/hybrid.js``) stops a segment at the earliest event of a step, applies
the reset or the contacts' impulses there (a port of
:meth:`multibody.contact.modes.ContactModes.resolve`) and starts the next one.
This module prints what it evaluates, from the SymPy expressions the C path
compiles: each mode's equations (a held contact's force joins them,
:meth:`~multibody.contact.modes.ContactModes.held_equations`), each mode's event
functions (:meth:`~multibody.contact.modes.ContactModes.events` and the user's),
and one function of the jump's quantities (the contacts' gaps, normal speeds,
Jacobians and impulse maps, :meth:`~multibody.contact.modes.ContactModes.quantities`,
then the resets' values).

The modes printed are the free one and those that hold one contact (sticking,
or sliding when it has friction); with at most :data:`ALL_MODES_UP_TO`
contacts, every combination. A run that reaches another stops in the page,
saying so.

Examples
--------
>>> from multibody.models import bouncing_ball
>>> sys = bouncing_ball()
>>> plan, eom, p, x0 = sys._start_plan()
>>> from multibody.viz.live import _plain_expressions
>>> source, spec = hybrid_spec(sys, eom, plan, p, [], 1e-9, _plain_expressions)
>>> sorted(spec['modes']), [c['name'] for c in spec['contacts']]
([',', '-1', '0'], ['floor'])
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import Any

import numpy as np
import sympy as sm

from ..codegen.c_printer import prepare
from ..codegen.js_printer import js_function, model_source, plain_names
from ..events import Event
from ..integrators.hybrid import CONE_TOLERANCE, FLIGHT_STEPS
from .errors import VisualizationError

__all__ = ["ALL_MODES_UP_TO", "contact_ranges", "hybrid_spec", "mode_key", "page_events"]

#: With at most this many contacts the page has every mode (set of contacts held).
ALL_MODES_UP_TO = 3


def mode_key(held: frozenset) -> str:
    """How the page names a mode: its held contacts sorted, joined by commas (',' for none).

    Examples
    --------
    >>> mode_key(frozenset()), mode_key(frozenset({2, -1}))
    (',', '-1,2')
    """
    return ",".join(str(k) for k in sorted(held)) if held else ","


def page_events(events: Any) -> list[Event]:
    """The events that change a page's motion: those with a reset, and the terminal ones.

    Raises
    ------
    VisualizationError
        For something that is not an Event.

    Examples
    --------
    >>> import sympy.physics.mechanics as me
    >>> z, v = me.dynamicsymbols('z v')
    >>> [e.label for e in page_events([Event(z, reset={v: -v}, name='bounce'), Event(v)])]
    ['bounce']
    """
    if events is None:
        return []
    if isinstance(events, Event):
        events = [events]
    found = []
    for event in events:
        if not isinstance(event, Event):
            raise VisualizationError(f"events must be multibody.Event objects, not {event!r}")
        if event.resets or event.terminal:
            found.append(event)
    return found


def _modes(laws: list) -> list[frozenset]:
    """The held sets the page gets equations for (see the module's docstring)."""
    choices = [[None, k] + ([-k - 1] if law.tangents is not None else [])
               for k, law in enumerate(laws)]
    if len(laws) <= ALL_MODES_UP_TO:
        return [frozenset(c for c in combo if c is not None)
                for combo in itertools.product(*choices)]
    return [frozenset()] + [frozenset({c}) for option in choices for c in option[1:]]


def hybrid_spec(system: Any, eom: Any, plan: Any, p: Any, events: list[Event], atol: float,
                plain_expressions: Callable) -> tuple[str, dict]:
    """The JavaScript of a motion that jumps, and what the page's driver needs to know.

    Parameters
    ----------
    system : multibody.System
        Its ``contacts`` (the :class:`~multibody.contact.Impact` ones).
    eom : multibody.equations.EquationsOfMotion
        The equations the page integrates (``system._start_plan()``'s).
    plan : multibody.inputs.InputPlan
        The inputs (their expressions are substituted as in the equations).
    p : numpy.ndarray
        The values of ``eom.constants`` (the contacts' numbers are checked).
    events : list of Event
        The user's events that the page runs (:func:`page_events`).
    atol : float
        The page's absolute tolerance: the contacts' tolerances follow it as
        in :mod:`multibody.integrators.hybrid`.
    plain_expressions : callable
        ``(equations, input expressions) -> (flat, program)``: what the page's
        model is printed from (:func:`multibody.viz.live.live_spec`'s).

    Returns
    -------
    source : str
        A function body ending with ``const hybrid = {models, events, quantities}``:
        the held modes' models (``null`` for the free one, the page's own), each
        mode's event functions ``g(t, x, p, r, out)`` and ``quantities(t, x, p, r, out)``.
    spec : dict
        ``modes`` (``{key: index}``, :func:`mode_key`), ``modeEvents`` (per mode,
        ``{label, kind, contact, direction}``: kind ``'user'``, ``'impact'``,
        ``'release'``, ``'slip'`` or ``'stick'``), ``resets`` (``{label: [offset, [slots]]}``
        into the quantities), ``contacts`` (``{name, tangents}``), ``nQuantities``,
        ``layout`` (per contact, where its quantities are: :func:`_layout`), the
        tolerances, and ``flightSteps`` (a segment's steps stay below its
        flight over this, as in :mod:`multibody.integrators.hybrid`).

    Raises
    ------
    multibody.codegen.js_printer.JSPrintError
        If an expression uses a function JavaScript does not have.
    VisualizationError
        For an event given as a Python function (the page cannot call it).
    """
    from ..contact.impact import laws_of
    from ..contact.modes import ContactModes

    for event in events:
        if not event.is_expression:
            raise VisualizationError(
                f"the event {event.label!r} is a Python function, which the page cannot "
                "evaluate: give it as a SymPy expression of the states")
    impacts = list(getattr(system, "_contacts", None) or [])
    constants = dict(zip(eom.constants, [float(v) for v in p]))
    for contact in impacts:
        contact.check_numbers(constants)
    laws = laws_of(system, impacts) if impacts else []
    # The tolerances of integrators/hybrid.py _contact_modes at the page's atol.
    modes = ContactModes(laws, eom, rest_height=10.0 * atol, speed_tolerance=1e-6,
                         gap_tolerance=100.0 * atol + 1e-12, stick_speed=100.0 * atol + 1e-12)
    names = plain_names(eom)
    plain = eom.plain_symbols
    inputs = {plain["r"][slot]: eom.to_plain(expr) for slot, expr in plan.expressions.items()}

    def plain_of(expr: Any) -> sm.Expr:
        out = eom.to_plain(sm.sympify(expr))
        return out.xreplace(inputs) if inputs else out

    state_index = {s: i for i, s in enumerate(eom.states)}
    quantities = [plain_of(q) for q in modes.quantities()] if laws else []
    resets: dict[str, list] = {}
    for event in events:
        if event.reset is not None:
            resets[event.label] = [len(quantities), [state_index[s] for s, _ in event.reset]]
            quantities += [plain_of(value) for _, value in event.reset]

    parts = []
    held_sets = _modes(laws) if laws else [frozenset()]
    mode_index: dict[str, int] = {}
    mode_events: list[list[dict]] = []
    models: list[str] = []
    functions: list[str] = []
    user = [{"label": e.label, "kind": "user", "contact": -1,
             "direction": int(e.direction or 0)} for e in events]
    labels = {e.label for e in events}
    for i, held in enumerate(held_sets):
        mode_index[mode_key(held)] = i
        if held:
            held_eom = modes.held_equations(held)
            flat, program = plain_expressions(held_eom, plan.expressions)
            parts.append(f"const model_{i} = (function () {{\n"
                         + model_source(held_eom, flat, prepare(held_eom, flat, program))
                         + "return model;\n})();\n")
            models.append(f"model_{i}")
        else:
            models.append("null")
        mine = list(user)
        exprs = [plain_of(e.expr) for e in events]
        for event, kind, k in (modes.events(held) if laws else []):
            if event.label in labels:
                raise VisualizationError(f"an event is labelled {event.label!r}, as a "
                                         "contact's own event is: give it another name=")
            mine.append({"label": event.label, "kind": kind, "contact": k,
                         "direction": int(event.direction or 0)})
            exprs.append(plain_of(event.expr))
        mode_events.append(mine)
        parts.append(js_function(f"events_{i}", "t, x, p, r, out",
                                 [f"out[{j}]" for j in range(len(exprs))], exprs, names, "g")
                     if exprs else f"function events_{i}(t, x, p, r, out) {{}}\n")
        functions.append(f"events_{i}")
    parts.append(js_function("quantities", "t, x, p, r, out",
                             [f"out[{j}]" for j in range(len(quantities))], quantities, names,
                             "q") if quantities
                 else "function quantities(t, x, p, r, out) {}\n")
    parts.append(f"const hybrid = {{models: [{', '.join(models)}], "
                 f"events: [{', '.join(functions)}], quantities}};\n")
    spec = {"modes": mode_index, "modeEvents": mode_events, "resets": resets,
            "contacts": [{"name": law.name, "tangents": law.tangents is not None,
                          "restitution": _slot(law.impact.restitution, eom),
                          "friction": _slot(law.impact.friction, eom)} for law in laws],
            "nQuantities": len(quantities), "nQ": len(eom.coordinates),
            "nU": len(eom.speeds), "restHeight": modes.rest_height,
            "speedTolerance": modes.speed_tolerance, "gapTolerance": modes.gap_tolerance,
            "layout": _layout(modes) if laws else [], "coneTolerance": CONE_TOLERANCE,
            "flightSteps": FLIGHT_STEPS}
    return "".join(parts), spec


def _layout(modes: Any) -> list[dict]:
    """Where each contact's quantities are in ``ContactModes.quantities()``, as its own
    ``_split`` reads them: ``{name: index}`` for a number, ``{name: [start, stop]}`` for a
    vector (the page reads them so, not by a stride of its own)."""
    n = len(modes.quantities())
    layout = []
    for part in modes._split(np.arange(n, dtype=float)):
        entry: dict = {}
        for name, value in part.items():
            if np.ndim(value) == 0:
                entry[name] = int(value)
            else:
                index = [int(v) for v in value]
                entry[name] = [index[0], index[-1] + 1] if index else [0, 0]
        layout.append(entry)
    return layout


def _slot(value: Any, eom: Any) -> int | None:
    """The index in ``p`` of a contact's number given as a constant symbol (the page checks
    its slider's value), else None."""
    constants = list(eom.constants)
    return constants.index(value) if value in constants else None


def contact_ranges(system: Any) -> dict:
    """``{symbol: (min, max)}``: the slider ranges a contact's constants must keep.

    A restitution that is a constant symbol stays in [0, 1], a friction in
    [0, ...) (the values :meth:`multibody.contact.Impact.check_numbers` takes).

    Examples
    --------
    >>> from multibody.models import bouncing_ball
    >>> sorted((str(s), r) for s, r in contact_ranges(bouncing_ball()).items())
    [('e', (0.0, 1.0)), ('mu', (0.0, inf))]
    """
    ranges: dict = {}
    for contact in getattr(system, "_contacts", None) or []:
        if isinstance(contact.restitution, sm.Symbol):
            ranges[contact.restitution] = (0.0, 1.0)
        if isinstance(contact.friction, sm.Symbol):
            ranges[contact.friction] = (0.0, float("inf"))
    return ranges
