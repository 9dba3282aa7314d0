"""The motion a scene shows: a system simulated (and cached until its inputs change), or
trajectories given, with the checks of each.

A :class:`Motion` holds either a :class:`multibody.System` or the ``times``,
``states_symbols`` and ``states_trajectories`` given, and the constants only
the drawing uses; :meth:`Motion.trajectory` integrates the system the first
time and again only when its constants, initial conditions, specifieds or
times changed (numbers, arrays and SymPy compared by value, any other object
by identity).

Examples
--------
>>> import numpy as np, sympy.physics.mechanics as me
>>> q = me.dynamicsymbols('q')
>>> motion = Motion(lambda: None)
>>> motion.times, motion.states_symbols = np.linspace(0, 1, 3), [q]
>>> motion.states_trajectories = np.zeros((3, 1))
>>> motion.trajectory()[0]
array([0. , 0.5, 1. ])
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Iterable, Mapping, Sequence
from types import MappingProxyType
from typing import Any

import numpy as np
import sympy as sm

from ..checked import real_or_nan
from ..errors import VisualizationError, VisualizationTypeError

__all__ = ["Motion"]

#: What :meth:`Motion.trajectory` returns: times, states, state symbols, constants.
Trajectory = tuple[np.ndarray, np.ndarray, list, dict]


class Motion:
    """A system, or given trajectories: what a :class:`~multibody.viz.Scene` animates.

    Parameters
    ----------
    changed : callable
        Called with no argument whenever the motion changes (a value set, or
        the system integrated again), so that what was computed from it is
        computed again.

    The properties are :class:`~multibody.viz.Scene`'s (which documents
    them); each is checked when it is set.
    """

    def __init__(self, changed: Callable[[], None]) -> None:
        self._changed = changed
        self._system: Any = None
        self._times: np.ndarray | None = None
        self._states_symbols: list | None = None
        self._states_trajectories: np.ndarray | None = None
        self._constants: dict | None = None
        self._cache_key: Any = None
        self._trajectory: Trajectory | None = None
        self._jumps: tuple = ()
        self._events: list = []

    @property
    def system(self) -> Any:
        """The System simulated, or None."""
        return self._system

    @system.setter
    def system(self, value: Any) -> None:
        if value is not None:
            for attribute in ("states", "constants", "integrate", "times"):
                if not hasattr(value, attribute):
                    raise VisualizationTypeError(f"system must be a multibody.System, "
                                                 f"not {value!r}")
            for attribute in ("times", "states_symbols", "states_trajectories"):
                if getattr(self, "_" + attribute) is not None:
                    raise VisualizationError(
                        f"the scene's {attribute} is set, so a system cannot be: a scene shows "
                        "a system or given trajectories (call clear_trajectories() first)")
            if self._constants:
                _no_shared_constants(_system_constant_symbols(value), self._constants)
        self._system = value
        self._cache_key = None
        self._changed()

    @property
    def times(self) -> np.ndarray | None:
        """The system's output times, or those given, or None."""
        return self._system.times if self._system is not None else self._times

    @times.setter
    def times(self, value: Any) -> None:
        if value is not None:
            self._not_with_a_system("times", "set system.times")
            value = _checked_times(value)
            if self._states_trajectories is not None \
                    and len(value) != self._states_trajectories.shape[0]:
                raise VisualizationError(
                    f"times has {len(value)} values but states_trajectories "
                    f"{self._states_trajectories.shape[0]} rows")
        self._times = value
        self._changed()

    @property
    def states_symbols(self) -> list | None:
        """The system's states, or those given, or None."""
        return self._system.states if self._system is not None else self._states_symbols

    @states_symbols.setter
    def states_symbols(self, value: Sequence | None) -> None:
        if value is not None:
            self._not_with_a_system("states_symbols", "the system's states are its own")
            value = list(value)
            if len(set(value)) != len(value):
                raise VisualizationError("states_symbols has a repeated symbol")
            if self._states_trajectories is not None \
                    and len(value) != self._states_trajectories.shape[1]:
                raise VisualizationError(
                    f"states_symbols has {len(value)} states but states_trajectories "
                    f"{self._states_trajectories.shape[1]} columns")
        self._states_symbols = value
        self._changed()

    @property
    def states_trajectories(self) -> np.ndarray | None:
        """The states at the output times: simulated (cached), or given."""
        if self._system is not None:
            return self.trajectory()[1]
        return self._states_trajectories

    @states_trajectories.setter
    def states_trajectories(self, value: Any) -> None:
        if value is not None:
            self._not_with_a_system("states_trajectories", "the system is simulated")
            try:
                value = np.array(value, dtype=float)
            except (TypeError, ValueError) as error:
                raise VisualizationError(f"states_trajectories must be an array of numbers, "
                                         f"not {value!r}") from error
            rows = None if self._times is None else len(self._times)
            columns = None if self._states_symbols is None else len(self._states_symbols)
            if value.ndim != 2 or rows not in (None, value.shape[0]) \
                    or columns not in (None, value.shape[1]):
                expected = (rows if rows is not None else "n",
                            columns if columns is not None else "m")
                raise VisualizationError(
                    "states_trajectories must have shape (len(times), len(states_symbols)) = "
                    f"{expected}, not {value.shape}")
            value = _read_only(value)
        self._states_trajectories = value
        self._changed()

    @property
    def constants(self) -> Mapping | None:
        """The constants the drawing uses (see :attr:`multibody.viz.Scene.constants`)."""
        if self._system is None:
            return self._constants
        if not self._constants:
            return self._system.constants
        return MappingProxyType({**self._system.constants, **self._constants})

    @constants.setter
    def constants(self, value: Mapping | None) -> None:
        if value is not None:
            value = _checked_constants(value)
            if self._system is not None:
                _no_shared_constants(_system_constant_symbols(self._system), value)
        self._constants = value
        self._changed()

    def clear(self) -> None:
        """Forget the motion (:meth:`multibody.viz.Scene.clear_trajectories`)."""
        self._system = self._times = self._constants = None
        self._states_symbols = self._states_trajectories = None
        self._cache_key = None
        self._changed()

    @property
    def events(self) -> list:
        """The events the system is integrated with (:class:`multibody.Event`), a list."""
        return list(self._events)

    @events.setter
    def events(self, value: Any) -> None:
        from ...events import Event

        if value is None:
            value = []
        elif isinstance(value, Event):
            value = [value]
        try:
            value = list(value)
        except TypeError:
            raise VisualizationTypeError(f"events must be a list of multibody.Event, not "
                                         f"{value!r}") from None
        for event in value:
            if not isinstance(event, Event):
                raise VisualizationTypeError(f"events must be multibody.Event objects, not "
                                             f"{event!r}")
        self._events = value
        self._cache_key = None
        self._changed()

    def _not_with_a_system(self, attribute: str, hint: str) -> None:
        if self._system is not None:
            raise VisualizationError(
                f"the scene shows a system, so its {attribute} cannot be set ({hint}; or set "
                "scene.system = None first)")

    def invalidate(self) -> None:
        """Simulate again when next asked (:meth:`multibody.viz.Scene.invalidate`)."""
        self._cache_key = None
        self._changed()

    def require(self) -> None:
        """A VisualizationError unless there is a motion to show (a system, or all three arrays)."""
        if self._system is None:
            missing = [a for a in ("times", "states_symbols", "states_trajectories")
                       if getattr(self, "_" + a) is None]
            if missing:
                raise VisualizationError(
                    "the scene has no motion to show: give system=, or times=, "
                    f"states_symbols= and states_trajectories= ({', '.join(missing)} missing)")

    def trajectory(self) -> Trajectory:
        """``(times, states, state_symbols, constants)``: :meth:`multibody.viz.Scene.trajectory`."""
        self.require()
        drawing = _checked_constants(self._constants or {})
        if self._system is None:
            # require() saw all three
            assert self._times is not None and self._states_trajectories is not None
            return (self._times, self._states_trajectories, list(self._states_symbols or []),
                    drawing)
        system = self._system
        key = _system_key(system)
        if self._cache_key is None or key != self._cache_key:
            _no_shared_constants(system.constants, drawing)
            # integrate() returns an array of its own (the results keep a copy): not copied again
            run = system.integrate(events=self._events) if self._events else system.integrate()
            states = _read_only(np.asarray(run, dtype=float))
            self._jumps = tuple(getattr(getattr(system, "results", None), "jumps", ()))
            # a terminal event ends the run: the output times up to it
            times = np.array(system.times, dtype=float)[:len(states)]
            self._trajectory = (_read_only(times), states,
                                list(system.states), _checked_constants(system.constants))
            self._cache_key = key
            self._changed()
        assert self._trajectory is not None          # integrated above, or before
        times, states, symbols, constants = self._trajectory
        return times, states, list(symbols), {**drawing, **constants}

    def jumps(self) -> tuple:
        """``(t, state before, state after)`` where the simulated motion jumps (resets, impacts).

        Empty for trajectories given: the page shows frames on both sides of
        each (``page_data.with_jumps``).
        """
        self.trajectory()
        return self._jumps if self._system is not None else ()

    def drawing_constants(self) -> dict:
        """``{symbol: float}`` of the constants given for the drawing only (checked)."""
        return _checked_constants(self._constants or {})

    def symbols(self) -> tuple[list | None, set | None]:
        """The states and the constant symbols the drawing may use (None: not known yet)."""
        system = self._system
        if system is not None:
            return (list(system.states),
                    _system_constant_symbols(system) | set(self._constants or {}))
        return self._states_symbols, None if self._constants is None else set(self._constants)


def _read_only(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


def _checked_constants(constants: Mapping) -> dict:
    """``{symbol: float}``, or a VisualizationError naming the value that is not a number."""
    if not isinstance(constants, Mapping):
        raise VisualizationError(f"constants must be a dict {{symbol: value}}, "
                                 f"not {constants!r}")
    out = {}
    for key, value in constants.items():
        number = real_or_nan(value)
        if not math.isfinite(number):
            raise VisualizationError(f"constants: the value of {key} must be a finite real "
                                     f"number, not {value!r}")
        out[key] = number
    return out


def _checked_times(times: Any) -> np.ndarray:
    # A copy, read-only: the scene must not change when the caller's array does.
    if np.ndim(times) == 0 and not isinstance(times, str):
        raise VisualizationTypeError(f"times must be an array of output times, not {times!r}")
    try:
        times = np.array(times, dtype=float)
    except (TypeError, ValueError) as error:
        raise VisualizationError(f"times must be an array of numbers, not {times!r}") \
            from error
    if times.ndim != 1 or times.size == 0 or not np.all(np.isfinite(times)) \
            or np.any(np.diff(times) <= 0):
        raise VisualizationError("times must be a non-empty, finite, strictly increasing 1-D "
                                 "array")
    return _read_only(times)


def _system_constant_symbols(system: Any) -> set:
    return set(getattr(system, "constants_symbols", ())) | set(system.constants)


def _no_shared_constants(system_constants: Iterable, drawing: Mapping) -> None:
    # Two values for one symbol would let the drawing and the simulation disagree.
    shared = sorted(map(str, set(system_constants) & set(drawing)))
    if shared:
        raise VisualizationError(
            f"constants= gives {', '.join(shared)}, which the system has: set "
            "system.constants instead (constants= is for symbols only the drawing uses)")


class _Same:
    """A part of a cache key equal only to the very same object.

    It holds the object, so the object cannot be garbage collected and its
    ``id`` reused by another one (which an ``id()`` in the key would mistake
    for it).
    """

    __slots__ = ("value",)

    def __init__(self, value: Any) -> None:
        self.value = value

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _Same) and other.value is self.value

    def __hash__(self) -> int:
        return id(self.value)


def _freeze(value: Any) -> Any:
    """``value`` as something compared by value (numbers, arrays, SymPy) or by identity."""
    if isinstance(value, np.generic):
        value = value.item()            # np.float32(2.5) twice is the same constant
    if isinstance(value, np.ndarray):
        return ("array", value.dtype.str, value.shape, value.tobytes())
    if isinstance(value, (numbers.Number, str)) or value is None:
        return value
    if isinstance(value, (list, tuple)):
        return tuple(_freeze(v) for v in value)
    if isinstance(value, sm.Basic):
        return ("sympy", sm.srepr(value))
    return _Same(value)                 # a callable, or anything else: the object itself


def _system_key(system: Any) -> tuple:
    """Everything an integration depends on, to tell whether to integrate again."""
    def items(mapping: Mapping) -> tuple:
        return tuple(sorted(((sm.srepr(k) if isinstance(k, sm.Basic) else repr(k)),
                             _freeze(v)) for k, v in mapping.items()))
    return (items(system.constants), items(system.initial_conditions),
            items(getattr(system, "specifieds", {})), _freeze(np.asarray(system.times)))


