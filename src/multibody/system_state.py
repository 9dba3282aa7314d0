"""The System's private state: made with it, kept from misspelt names, rebuilt after a pickle.

:class:`multibody.System` keeps its equations, the user's checked dictionaries and
its caches (compiled engines, analysis functions, a run's memos) as private
attributes. :func:`set_up` makes them (the equations from
:func:`multibody.formulation.equations_of_motion`, checked for distinct state names
and a mass matrix that is not singular everywhere); :func:`check_new_attribute`
refuses a public attribute the System does not have, naming the near miss;
:func:`getstate` and :func:`setstate` drop the caches a pickle cannot hold and check
the dictionaries again on the way back. Each takes the System as its first argument
(not imported here: it imports this module).
"""

from __future__ import annotations

import difflib
from typing import TYPE_CHECKING, Any

from . import model_numbers as numbers
from .codegen.backends import check_backend
from .formulation import equations_of_motion
from .mass_matrix import check_mass_matrix

if TYPE_CHECKING:
    from .codegen import Engine

# ``system`` is a multibody.System throughout (typed Any: that module imports this one).
System = Any

__all__ = ["check_new_attribute", "getstate", "set_up", "setstate"]

#: Caches rebuilt (or loaded from the compile cache) after unpickling: compiled
#: engines hold ctypes handles, which do not pickle.
UNPICKLED = ("_engines", "_evaluate_ode_function", "_analysis", "_plan_memo",
             "_engine_memo", "_x0_memo", "_prepare_memo")


def set_up(system: System, eom_method: Any, backend: str, bodies: Any, loads: Any,
           formulation: str) -> None:
    """The System's equations (formed if need be, checked) and its empty caches and records."""
    system._backend = check_backend(backend)
    system._eom_method = eom_method
    system._equations = equations_of_motion(eom_method, bodies, loads, formulation)
    system._formed, system._compliant, system._contact_outputs = system._equations, (), ()
    system._forming = (bodies, loads)       # for the dense form compliant contacts need
    numbers.require_distinct_names(system._equations.states)
    check_mass_matrix(system._equations)    # a speed with no inertia: said now, by name
    engines: dict[tuple, Engine] = {}
    system._engines = engines
    system._analysis = {}   # compiled constraint, linearization, output functions
    system._results = None
    system._times = None
    system._ode_solver = None
    system._evaluate_ode_function = None
    system._states_set = frozenset(system._equations.states)
    system._specifieds_set = frozenset(system._equations.specifieds)
    system.__dict__.update(numbers.unchecked())
    system._equations_with = {}   # extra constants -> the equations with them
    system._contacts = []         # the Impacts of _contact_list (sys.contacts)
    system._contact_list = []


def check_new_attribute(system: System, base: type, name: str) -> None:
    """A public attribute the System has not: a subclass's own, or an AttributeError.

    ``base`` is :class:`~multibody.System`: a misspelt attribute
    (``sys.initial_condition = ...``) would otherwise be kept and ignored, and the
    simulation would silently run without it.
    """
    public = [n for n in dir(base) if not n.startswith("_")]
    close = difflib.get_close_matches(name, public, n=1)
    # A subclass may add attributes of its own, but not near-misses of System's.
    if type(system) is not base and not close:
        return
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise AttributeError(
        f"System has no attribute {name!r}{hint} (setting it would change nothing)")


def getstate(system: System) -> dict:
    """The System's attributes to pickle: no caches, plain dicts, no record of checks."""
    state = dict(system.__dict__)
    for name in UNPICKLED:
        state.pop(name, None)
    state["_specifieds_order"] = getattr(system._specifieds, "symbols_order", None)
    for name in ("_constants", "_initial_conditions", "_specifieds", "_outputs"):
        state[name] = dict(state[name])
    state.update(numbers.unchecked())
    return state


def setstate(system: System, state: dict) -> None:
    """The System back from :func:`getstate`'s attributes (or an older pickle's), checked."""
    system.__dict__.update(state)
    system._engines, system._analysis = {}, {}
    system.__dict__.setdefault("_contacts", [])
    system.__dict__.setdefault("_contact_list", list(system._contacts))
    for name, default in (("_formed", system._equations), ("_compliant", ()),
                          ("_contact_outputs", ())):
        system.__dict__.setdefault(name, default)     # a System pickled before contacts
    system.__dict__.setdefault("_forming", (None, None))
    system._evaluate_ode_function = None
    system._outputs = numbers.checked_outputs(system._equations, state["_outputs"])
    if system._times is not None:
        system._times = numbers.checked_times(system._times)  # read-only again (pickles drop it)
    system._specifieds = numbers.restored_specifieds(
        system, state["_specifieds"], system.__dict__.pop("_specifieds_order", None))
    system._constants = numbers.checked_dict(system, state["_constants"], "constants")
    system._initial_conditions = numbers.checked_dict(system, state["_initial_conditions"],
                                                      "initial_conditions")
