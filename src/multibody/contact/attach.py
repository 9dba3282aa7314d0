"""A System's contacts: the list checked, the compliant ones' loads in its equations, the laws.

:meth:`multibody.System.contacts` hands its list here: :func:`assign` checks
a new list (and leaves the old one in place if it is refused), :func:`sync`
brings the System up to its list (one appended since, too) before each run,
and :func:`use_compliant` forms the equations with the compliant contacts'
generalized forces and adds their outputs. Each takes the System as its
first argument (not imported here: it imports this package).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import sympy as sm

from .compliant import Contact, contact_outputs, with_contacts
from .impact import as_contact_list, checked_contacts, laws_of

__all__ = ["assign", "sync", "use_compliant"]

# ``system`` is a multibody.System throughout (typed Any: that module imports this one).
System = Any


def assign(system: System, value: Iterable) -> None:
    """``sys.contacts = value``: checked and taken in now; a refused list changes nothing."""
    kept, system._contact_list = system._contact_list, as_contact_list(value)
    try:
        sync(system)
    except Exception:
        system._contact_list = kept           # a refused list leaves the old one in place
        raise


def sync(system: System) -> None:
    """The equations and the impact laws brought up to ``sys.contacts`` (appends too)."""
    impacts = checked_contacts(system, system._contact_list)   # kinds and names, said now
    compliant = tuple(c for c in system._contact_list if isinstance(c, Contact))
    if tuple(map(id, compliant)) != tuple(map(id, system._compliant)):
        use_compliant(system, compliant)
    system._contacts = impacts
    if impacts:
        laws_of(system, impacts)          # a point not in the model is said now


def use_compliant(system: System, contacts: tuple) -> None:
    """The equations formed without contacts, with these compliant contacts' loads."""
    from ..formulation import equations_of_motion
    from ..model_numbers import unchecked

    formed = system._formed
    if contacts and formed.program and formed.mass_matrix == sm.eye(len(formed.speeds)):
        # the articulated-body recursion's f is u' itself (M = 1): the contacts'
        # generalized forces need Kane's M and f, so these equations are formed dense
        bodies, loads = system._forming
        formed = equations_of_motion(system._eom_method, bodies, loads, "dense")
    equations = with_contacts(system._eom_method, formed, list(contacts))
    added = contact_outputs(system._eom_method, formed, list(contacts))
    kept = {n: e for n, e in system._outputs.items() if n not in system._contact_outputs}
    system._equations, system._compliant, system._contact_outputs = equations, contacts, \
        tuple(added)
    system._engines, system._analysis, system._equations_with = {}, {}, {}
    system.__dict__.update(unchecked())
    system.outputs = {**kept, **added}
