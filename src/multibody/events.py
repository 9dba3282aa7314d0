"""Events: times where a function of the state crosses zero, found during integration.

An :class:`Event` is a SymPy expression of the states, specified inputs,
constants and time (or a Python function ``f(x, t)``, like a specified
input). ``System.integrate(events=[...])`` finds its zero crossings: in the
compiled loop for RK45 and DOP853 (the expression compiled with the
equations, its zero located on the step's dense output), through SciPy's
steps for the other methods, with the same rules everywhere
(:mod:`multibody.integrators.events`): a crossing is a sign change between
step ends, in the direction asked for; the zero at the initial time is not
reported. The times are as accurate as the integration (the root finder
works to a few ulps of the interpolant, whose own error is the method's).
They are in ``sys.results.events``; a terminal event ends the run there.

An event with a ``reset`` (``Event(z, direction=-1, reset={w: -e * w})``)
changes the state where it fires: the state just before is replaced by the
reset's expressions of it (states not named keep their value), and the
integration starts again from there (a new first step, no interpolation
across the jump: :mod:`multibody.integrators.hybrid`). Several events in one
step fire in time order, the earliest first; the rest is integrated again
from its new state, so no later crossing is lost.

A relation means the crossing it names, exactly: ``Event(x > 0.5)`` (or
``>=``) is ``Event(x - 0.5, direction=1)``, the crossing into the region;
``x < 0.5`` (``<=``) is ``Event(x - 0.5, direction=-1)``; ``Eq(x, 0.5)``
is ``Event(x - 0.5)``, the zeros of ``x - 0.5`` in the direction given
(default both). A relation keeps its text as the event's label.

Examples
--------
>>> import numpy as np
>>> from multibody.models import mass_spring_damper
>>> sys = mass_spring_damper(k=1.0)                 # x'' = -x, x(0) = 1: x = cos t
>>> x = sys.states[0]
>>> _ = sys.integrate(events=[Event(x, direction=-1, name='down')])
>>> sys.results.events['t'].round(6).tolist()       # pi/2 and 5 pi/2
[1.570796, 7.853982]
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import sympy as sm

from .equations import EquationsOfMotion, symbol_name
from .errors import InputError, IntegrationError
from .inputs import parametrize

if TYPE_CHECKING:
    import pandas as pd

    from .codegen.functions import TrajectoryFunctions

__all__ = ["Event", "EventRun", "prepare_events"]

#: An event given as a function: ``f(x, t) -> float`` of the state vector and time.
EventFunction = Callable[[np.ndarray, float], float]


@dataclass(frozen=True)
class Event:
    """A function whose zero crossings are located during integration.

    Parameters
    ----------
    expr : sympy.Expr or callable
        A SymPy expression of the states, specified inputs, constants and time
        (compiled with the equations), or a function ``f(x, t) -> float`` of
        the state vector and time (called from the loop).
    terminal : bool, default False
        Stop the integration at the first crossing.
    direction : {0, 1, -1}, optional
        Report crossings where the function increases (1), decreases (-1),
        or both (0, the default). For an inequality it is implied (``>``:
        1, ``<``: -1); one given must agree.
    name : str, optional
        How ``results.events`` calls it; default the expression (or the
        function's name).
    reset : dict, optional
        ``{state: expression}``: where the event fires, each state named is
        set to its expression of the state just before (and the constants,
        inputs and time); the integration restarts from there. Kept as a
        tuple of ``(state, expression)`` pairs.

    Examples
    --------
    On the mass on a spring, ``x = cos 2t`` and ``v = -2 sin 2t``: ``x`` falls through 0
    at pi/4, and ``v`` rises through 1 at 7 pi/12, where the terminal event ends the run.

    >>> import numpy as np
    >>> from multibody import Event
    >>> from multibody.models import mass_spring_damper
    >>> sys = mass_spring_damper()
    >>> x, v = sys.states
    >>> _ = sys.integrate(events=[Event(x, direction=-1, name='through 0'),
    ...                           Event(v > 1.0, terminal=True)])
    >>> list(sys.results.events['event'])
    ['through 0', 'v(t) > 1.0']
    >>> bool(np.allclose(sys.results.events['t'], [np.pi / 4, 7 * np.pi / 12]))
    True

    A reset sets states where the event fires (a bounce: the speed reversed and halved):

    >>> import sympy.physics.mechanics as me
    >>> z, w = me.dynamicsymbols('z w')
    >>> Event(z, direction=-1, reset={w: -0.5 * w}).reset
    ((w(t), -0.5*w(t)),)
    """

    expr: sm.Basic | EventFunction
    terminal: bool = False
    direction: int | None = None
    name: str | None = None
    reset: Mapping | tuple | None = None
    #: The relation given (``x > 0.5``), if one was: the default label.
    relation: str | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.direction is not None and (self.direction not in (0, 1, -1)
                                           or isinstance(self.direction, bool)):
            raise InputError(f"an Event's direction must be 0, 1 or -1, not {self.direction!r}")
        if not isinstance(self.terminal, (bool, np.bool_)):
            raise InputError(f"an Event's terminal must be True or False, not {self.terminal!r}")
        if self.name is not None and not isinstance(self.name, str):
            raise InputError(f"an Event's name must be a string, not {self.name!r}")
        if not (callable(self.expr) and not isinstance(self.expr, sm.Basic)):
            try:
                expr = sm.sympify(self.expr)
            except (sm.SympifyError, TypeError) as error:
                raise InputError(f"an Event needs a SymPy expression or a function f(x, t), "
                                 f"not {self.expr!r}") from error
            if isinstance(expr, sm.logic.boolalg.Boolean):
                expr = self._from_relation(expr)
            object.__setattr__(self, "expr", expr)
        if self.direction is None:
            object.__setattr__(self, "direction", 0)
        if self.reset is not None:
            object.__setattr__(self, "reset", _reset_pairs(self.reset))

    def _from_relation(self, relation: sm.Rel) -> sm.Expr:
        """The function whose zero crossings ``relation`` names; sets the direction it implies.

        A relation as an event function would be a 0/1 step, whose "crossings"
        the root finder places anywhere: it is turned into ``lhs - rhs``.
        """
        implied = {sm.StrictGreaterThan: 1, sm.GreaterThan: 1, sm.StrictLessThan: -1,
                   sm.LessThan: -1, sm.Equality: None}
        kind = type(relation)
        if kind not in implied:
            raise InputError(
                f"an Event needs a function whose zero crossings are the events, not "
                f"{relation}: write Event(lhs - rhs) for where lhs = rhs (direction=1 for "
                "lhs rising through rhs, -1 falling), or Event(lhs > rhs) for the "
                "crossing into lhs > rhs")
        function = relation.lhs - relation.rhs
        direction = implied[kind]
        if direction is not None:
            if self.direction is not None and self.direction != direction:
                raise InputError(
                    f"Event({relation}, direction={self.direction}): {relation} means the "
                    f"crossing into it, Event({function}, direction={direction}); for "
                    f"crossings in direction {self.direction} write "
                    f"Event({function}, direction={self.direction})")
            object.__setattr__(self, "direction", direction)
        object.__setattr__(self, "relation", str(relation))
        return function

    @property
    def resets(self) -> bool:
        """Whether the event changes the state where it fires.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> x, v = me.dynamicsymbols('x v')
        >>> Event(x, reset={v: -v}).resets, Event(x).resets
        (True, False)
        """
        return self.reset is not None

    @property
    def is_expression(self) -> bool:
        """Whether the function is a SymPy expression (compiled), not a callable.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> Event(me.dynamicsymbols('x')).is_expression
        True
        """
        return isinstance(self.expr, sm.Basic)

    @property
    def label(self) -> str:
        """The event's name in the results: its ``name``, else its relation or function.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> x = me.dynamicsymbols('x')
        >>> Event(x < 0).label, Event(x, name='crossing').label
        ('x(t) < 0', 'crossing')
        """
        if self.name is not None:
            return self.name
        if self.relation is not None:
            return self.relation
        if self.is_expression:
            return str(self.expr)
        return getattr(self.expr, "__name__", "event")


def _reset_pairs(reset: Mapping | tuple) -> tuple:
    """``reset`` as ``((state, expression), ...)``, each expression a SymPy one."""
    items = reset.items() if isinstance(reset, Mapping) else reset
    pairs = []
    try:
        for key, value in items:
            pairs.append((key, sm.sympify(value)))
    except (TypeError, ValueError, sm.SympifyError) as error:
        raise InputError(f"an Event's reset must be a dict {{state: expression}}, not "
                         f"{reset!r}") from error
    return tuple(pairs)


def prepare_events(events: Event | Iterable[Event] | None, equations: EquationsOfMotion,
                   constants: tuple) -> list[Event]:
    """The user's ``events``, checked against the system's symbols before any work.

    Raises
    ------
    InputError
        For something that is not an Event, two events with the same label, an
        expression with a symbol or a function of time the system does not
        have, or a time derivative.
    """
    if events is None:
        return []
    if isinstance(events, Event):
        events = [events]
    events = list(events)
    allowed = set(equations.states) | set(equations.specifieds) | set(constants)
    allowed.add(equations.time)
    from sympy.core.function import AppliedUndef

    labels: set[str] = set()
    for event in events:
        if not isinstance(event, Event):
            raise InputError(f"events must be multibody.Event objects, not {event!r}")
        if event.label in labels:      # results.events would not say which one fired
            raise InputError(
                f"two events are labelled {event.label!r}: give each its own name= so "
                "that sys.results.events tells them apart")
        labels.add(event.label)
        if event.reset is not None:
            _check_reset(event, equations, allowed)
        expr = event.expr
        if not isinstance(expr, sm.Basic):     # a function f(x, t): checked when first called
            continue
        derivatives = expr.atoms(sm.Derivative) - set(equations.states)
        if derivatives:
            raise InputError(
                f"the event {event.label!r} contains {', '.join(map(str, derivatives))}: an "
                "event may use the states, specified inputs, constants and time, not their "
                "derivatives")
        unknown = (expr.free_symbols | expr.atoms(AppliedUndef)) - allowed
        if unknown:
            raise InputError(
                f"the event {event.label!r} uses {', '.join(sorted(map(str, unknown)))}, "
                "which the system does not have: an event may use its states, specified "
                "inputs, constants (sys.constants_symbols) and the time "
                f"{equations.time} (a threshold can be a number)")
    return events


def _check_reset(event: Event, equations: EquationsOfMotion, allowed: set) -> None:
    """A reset names states only, each once, with expressions of what an event may use."""
    from sympy.core.function import AppliedUndef

    states = set(equations.states)
    seen: set = set()
    assert event.reset is not None
    for key, value in event.reset:
        if key not in states:
            raise InputError(
                f"the reset of the event {event.label!r} names {key}, which is not a state "
                f"of the system: a reset sets states ({', '.join(map(str, equations.states))})")
        if key in seen:
            raise InputError(f"the reset of the event {event.label!r} names {key} twice")
        seen.add(key)
        unknown = ((value.free_symbols | value.atoms(AppliedUndef)) - allowed) \
            | (value.atoms(sm.Derivative) - states)
        if unknown:
            bad = sorted(map(str, unknown))
            have = ", ".join(sorted(str(c) for c in allowed if isinstance(c, sm.Symbol)
                                    and c != equations.time and c not in states))
            raise InputError(
                f"the reset of the event {event.label!r} sets {key} to {value}, which uses "
                f"{', '.join(bad)}: a reset may use the states, specified inputs, the "
                f"system's constants ({have or 'none'}) and the time {equations.time}; "
                "write a coefficient the equations do not have as a number "
                f"(reset={{{key}: -0.5*{key}}}: numbers in events are parameters, a new "
                "one recompiles nothing)")


class EventRun:
    """The events of one ``integrate()``: how to evaluate them and what was found.

    Parameters
    ----------
    events : list of Event
    functions : multibody.codegen.functions.TrajectoryFunctions or None
        The compiled (or NumPy) event expressions, in the order of the
        expression events among ``events``.
    parameters : numpy.ndarray
        The values of the numbers taken out of the expressions (``c``).
    states : tuple
        The state symbols (the columns of the records).
    """

    def __init__(self, events: list[Event], functions: TrajectoryFunctions | None,
                 parameters: np.ndarray, states: tuple) -> None:
        self.events = events
        self.functions = functions
        self.c = np.ascontiguousarray(np.append(parameters, 0.0), dtype=float)
        self.states = states
        self.direction = np.array([e.direction for e in events], dtype=np.intc)
        self.terminal = np.array([bool(e.terminal) for e in events], dtype=np.intc)
        self._compiled = [i for i, e in enumerate(events) if e.is_expression]
        self._callables = [i for i, e in enumerate(events) if not e.is_expression]
        self.records: list[tuple[int, float, np.ndarray]] = []
        self.stopped: tuple[str, float] | None = None
        self._p: np.ndarray | None = None
        self._r: np.ndarray | None = None
        self._fill: Callable[[float, np.ndarray], None] | None = None
        self._keep: list = []     # the ctypes objects the C loop points to, kept alive

    @property
    def n(self) -> int:
        return len(self.events)

    def bind(self, p: np.ndarray, r: np.ndarray,
             fill: Callable[[float, np.ndarray], None] | None = None) -> None:
        """Evaluate with constants ``p`` and the engine's input array ``r``.

        ``fill(t, x)``, where some inputs are callbacks, refreshes ``r`` first
        (the SciPy path; the C loop does it itself).
        """
        self._p, self._r, self._fill = p, r, fill

    def values(self, t: float, x: np.ndarray) -> np.ndarray:
        """Every event function at ``(t, x)``."""
        if self._fill is not None:
            self._fill(t, np.array(x, dtype=float))
        g = np.empty(self.n)
        if self._compiled:
            assert self.functions is not None, "expression events come with their functions"
            g[self._compiled] = self.functions.events(t, x, self._p, self._r, self.c[:-1])
        for i in self._callables:
            value = self.events[i].expr(np.array(x, dtype=float), t)
            try:
                g[i] = float(value)
            except (TypeError, ValueError) as error:
                raise InputError(
                    f"the event function {self.events[i].label!r} returned {value!r} at "
                    f"t = {t:.9g}: not a number") from error
        if np.isnan(g).any():
            # No crossing can be placed in a step where a function has no value.
            names = ", ".join(repr(self.events[i].label) for i in np.flatnonzero(np.isnan(g)))
            raise IntegrationError(f"the event function {names} is NaN (not a number) here",
                                   float(t))
        return g

    def record(self, which: int, t: float, x: np.ndarray) -> None:
        """Keep one event found; a terminal one ends the run."""
        self.records.append((int(which), float(t), np.array(x, dtype=float)))
        if self.terminal[which] and self.stopped is None:
            self.stopped = (self.events[which].label, float(t))

    def check(self, t0: float, x0: np.ndarray) -> None:
        """Evaluate once at the start: a failing or non-numeric function is reported here."""
        for i in self._callables:
            event = self.events[i]
            try:
                value = event.expr(np.array(x0, dtype=float), t0)
                float(value)
            except Exception as error:
                raise InputError(
                    f"the event function {event.label!r} failed when called as f(x0, "
                    f"t0={t0:g}): {error!r} (an event function takes (x, t) and returns a "
                    "number)") from error

    # -- the compiled loop --------------------------------------------------------------

    def c_struct(self, p: np.ndarray, r: np.ndarray, raised: list[BaseException]) -> int:
        """The ``mb_events`` struct for the compiled loops (its address), with ``p`` and ``r``.

        Compiled expression events are called directly; with any Python
        function among them, one callback evaluates them all. Exceptions in
        callbacks are kept in ``raised`` (and the loop stops).
        """
        self.bind(p, r)
        n_x = len(self.states)
        state_type = ctypes.c_double * n_x
        data: ctypes.Array[ctypes.c_void_p] | None
        if not self._callables:
            assert self.functions is not None, "expression events come with their functions"
            data = (ctypes.c_void_p * 3)(_address(p), _address(r), _address(self.c))
            g_pointer = self.functions.event_pointer
        else:
            data = None
            out_type = ctypes.c_double * self.n

            def g(_data: int | None, t: float, x_address: int, g_address: int) -> int:
                try:
                    # numpy's stubs leave out ctypes arrays, which have the buffer protocol.
                    x = np.frombuffer(state_type.from_address(x_address),  # type: ignore[call-overload]
                                      dtype=float).copy()
                    out = np.frombuffer(out_type.from_address(g_address),  # type: ignore[call-overload]
                                        dtype=float)
                    out[:] = self.values(t, x)
                    return 0
                except BaseException as error:  # re-raised by the engine
                    raised.append(error)
                    return 1
            callback = _EVENT_FN(g)
            self._keep.append(callback)
            g_pointer = ctypes.cast(callback, ctypes.c_void_p).value

        def record(which: int, t: float, x_address: int) -> int:
            try:
                x = np.frombuffer(state_type.from_address(x_address),  # type: ignore[call-overload]
                                  dtype=float).copy()
                self.record(which, t, x)
                return 0
            except BaseException as error:  # re-raised by the engine
                raised.append(error)
                return 1
        record_callback = _RECORD_FN(record)
        struct = _EventStruct(self.n, g_pointer, ctypes.cast(data, ctypes.c_void_p).value
                              if data is not None else None,
                              _address(self.direction), _address(self.terminal),
                              ctypes.cast(record_callback, ctypes.c_void_p).value)
        self._keep += [data, record_callback, struct]
        return ctypes.addressof(struct)

    def to_dataframe(self) -> pd.DataFrame:
        """The events found: columns ``event``, ``t`` and one per state."""
        import pandas as pd

        names = [symbol_name(s) for s in self.states]
        rows = [[self.events[i].label, t, *x] for i, t, x in self.records]
        frame = pd.DataFrame(rows, columns=["event", "t", *names])
        if not rows:
            frame = frame.astype({"t": float, **dict.fromkeys(names, float)})
        return frame


def expression_templates(events: list[Event]) -> tuple[list, dict]:
    """The expression events with their numbers taken out, and those numbers.

    Returns
    -------
    templates : list of sympy.Expr
    values : dict
        ``{parameter symbol: float}`` in the order the templates use them.
    """
    templates, values = [], {}
    for i, event in enumerate(events):
        if event.is_expression:
            template, numbers = parametrize(event.expr, f"e{i}")
            templates.append(template)
            values.update(numbers)
    return templates, values


def _address(array: np.ndarray) -> int:
    return array.__array_interface__["data"][0]


_EVENT_FN = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_void_p,
                             ctypes.c_void_p)
_RECORD_FN = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_int, ctypes.c_double, ctypes.c_void_p)


class _EventStruct(ctypes.Structure):
    # Mirrors mb_events in integrators/loop.c.
    _fields_ = [("n", ctypes.c_int), ("g", ctypes.c_void_p), ("data", ctypes.c_void_p),
                ("direction", ctypes.c_void_p), ("terminal", ctypes.c_void_p),
                ("record", ctypes.c_void_p)]
