"""The checks of the numbers a user gives a System: constants, initial states, inputs, times.

A :class:`multibody.System` keeps the user's dictionaries; these functions
check them against its equations, when a dictionary is assigned
(:func:`checked_dict`, :func:`checked_specifieds`, :func:`checked_times`)
and again, in place, before any work (:func:`recheck`,
:func:`check_specified_keys`). Each takes the System as its first argument
(not imported here: it imports this module) and reads its equations, its
dictionaries and the stamps of the last checks, so a dictionary nothing
was written into is not checked again.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from typing import Any, NoReturn

import numpy as np
import sympy as sm

from .codegen.ode_function import is_symbols_values
from .equations import EquationsOfMotion, symbol_name
from .errors import InputError, InputTypeError, ModelError, UnknownSymbolError
from .inputs import check_keys, expression_symbols
from .keys import SymbolDict, SymbolSet, resolve_key
from .outputs import OutputDict, output_symbols

__all__ = ["NoTimes", "SymbolsValues", "check_specified_keys", "check_symbols_values",
           "checked_dict", "checked_number", "checked_outputs", "checked_specifieds",
           "checked_times", "constants_symbols", "default_outputs", "input_constants",
           "read_only", "recheck", "require_distinct_names", "restored_specifieds",
           "unchecked"]

# ``system`` is a multibody.System throughout (typed Any: that module imports this one).
System = Any

INPUT_CONSTANT_HINT = (". A constant used only in a specified input expression (a gain) "
                       "becomes one once sys.specifieds holds that expression (one used "
                       "only in an output, once sys.outputs holds it)")


def unchecked() -> dict:
    """The System's record of its checks when nothing is checked yet (and after unpickling)."""
    return {"_checked_stamps": {}, "_input_constants_of": (None, frozenset()),
            "_constants_symbols": (False, None)}


# -- the constants of the system ---------------------------------------------------------

def input_constants(system: System) -> set:
    """Constant symbols that only the input expressions, the outputs and the contacts use."""
    outputs = getattr(system, "_outputs", None)     # (None while __init__ sets the inputs)
    contacts = getattr(system, "_contacts", None) or ()
    stamp = (system._specifieds.stamp, outputs.stamp if outputs is not None else None,
             tuple(id(c) for c in contacts))
    if system._input_constants_of[0] != stamp:
        eom = system._equations
        found = expression_symbols(system._specifieds, eom.time)
        if outputs:
            found |= output_symbols(outputs, eom.time)
        for contact in contacts:
            found |= contact.symbols()
        system._input_constants_of = (stamp, frozenset(found - set(eom.constants)))
    return set(system._input_constants_of[1])


def constants_symbols(system: System) -> SymbolSet:
    """Every constant: the equations', the input expressions' and the outputs'."""
    input_constants(system)
    if system._constants_symbols[0] != system._input_constants_of[0]:
        system._constants_symbols = (system._input_constants_of[0], SymbolSet(
            set(system._equations.constants) | system._input_constants_of[1]))
    return system._constants_symbols[1]


def _allowed(system: System, what: str) -> Iterable:
    if what == "constants":
        return constants_symbols(system)
    return system._states_set


# -- constants and initial conditions -----------------------------------------------------

def checked_dict(system: System, value: Any, what: str) -> SymbolDict:
    """A checked copy of ``value`` (never the user's dict itself).

    Raises
    ------
    UnknownSymbolError
        For a key that is not one of the system's (saying what differs
        when it only looks like one). A symbol given twice (by name and as
        itself) takes the later value.
    InputError
        For a value that is not a finite number.
    """
    if not isinstance(value, Mapping):
        raise InputError(f"{what} must be a dict, not {type(value).__name__}")
    hint = INPUT_CONSTANT_HINT if what == "constants" else ""
    checked = SymbolDict(lambda key: resolve_key(key, _allowed(system, what), what, hint))
    pending = check_items(system, checked, value.items(), what, defer=what == "constants")
    if not pending:   # else checked again, with every input expression, when used
        system._checked_stamps[what] = (checked.stamp, system._input_constants_of[0])
    else:
        system._checked_stamps.pop(what, None)
    return checked


def check_items(system: System, target: SymbolDict, items: Iterable, what: str,
                defer: bool = False) -> bool:
    """Fill ``target`` with ``items``, keys resolved to symbols and values checked.

    With ``defer``, a key that is no constant yet but may become one (a
    gain of a specified expression set later: "constants first, then
    inputs") is kept as given, and True returned: it is checked when the
    constants are used. One that looks like a state or input is refused now.
    """
    allowed = _allowed(system, what)
    hint = INPUT_CONSTANT_HINT if what == "constants" else ""
    pending = False
    for key, number in list(items):
        # Given twice (as the symbol and by name, {**defaults, **changes}): the
        # later one counts, as in any dict.
        try:
            symbol = resolve_key(key, allowed, what, hint)
        except UnknownSymbolError:
            if not (defer and _may_become_constant(system._equations, key)):
                raise
            symbol, pending = key, True
        dict.__setitem__(target, symbol, checked_number(what, symbol, number))
    return pending


def _may_become_constant(eom: EquationsOfMotion, key: Any) -> bool:
    """Whether ``key`` could be a constant of an input expression or output set later."""
    if isinstance(key, str):
        name = key
    elif isinstance(key, sm.Symbol) and not isinstance(key, sm.Dummy):
        name = key.name
    else:
        return False
    taken = {symbol_name(s) for s in (*eom.states, *eom.specifieds, *eom.constants)}
    return name not in taken and name != str(eom.time)


def recheck(system: System, what: str) -> None:
    """Check the items of the System's own dict ``what`` again, in place.

    In place, so a reference the user holds stays the System's dict.
    Skipped when nothing was written into it (and, for the constants, the
    input expressions that add constants did not change) since it was
    last checked.
    """
    target = getattr(system, f"_{what}")
    input_constants(system)   # brings the stamp of the input expressions up to date
    stamp = (target.stamp, system._input_constants_of[0])
    if system._checked_stamps.get(what) == stamp:
        return
    items = list(dict.items(target))
    dict.clear(target)
    try:
        check_items(system, target, items, what)
    except Exception:
        dict.clear(target)
        dict.update(target, items)   # nothing the user wrote is lost
        raise
    system._checked_stamps[what] = stamp


def checked_number(what: str, symbol: Any, number: Any) -> Any:
    """``number`` if it is a finite real number, else an InputError naming ``symbol``."""
    if isinstance(number, (bool, np.bool_, str, bytes)):
        raise InputError(f"{what}[{symbol}] is {number!r}: not a number")
    try:
        value = float(number)
    except (TypeError, ValueError) as error:
        raise InputError(f"{what}[{symbol}] is {number!r}: not a number") from error
    if not np.isfinite(value):
        raise InputError(f"{what}[{symbol}] is {value}: not finite")
    return number


# -- specified inputs and outputs ----------------------------------------------------------

class SymbolsValues(SymbolDict):
    """PyDy's older form ``{'symbols': [...], 'values': ...}``, kept as PyDy keeps it.

    Stored as ``{(symbols...): values}`` (what the inputs are made from), and
    read and written as PyDy's: ``d['symbols']`` is the list in its order (the
    order of ``r`` for a function from :func:`ode_function`), and
    ``d['values'] = ...`` replaces the values.
    """

    def __init__(self, resolve: Callable, symbols: Iterable, values: Any) -> None:
        super().__init__(resolve)
        self.symbols_order = self._key(tuple(symbols))      # names become the symbols
        super().__setitem__(self.symbols_order, values)

    def __getitem__(self, key: Any) -> Any:
        if isinstance(key, str) and key in ("symbols", "values"):
            return (list(self.symbols_order) if key == "symbols"
                    else super().__getitem__(self.symbols_order))
        return super().__getitem__(key)

    def __setitem__(self, key: Any, value: Any) -> None:
        if isinstance(key, str) and key == "values":
            return super().__setitem__(self.symbols_order, value)
        if isinstance(key, str) and key == "symbols":
            values = dict.pop(self, self.symbols_order)
            self.symbols_order = self._key(tuple(value))
            return super().__setitem__(self.symbols_order, values)
        return super().__setitem__(key, value)

    def __contains__(self, key: object) -> bool:
        return (isinstance(key, str) and key in ("symbols", "values")) or super().__contains__(key)


def check_symbols_values(specifieds: Mapping, symbols: Iterable) -> None:
    """PyDy's rule for its older form: it gives every specified input, each once.

    Raises
    ------
    InputError
        Naming the specified inputs it leaves out.
    """
    if isinstance(specifieds, Mapping) and set(specifieds) == {"symbols", "values"}:
        given = set(specifieds["symbols"])
        missing = [s for s in symbols if s not in given]
        if missing:
            raise InputError(
                "specifieds in the {'symbols': ..., 'values': ...} form must give every "
                f"specified input; it leaves out {', '.join(map(str, missing))}")


def checked_specifieds(system: System, value: Any) -> SymbolDict:
    """The System's own dict of ``value``'s specified inputs, keys checked (PyDy's form too)."""
    if not isinstance(value, Mapping):
        raise InputError(f"specifieds must be a dict, not {type(value).__name__}")
    check_symbols_values(value, system._equations.specifieds)
    resolve = _specified_key_of(system)
    if is_symbols_values(value):
        specifieds: SymbolDict = SymbolsValues(resolve, value["symbols"], value["values"])
    else:
        specifieds = SymbolDict(resolve, value)
    check_specified_keys(system, specifieds)
    return specifieds


def restored_specifieds(system: System, items: dict, order: tuple | None) -> SymbolDict:
    """The specifieds of an unpickled System, in the form they were given (PyDy's or a dict)."""
    resolve = _specified_key_of(system)
    if order is None:
        return SymbolDict(resolve, items)
    items = dict(items)
    specifieds = SymbolsValues(resolve, order, items.pop(tuple(order)))
    specifieds.update(items)
    return specifieds


def _specified_key_of(system: System) -> Callable:
    return lambda key: _specified_key(system, key)


def _specified_key(system: System, key: Any) -> Any:
    if isinstance(key, tuple):
        return tuple(_specified_key(system, k) for k in key)
    return resolve_key(key, system._specifieds_set, "specifieds",
                       _auxiliary_hint(system._equations, key))


def _auxiliary_hint(eom: EquationsOfMotion, key: Any) -> str:
    for speed in eom.auxiliary_speeds:
        if key == speed or key == symbol_name(speed):
            return (f"; {symbol_name(speed)} is an auxiliary speed, zero in the motion "
                    "(what it exposes, a constraint force, is in sys.reactions)")
    return ""


def check_specified_keys(system: System, specifieds: SymbolDict) -> None:
    """Every key a specified input of the system, every expression's constants no look-alike."""
    if system._checked_stamps.get("specifieds") == specifieds.stamp:
        return
    for key in specifieds:   # names were resolved when written; what is left is wrong
        _specified_key(system, key)
    check_keys(specifieds, system._specifieds_set)
    _check_expression_symbols(system._equations, specifieds)
    system._checked_stamps["specifieds"] = specifieds.stamp


def _check_expression_symbols(eom: EquationsOfMotion, specifieds: Mapping) -> None:
    """InputError for a constant in an input expression that looks like a state or input.

    ``{F: -3 * Symbol('x')}`` meant the state ``x(t)``: taken as a new
    constant ``x``, giving it a value would run the wrong physics.
    """
    names = {symbol_name(s): s for s in (*eom.states, *eom.specifieds)}
    names[str(eom.time)] = eom.time
    for key, value in specifieds.items():
        for symbol in expression_symbols({key: value}, eom.time):
            twin = names.get(symbol_name(symbol))
            if twin is not None and twin != symbol:
                what = ", ".join(symbol_name(k) for k in _group(key))
                raise InputError(
                    f"the expression given for {what} uses the constant "
                    f"{sm.srepr(symbol)}, but the system's {symbol_name(twin)} is "
                    f"{'the time' if twin == eom.time else 'the function of time'} "
                    f"{twin}: use that (a constant of that name would run other physics)")


def _group(key: Any) -> tuple:
    return key if isinstance(key, tuple) else (key,)


def checked_outputs(eom: EquationsOfMotion, value: Any) -> OutputDict:
    """The System's own dict of outputs, each expression checked as it is written."""
    if not isinstance(value, Mapping):
        raise InputError(f"outputs must be a dict, not {type(value).__name__}")
    return OutputDict(eom, value)


def default_outputs(eom: EquationsOfMotion, outputs: Any) -> Any:
    """The outputs a System starts with: the reactions it can compute, then ``outputs``."""
    # A reaction needing a constant the equations lack (a load along an
    # auxiliary direction only) would make that constant required to
    # integrate a model that ran without it: not by default.
    constants = set(eom.constants) | {eom.time}
    reactions = {name: expr for name, expr in eom.reactions
                 if expr.free_symbols <= constants}
    if outputs is None or (reactions and isinstance(outputs, Mapping)):
        return {**reactions, **(outputs or {})}
    return outputs


# -- times and states ------------------------------------------------------------------------

def read_only(array: np.ndarray) -> np.ndarray:
    """``array``, made read-only (what the System hands out is not to be written into)."""
    array.flags.writeable = False
    return array


class NoTimes(list):
    """``times`` before it is set: empty, equal to ``[]`` as in PyDy, and not to be filled."""

    def _refuse(self, *args: Any, **kwargs: Any) -> NoReturn:
        raise InputError("times is not set: assign the output times, e.g. "
                         "sys.times = np.linspace(0.0, 10.0, 500)")

    append = extend = insert = __setitem__ = __iadd__ = _refuse


def checked_times(value: Any) -> np.ndarray:
    """``value`` as output times: a read-only 1-D array, finite and strictly increasing."""
    if np.ndim(value) == 0 and not isinstance(value, str):
        raise InputTypeError(f"times must be an array of output times, not the number "
                             f"{value!r}: e.g. sys.times = np.linspace(0.0, {value!r}, 500)")
    try:
        times = np.array(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise InputError(f"times must be an array of numbers, not {value!r}") from error
    if times.ndim != 1 or times.size == 0:
        raise InputError(f"times must be a non-empty 1-D array, not shape {times.shape}")
    if not np.all(np.isfinite(times)):
        bad = np.flatnonzero(~np.isfinite(times))[0]
        raise InputError(f"times[{bad}] is {times[bad]}: not finite")
    steps = np.diff(times)
    if np.any(steps <= 0):
        bad = int(np.flatnonzero(steps <= 0)[0])
        raise InputError(
            f"times must be strictly increasing: times[{bad}] = {times[bad]:g} and "
            f"times[{bad + 1}] = {times[bad + 1]:g}")
    return read_only(times)


def require_distinct_names(states: Iterable) -> None:
    """Each state has a name of its own: the results' columns, the CSV and sweeps use them."""
    by_name: dict = {}
    for state in states:
        by_name.setdefault(symbol_name(state), []).append(state)
    clashes = {name: found for name, found in by_name.items() if len(found) > 1}
    if clashes:
        name, found = next(iter(clashes.items()))
        raise ModelError(
            f"the states {' and '.join(map(str, found))} are both named {name!r} in the "
            "results (their columns, the CSV, a sweep's variables): rename one of the "
            "symbols" + (" (they differ only in their assumptions)"
                         if len({str(s) for s in found}) == 1 else ""))
