"""Runs that jump: events with resets and contacts, integrated segment by segment.

A run with events that reset the state (``Event(..., reset={...})``) or
with ``sys.contacts`` is a sequence of smooth segments. Each segment is an
ordinary run of the engine (the compiled loop, or SciPy's steps), with the
resetting events terminal: it stops at the earliest one that fires in a
step (several in one step come in time order, the others are found again
from the new state). The state there is reset (the user's expressions, or
the contacts' impulses: :class:`multibody.contact.modes.ContactModes`), and
the next segment starts from it with a new first step and its own dense
output: the output times up to the event come from the segment before it,
those after from the segment after (nothing interpolated across a jump).
A resting contact changes the equations (its force joins them), so each
mode has its own engine, built once.

The reset maps and the contacts' impulse maps are SymPy expressions compiled
beside the engine (:func:`multibody.integrators.simulation.trajectory_functions`).
"""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Callable
from typing import Any

import numpy as np

from ..codegen import Engine, build_engine
from ..errors import InputError, IntegrationError
from ..events import Event, EventRun, expression_templates
from ..inputs import InputPlan
from .options import IntegrationOptions
from .run import run as run_engine
from .stats import IntegrationStats

__all__ = ["HybridEvents", "HybridModel", "check_contact_numbers", "integrate_hybrid"]

System = Any

#: Segments allowed in one run (each event that resets starts one).
MAX_SEGMENTS = 1_000_000
#: Consecutive segments that may end without the time moving on before the run stops.
MAX_STALLED = 1_000
#: User resets coming ever closer, in a run that then fails, that are called Zeno.
ZENO_RESETS = 10
#: Steps per bounce at least: a contact leaving its surface keeps the segment's steps
#: below this fraction of its flight (ContactModes.flight), so the events' samples see it.
FLIGHT_STEPS = 4
#: A friction cone ``mu λ_n - |λ_t|`` below minus this does not hold (rounding holds).
CONE_TOLERANCE = 1e-10


class HybridEvents:
    """What a hybrid run found: ``sys.results.events`` and the terminal stop, if any.

    Has the two things :func:`multibody.integrators.simulation.trajectory`
    asks of an :class:`~multibody.events.EventRun`, and the ``jumps``:
    ``(t, state before, state after)`` wherever a reset changed the state.
    """

    def __init__(self, states: tuple) -> None:
        self.states = states
        self.rows: list[tuple] = []
        self.stopped: tuple[str, float] | None = None
        self.jumps: list[tuple[float, np.ndarray, np.ndarray]] = []

    def add(self, label: str, t: float, x: np.ndarray, contact: str = "",
            impulse: float = np.nan) -> None:
        self.rows.append((label, float(t), np.array(x, dtype=float), contact, float(impulse)))

    def to_dataframe(self) -> Any:
        """Columns ``event``, ``t``, one per state (just before), ``contact``, ``impulse``."""
        import pandas as pd

        from ..equations import symbol_name

        names = [symbol_name(s) for s in self.states]
        rows = [[label, t, *x, contact, impulse]
                for label, t, x, contact, impulse in self.rows]
        frame = pd.DataFrame(rows, columns=["event", "t", *names, "contact", "impulse"])
        if not rows:
            frame = frame.astype({"t": float, **dict.fromkeys(names, float),
                                  "impulse": float})
        return frame


def needs_hybrid(system: System, events: list[Event]) -> bool:
    """Whether a run has jumps: an event with a reset, or contacts."""
    return bool(getattr(system, "_contacts", None)) or any(e.resets for e in events)


def integrate_hybrid(system: System, times: np.ndarray, x0: np.ndarray, p: np.ndarray,
                     plan: InputPlan, engine: Engine, options: IntegrationOptions,
                     events: list[Event], stats: list,
                     trajectory_functions: Callable[..., Any]
                     ) -> tuple[np.ndarray, HybridEvents]:
    """The states at ``times`` of a run with resets and contacts, and what it found.

    ``trajectory_functions(system, engine, plan, templates, parameters)``
    compiles expressions beside an engine
    (:func:`multibody.integrators.simulation.trajectory_functions`).

    Raises
    ------
    InputError
        A contact the method cannot take, or a contact's numbers out of range.
    IntegrationError
        A segment failed, or events fire forever without the time moving on.
    """
    check_contact_numbers(system, engine.equations, p)
    model = HybridModel(system, plan, engine, options, events, trajectory_functions)
    return model.run(times, x0, p, stats)


class HybridModel:
    """What every run of one system with resets and contacts shares, built once.

    The contacts' modes, an engine per mode, the compiled event functions
    and jump maps: compiled the first time a run needs them (under a lock,
    so the runs of a sweep can go on in threads), shared by every run after.
    Each :meth:`run` brings its own constants ``p`` and initial state.

    Parameters
    ----------
    system : multibody.System
    plan : InputPlan
    engine : Engine
        The free engine (no contact held).
    options : IntegrationOptions
    events : list of Event
        The user's events (prepared: :func:`multibody.events.prepare_events`).
    trajectory_functions : callable
        As for :func:`integrate_hybrid`.
    """

    def __init__(self, system: System, plan: InputPlan, engine: Engine,
                 options: IntegrationOptions, events: list[Event],
                 trajectory_functions: Callable[..., Any]) -> None:
        self.system, self.plan, self.engine, self.options = system, plan, engine, options
        self.events = list(events)
        #: The state symbols of the events' records (the System's order).
        self.found_states = tuple(system.equations.states)
        self._trajectory_functions = trajectory_functions
        equations = engine.equations
        self.modes = _contact_modes(system, equations, options)
        self._lock = threading.RLock()
        # Everything a jump evaluates, compiled once beside the free engine.
        state_index = {s: i for i, s in enumerate(equations.states)}
        quantities = list(self.modes.quantities()) if self.modes is not None else []
        self.reset_at: dict[str, tuple[int, list[int]]] = {}
        for event in (e for e in events if e.resets):
            assert event.reset is not None
            self.reset_at[event.label] = (len(quantities),
                                          [state_index[s] for s, _ in event.reset])
            quantities += [value for _, value in event.reset]
        self._jump_functions = None
        if quantities:
            # Compiled as they are (their numbers not taken out as parameters: these
            # expressions are the model's, and walking them as trees would take long).
            self._jump_functions = trajectory_functions(system, engine, plan, quantities, [])
        self._engines: dict[frozenset, Engine] = {frozenset(): engine}
        self._setups: dict[frozenset, tuple[list[Event], Any, np.ndarray]] = {}
        self._user_labels = {e.label for e in events}
        self.contact_events: dict[str, tuple[str, int]] = {}  # label -> (meaning, contact)

    def evaluate(self, t: float, x: np.ndarray, p: np.ndarray) -> np.ndarray:
        """The contacts' quantities and the resets' values at ``(t, x)``, constants ``p``."""
        assert self._jump_functions is not None
        return self._jump_functions.events(t, x, p, self.plan.values(x, t), _NO_C)

    def check_start(self, t: float, x: np.ndarray, p: np.ndarray) -> None:
        """InputError if a contact starts inside (its gap below the tolerance)."""
        if self.modes is not None:
            self.modes.check_start(self.evaluate(t, x, p))

    def engine_of(self, held: frozenset) -> Engine:
        """The engine of the mode that holds ``held`` (built once)."""
        engine = self._engines.get(held)
        if engine is not None:
            return engine
        with self._lock:
            if held not in self._engines:
                assert self.modes is not None
                system, plan, equations = self.system, self.plan, self.engine.equations
                key = ("held", system._backend, equations.extra_constants,
                       frozenset(plan.expressions.items()), tuple(sorted(held)))
                if key not in system._engines:
                    system._engines[key] = build_engine(self.modes.held_equations(held),
                                                        plan.expressions, system._backend)
                self._engines[held] = system._engines[key]
            return self._engines[held]

    def event_setup(self, held: frozenset) -> tuple[list[Event], Any, np.ndarray]:
        """The events of a mode, their compiled functions and numbers (built once)."""
        setup = self._setups.get(held)
        if setup is not None:
            return setup
        with self._lock:
            if held not in self._setups:
                # Resetting events end a segment; the others are as the user gave them.
                mine = [dataclasses.replace(e, terminal=True) if e.resets else e
                        for e in self.events]
                templates, values = expression_templates(mine)
                if self.modes is not None:
                    for event, kind, k in self.modes.events(held):
                        if event.label in self._user_labels:
                            raise InputError(f"an event is labelled {event.label!r}, as a "
                                             "contact's own event is: give it another name=")
                        self.contact_events[event.label] = (kind, k)
                        mine.append(event)
                        templates.append(event.expr)   # as it is (see the jump's functions)
                functions = self._trajectory_functions(self.system, self.engine_of(held),
                                                       self.plan, templates, list(values))
                self._setups[held] = (mine, functions,
                                      np.array(list(values.values()), dtype=float))
            return self._setups[held]

    def run(self, times: np.ndarray, x0: np.ndarray, p: np.ndarray, stats: list,
            control: Any = None, found: HybridEvents | None = None
            ) -> tuple[np.ndarray, HybridEvents]:
        """One run: the states at ``times`` (fewer rows after a terminal event), what it found.

        ``control`` (a :class:`~multibody.integrators.c_runtime.RunControl`)
        lets another thread stop the run's compiled segments. What the run
        finds goes into ``found`` if given (so it is there when it fails).
        """
        equations, modes, plan, options = self.engine.equations, self.modes, self.plan, \
            self.options
        n_x, n_q = len(equations.states), len(equations.coordinates)
        if found is None:
            found = HybridEvents(self.found_states)
        current = [float(times[0])]

        last: list = [None, None]

        def evaluate(t: float, x: np.ndarray) -> np.ndarray:
            # A jump asks again at the same state (to settle, for the acceleration).
            key = (t, x.tobytes())
            if last[0] != key:
                last[0], last[1] = key, self.evaluate(t, x, p)
            return last[1]

        def acceleration(held: frozenset, x: np.ndarray) -> np.ndarray:
            t_now = current[0]
            return self.engine_of(held).rhs(t_now, x, p, plan.values(x, t_now))[n_q:]

        def slipping(held: frozenset, x: np.ndarray) -> list[int]:
            """The sticking contacts whose friction cannot hold them at ``x`` (cone < 0)."""
            mine, functions, c = self.event_setup(held)
            at = [(i, self.contact_events[e.label][1]) for i, e in enumerate(mine)
                  if self.contact_events.get(e.label, ("", -1))[0] == "slip"]
            if not at:
                return []
            t_now = current[0]
            values = functions.events(t_now, x, p, plan.values(x, t_now), c)
            return [k for i, k in at if values[i] < -CONE_TOLERANCE]

        def settle(held: frozenset, t: float, x: np.ndarray,
                   released: frozenset) -> tuple[frozenset, np.ndarray]:
            """Impulses and switches at ``(t, x)``, then sticking that cannot hold slides."""
            assert modes is not None
            held, x = _jump(modes, found, held, t, x, evaluate, acceleration, released)
            for _ in range(len(modes.laws)):
                slips = slipping(held, x)
                if not slips:
                    break
                for k in slips:
                    found.add("slip", t, x, modes.laws[k].name, 0.0)
                    held = (held - {k}) | {-k - 1}
            return held, x

        out = np.empty((len(times), n_x))
        t, x = float(times[0]), np.array(x0, dtype=float)
        held: frozenset = frozenset()
        if modes is not None:
            modes.check_start(evaluate(t, x))
            held, x = settle(held, t, x, frozenset())
        out[0] = x
        done = 1                    # outputs written
        segments, stalled = 0, 0
        resets: list[tuple[str, float]] = []        # (label, t) of the user's resets
        while done < len(times):
            segments += 1
            if segments > MAX_SEGMENTS:
                raise IntegrationError(f"more than {MAX_SEGMENTS} events reset the state",
                                       t, times[:done].copy(), out[:done].copy())
            mine, functions, c = self.event_setup(held)
            run = EventRun(mine, functions, c, tuple(equations.states))
            segment_times = np.concatenate(([t], times[done:]))
            segment_options = options
            if modes is not None:
                # A bounce shorter than a quarter of the first step would be stepped over.
                flight = modes.flight(held, x, lambda y, t=t: evaluate(t, y), acceleration)
                if flight / FLIGHT_STEPS < options.max_step:
                    segment_options = dataclasses.replace(options,
                                                          max_step=flight / FLIGHT_STEPS)
            try:
                states = run_engine(self.engine_of(held), segment_times, x, p, plan,
                                    segment_options, events=run, stats=stats, control=control)
            except IntegrationError as error:
                if error.times is not None and error.states is not None \
                        and len(error.times) > 1:
                    k = len(error.times) - 1
                    out[done:done + k] = error.states[1:]
                    done += k
                raise IntegrationError(error.message + _zeno_note(resets), error.time,
                                       times[:done].copy(), out[:done].copy()) from None
            written = len(states) - 1
            out[done:done + written] = states[1:]
            done += written
            for which, t_event, x_event in run.records:
                if not run.terminal[which]:
                    found.add(run.events[which].label, t_event, x_event)
            if run.stopped is None:
                break
            label, t_stop = run.stopped
            which = next(i for i, e in enumerate(run.events) if e.label == label)
            x_stop = next(xe for i, te, xe in run.records if i == which and te == t_stop)
            stalled = stalled + 1 if t_stop <= t else 0
            if stalled > MAX_STALLED:
                raise IntegrationError(
                    f"the event {label!r} fires again and again without the time moving on"
                    + _zeno_note(resets), t_stop, times[:done].copy(), out[:done].copy())
            t, x = t_stop, np.array(x_stop, dtype=float)
            current[0] = t
            event = run.events[which]
            if label in self.reset_at:
                found.add(label, t, x)
                resets.append((label, t))
                start, slots = self.reset_at[label]
                new = evaluate(t, x)[start:start + len(slots)]
                x = x.copy()
                x[slots] = new
                if not np.all(np.isfinite(x)):
                    raise IntegrationError(f"the reset of the event {label!r} gave a "
                                           f"non-finite state {x.tolist()}", t,
                                           times[:done].copy(), out[:done].copy())
            elif event.terminal and label not in self.contact_events:
                found.add(label, t, x)
                found.stopped = (label, t)
                return out[:done].copy(), found
            released: frozenset = frozenset()
            if modes is not None:
                kind, k = self.contact_events.get(label, ("", -1))
                if kind == "release":
                    found.add("release", t, x, modes.laws[k].name, 0.0)
                    held, released = held - {k, -k - 1}, frozenset({k})
                elif kind == "slip":
                    # Sticking no more: it slides on, its friction against the slip.
                    found.add("slip", t, x, modes.laws[k].name, 0.0)
                    held = (held - {k}) | {-k - 1}
                elif kind == "stick":
                    # The slip stopped where the friction holds it: it sticks from here.
                    found.add("stick", t, x, modes.laws[k].name, 0.0)
                    held = (held - {-k - 1}) | {k}
                    x = modes.stick(k, x, lambda y, t=t: evaluate(t, y))
                held, x = settle(held, t, x, released)
            if not np.array_equal(x, x_stop):
                found.jumps.append((t, np.array(x_stop, dtype=float), x.copy()))
            if done < len(times) and times[done] <= t:   # an output time at the event itself
                out[done] = x
                done += 1
        return out[:done].copy(), found


#: The jump maps take no numbers of their own (compiled as they are).
_NO_C = np.zeros(0)


def _zeno_note(resets: list[tuple[str, float]]) -> str:
    """What to say of a run that failed after resets coming ever closer (Zeno), or ''.

    The last :data:`ZENO_RESETS` resets of one event, their gaps shrinking by a
    ratio ``r`` each time, accumulate at ``t + gap r / (1 - r)``.
    """
    if len(resets) < ZENO_RESETS:
        return ""
    label = resets[-1][0]
    times = [t for name, t in resets[-ZENO_RESETS:] if name == label]
    gaps = np.diff(times)
    if len(gaps) < ZENO_RESETS - 1 or not np.all(gaps > 0) or not np.all(np.diff(gaps) < 0):
        return ""
    ratio = float(gaps[-1] / gaps[-2])
    limit = times[-1] + gaps[-1] * ratio / (1.0 - ratio)
    return (f"; this came after {len(resets)} resets of the event {label!r}, each gap "
            f"{ratio:.3g} times "
            f"the one before (the last {gaps[-1]:.3g} s): they accumulate at t = {limit:.9g} "
            "(Zeno), which a reset cannot pass. Stop there with a terminal event, end "
            "sys.times before it, or model the contact with multibody.contact.Impact, "
            "which rests at such a point")


def _jump(modes: Any, found: HybridEvents, held: frozenset, t: float, x: np.ndarray,
          evaluate: Callable[[float, np.ndarray], np.ndarray],
          acceleration: Callable[[frozenset, np.ndarray], np.ndarray],
          released: frozenset) -> tuple[frozenset, np.ndarray]:
    held, x, rows = modes.resolve(held, t, x, lambda y: evaluate(t, y), acceleration,
                                  released)
    for row in rows:
        found.add(row.kind, row.t, row.x, row.contact, row.impulse)
    return held, x


def check_contact_numbers(system: System, equations: Any, p: np.ndarray) -> None:
    """InputError for a contact's symbol that is no constant, or a number out of range."""
    constants = dict(zip(equations.constants, p))
    for contact in getattr(system, "_contacts", None) or []:
        unknown = contact.symbols() - set(equations.constants)
        if unknown:
            raise InputError(
                f"the Impact {contact.name!r} uses {', '.join(sorted(map(str, unknown)))}, "
                "which is not a constant of the system: give it a value in sys.constants "
                "(or a number)")
        contact.check_numbers(constants)


def _contact_modes(system: System, equations: Any, options: IntegrationOptions) -> Any:
    """The contacts' :class:`~multibody.contact.modes.ContactModes` (None without contacts)."""
    contacts = list(getattr(system, "_contacts", None) or [])
    if not contacts:
        return None
    from ..contact.impact import laws_of
    from ..contact.modes import ContactModes

    laws = laws_of(system, contacts)
    atol = float(options.atol)
    # Kept with the System: a mode's held forces are solved symbolically, once (not at
    # every integrate(); for a ball that comes to rest, most of a run's time).
    key = ("contact modes", id(equations), tuple(id(law) for law in laws), atol)
    kept = system._analysis.get(key)
    if kept is None:
        kept = (equations, laws, ContactModes(laws, equations, rest_height=10.0 * atol,
                                              speed_tolerance=1e-6,
                                              gap_tolerance=100.0 * atol + 1e-12,
                                              stick_speed=100.0 * atol + 1e-12))
        system._analysis[key] = kept          # the equations and laws kept alive with their ids
    return kept[2]


def merged_stats(stats: list[IntegrationStats]) -> IntegrationStats | None:
    """One run's stats from its segments': counts added, methods in order."""
    if not stats:
        return None
    first = stats[0]
    methods: tuple = ()
    for s in stats:
        methods += tuple(m for m in s.methods if m not in methods)

    def total(name: str) -> Any:
        values = [getattr(s, name) for s in stats]
        return None if any(v is None for v in values) else sum(values)
    largest = [s.largest_step for s in stats if s.largest_step is not None]
    return dataclasses.replace(
        first, methods=methods, steps=total("steps"), rejected=total("rejected"),
        evaluations=total("evaluations"), jacobians=total("jacobians"),
        factorizations=total("factorizations"), wall_time=total("wall_time"),
        largest_step=max(largest) if largest else None)
