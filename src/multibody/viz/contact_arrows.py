"""Contact forces drawn on the page: an arrow at each contact point, scaled by its force.

:attr:`multibody.viz.Scene.contact_forces` turns them on. What the page draws
comes from the contacts' own expressions, computed with the poses at any time
(:func:`multibody.viz.live.poses_source`), so it is the same in an offline page
and a live one:

- a compliant :class:`~multibody.contact.Contact`: the force on its point, the
  normal force along the normal plus the friction
  (:meth:`~multibody.contact.Contact.forces`, whose magnitudes are the
  ``<name>_normal_force`` and ``<name>_friction_force`` outputs), at the point
  (a sphere's lowest point for a plane contact with a radius; the midpoint of
  two spheres);
- an :class:`~multibody.contact.Impact`: an impulse marker along the normal for
  a moment after each impact, its length the impulse (the events' ``impulse``),
  and while the contact rests (held), its force ``λ``
  (:meth:`~multibody.contact.modes.ContactModes.held_forcing`) along the normal.

Examples
--------
>>> from multibody.models import bouncing_ball
>>> from multibody.contact.impact import inertial_frame
>>> sys = bouncing_ball()
>>> N, O = inertial_frame(sys.eom_method), sys.contacts[0].plane_point
>>> specs, exprs = arrow_expressions(sys, N, O, offset=0)
>>> [(s['name'], s['kind'], s['offset']) for s in specs], len(exprs)
([('floor', 'impact', 0)], 7)
"""

from __future__ import annotations

import math
import numbers
from functools import lru_cache
from importlib import resources
from typing import Any

import sympy as sm
import sympy.physics.mechanics as me

from .errors import VisualizationError
from .visualization_frame import position_from

__all__ = ["arrow_expressions", "arrow_rows", "arrows_source", "checked_setting"]

#: Colours of the arrows: a compliant contact's force, an impact's impulse or rest force.
FORCE_COLOR = "#ffb000"
IMPACT_COLOR = "#ff4d6d"


@lru_cache(maxsize=1)
def arrows_source() -> str:
    """The page's JavaScript that draws the arrows, ``multibodyArrows = {makeArrows}``
    (``viz/static/arrows.js``), carried by the pages that draw them only."""
    return resources.files("multibody").joinpath("viz", "static", "arrows.js") \
        .read_text("utf-8")


def checked_setting(value: Any) -> bool | float | None:
    """:attr:`~multibody.viz.Scene.contact_forces` checked: None or False (off), True (scaled
    to the scene), or a positive scale in metres per newton (and per N·s for impulses).

    Raises
    ------
    VisualizationError
        For anything else.

    Examples
    --------
    >>> checked_setting(True), checked_setting(0.01), checked_setting(None)
    (True, 0.01, None)
    """
    if value is None or isinstance(value, bool):
        return value
    if isinstance(value, numbers.Real) and math.isfinite(float(value)) and float(value) > 0:
        return float(value)
    raise VisualizationError(f"contact_forces must be True (scaled to the scene), False, or "
                             f"a positive scale in metres per newton, not {value!r}")


def _components(vector: me.Vector, frame: me.ReferenceFrame, what: str) -> list:
    try:
        return [vector.dot(axis) for axis in (frame.x, frame.y, frame.z)]
    except ValueError as error:
        raise VisualizationError(f"{what} cannot be expressed in the scene's frame {frame}"
                                 ) from error


def arrow_expressions(system: Any, reference_frame: me.ReferenceFrame, origin: me.Point,
                      offset: int) -> tuple[list[dict], list]:
    """The arrows of ``system``'s contacts: their specs for the page, and the expressions.

    Parameters
    ----------
    system : multibody.System
        Its ``contacts``.
    reference_frame, origin : ReferenceFrame, Point
        The scene's: the contacts' points must be located from its origin.
    offset : int
        Where the expressions start among the page's pose expressions.

    Returns
    -------
    specs : list of dict
        ``{name, kind, offset, color}``: kind ``'force'`` (6 values: the point,
        the force) or ``'impact'`` (7: the point, the unit normal, the rest force).
    exprs : list of sympy.Expr
        In the system's states and constants.

    Raises
    ------
    VisualizationError
        For a system without contacts, or a contact point the scene's origin
        does not locate (build the scene on the model's frame and points).
    """
    from ..contact import Contact, Impact
    from ..contact.compliant import _qdot_map
    from ..contact.impact import inertial_frame, laws_of
    from ..contact.modes import ContactModes

    contacts = list(getattr(system, "contacts", None) or [])
    if not contacts:
        raise VisualizationError("contact_forces: the scene's system has no contacts "
                                 "(sys.contacts) to draw")
    frame = inertial_frame(system.eom_method)
    specs: list[dict] = []
    exprs: list = []
    impacts = [c for c in contacts if isinstance(c, Impact)]
    laws = {law.name: law for law in laws_of(system, impacts)} if impacts else {}
    modes = ContactModes(list(laws.values()), system.equations, 0.0, 0.0, 0.0)
    qdot = _qdot_map(system.eom_method, system.equations)
    for contact in contacts:
        what = f"contact_forces: the contact {contact.name!r}"
        if isinstance(contact, Contact):
            parts = contact.forces(frame, qdot)
            normal, force = parts["normal"], parts["normal_force"] * parts["normal"] \
                + parts["friction"]
            if contact.plane is not None:
                point = contact.points[0].locatenew("contact_point", -contact.radius * normal)
            else:
                first, second = contact.points
                point = first.locatenew("contact_point", second.pos_from(first) / 2)
            kind, color = "force", FORCE_COLOR
            values = [*position_from(point, reference_frame, origin, what),
                      *_components(force, reference_frame, what)]
        elif isinstance(contact, Impact):
            k = list(laws).index(contact.name)
            if contact.plane_point is not None:
                point = contact.points[0]
                assert contact.normal is not None      # set by its laws
                n = sum((c * a for c, a in zip(contact.normal, (frame.x, frame.y, frame.z))),
                        0 * frame.x)
            else:
                first, second = contact.points
                r = second.pos_from(first)
                point = first.locatenew("contact_point", r / 2)
                n = r / sm.sqrt(r.dot(r))
            _, forces = modes.held_forcing(frozenset({k}))
            rest = forces[k][0]
            if rest.atoms(sm.Derivative) or set(system.equations.specifieds) & \
                    (rest.free_symbols | rest.atoms(sm.Function)):
                rest = sm.S.Zero                       # the page has no inputs' values here
            kind, color = "impact", IMPACT_COLOR
            values = [*position_from(point, reference_frame, origin, what),
                      *_components(n, reference_frame, what), rest]
        else:                                           # sys.contacts holds these two only
            continue
        specs.append({"name": contact.name, "kind": kind, "offset": offset + len(exprs),
                      "color": color})
        exprs.extend(sm.sympify(v).xreplace(qdot) if qdot else sm.sympify(v) for v in values)
    return specs, exprs


def arrow_rows(system: Any) -> list[dict]:
    """What the contacts did in the system's last run, for the page's impact arrows.

    Returns
    -------
    list of dict
        ``{event, t, contact, impulse}``: ``'impact'``, ``'rest'``, ``'release'``
        and ``'slip'`` rows of ``system.results.events``.
    """
    results = getattr(system, "results", None)
    events = getattr(results, "events", None) if results is not None else None
    if events is None or "contact" not in getattr(events, "columns", ()):
        return []
    rows = []
    for event, t, contact, impulse in zip(events["event"], events["t"], events["contact"],
                                          events["impulse"]):
        if contact:
            value = float(impulse)
            rows.append({"event": str(event), "t": float(t), "contact": str(contact),
                         "impulse": value if math.isfinite(value) else 0.0})
    return rows
