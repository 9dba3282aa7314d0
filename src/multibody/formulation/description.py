"""Reading an unformed model: what Kane's method would be given, checked first.

:func:`describe` takes a ``KanesMethod`` whose ``kanes_equations()`` has not
run (with its bodies and loads), or a sympy ``System`` whose ``form_eoms()``
has not run, and returns a :class:`Description`: the inertial frame, the
coordinates and speeds, the kinematic equations solved for ``q'``, the
bodies, the loads and the constraint matrices, with the symbols the forming
works in. Everything a user can get wrong is checked here, before any
forming or code generation: no kinematic equations, a load that is not
``(Point or ReferenceFrame, Vector)``, a body that is neither a ``RigidBody``
nor a ``Particle``. What the recursive path does not do raises
:class:`Unsupported`, whose message says why (the caller then forms with
SymPy and says so).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import sympy as sm
import sympy.physics.mechanics as me
from sympy.core.function import AppliedUndef

from ..dag import gc_paused
from ..errors import EquationsNotFormedError, ModelError

__all__ = ["Description", "LagrangeStyle", "NotOriented", "Unsupported", "describe",
           "is_unformed", "load_name"]

#: Names of the symbols the forming works in (never seen by the user: the
#: program is turned back into the model's own symbols).
PREFIX = "_mb_"


class Unsupported(Exception):
    """The recursive path does not handle this model; the message says why."""


class NotOriented(Unsupported):
    """A vector is written in a frame with no orientation relative to the inertial one.

    multibody's path takes every vector to inertial components; SymPy dots
    within a frame and may not need the orientation (a body described
    wholly in its own frame). The caller tries SymPy; if SymPy needs the
    orientation too, the message (which says what to do) is the error.
    """


class LagrangeStyle(Unsupported):
    """A sympy ``System`` with no kinematic equations: speeds are the ``q'``.

    Kane's method needs ``q' = f(q, u)``; this one is formed by SymPy's
    ``LagrangesMethod`` (from the bodies' energies and the loads), as
    ``form_eoms(LagrangesMethod)`` would.
    """


def is_unformed(eom_method) -> bool:
    """Whether ``eom_method`` is a KanesMethod or sympy System with no equations yet."""
    if isinstance(eom_method, me.System):
        return eom_method.eom_method is None
    if isinstance(eom_method, me.KanesMethod):
        return getattr(eom_method, "_fr", None) is None
    return False


def load_name(index: int, where) -> str:
    kind = "torque on the frame" if isinstance(where, me.ReferenceFrame) else \
        "force on the point"
    return f"load {index} ({kind} {where})"


@dataclass
class Description:
    """What the forming needs, in its work symbols (see the module doc)."""

    frame: me.ReferenceFrame
    q: tuple
    u: tuple
    bodies: list
    loads: list
    qdot_map: dict
    fallback: Callable[[], object]  # forms with SymPy: returns the formed method
    n_dep: int = 0
    kane: object = None         # the constrained KanesMethod (its constraints go along)
    ars: sm.Matrix | None = None
    k_dnh: sm.Matrix | None = None
    f_dnh: sm.Matrix | None = None
    prefix: str = PREFIX
    unsupported: str | None = None
    xq: list = field(default_factory=list)
    xu: list = field(default_factory=list)
    t: sm.Symbol = None
    rule: dict = field(default_factory=dict)
    kinematics: list = field(default_factory=list)
    coord_index: dict = field(default_factory=dict)
    speed_index: dict = field(default_factory=dict)
    xu_index: dict = field(default_factory=dict)
    specified_work: set = field(default_factory=set)
    specified_orig: dict = field(default_factory=dict)
    _specified: dict = field(default_factory=dict)

    def __post_init__(self):
        t = me.dynamicsymbols._t
        self.t = sm.Symbol(self.prefix + "t", real=True)
        self.xq = [sm.Symbol(f"{self.prefix}q{i}", real=True) for i in range(len(self.q))]
        self.xu = [sm.Symbol(f"{self.prefix}u{i}", real=True) for i in range(len(self.u))]
        self.coord_index = {qi: i for i, qi in enumerate(self.q)}
        self.speed_index = {ui: i for i, ui in enumerate(self.u)}
        self.xu_index = {s: i for i, s in enumerate(self.xu)}
        self._xq_set = set(self.xq)
        base = dict(zip(self.q, self.xq))
        base.update(zip(self.u, self.xu))
        base[t] = self.t
        qdot_map = self.qdot_map
        kinematics = []
        for qi in self.q:
            k = sm.sympify(qdot_map[qi.diff(t)]).xreplace(base)
            leftover = k.atoms(sm.Derivative, AppliedUndef)
            if leftover:
                k = k.xreplace({a: self.specified_symbol(a) for a in leftover
                                if isinstance(a, AppliedUndef)})
                if k.atoms(sm.Derivative):
                    raise ModelError(f"the kinematic equation of {qi} contains "
                                     f"{sorted(map(str, k.atoms(sm.Derivative)))}")
            kinematics.append(k)
        self.kinematics = kinematics
        self.rule = dict(base)
        self.rule.update({qi.diff(t): k for qi, k in zip(self.q, kinematics)})

    def specified_symbol(self, function) -> sm.Symbol:
        """The work symbol of a specified input ``F(t)`` (made on first use)."""
        found = self._specified.get(function)
        if found is None:
            if function.args != (self.t,) and function.args != (me.dynamicsymbols._t,):
                raise ModelError(f"{function} is a function of {function.args}, not of "
                                 "time alone: it is neither a state nor a specified input")
            found = sm.Symbol(f"{self.prefix}r{len(self._specified)}", real=True)
            self._specified[function] = found
            self.specified_work.add(found)
            self.specified_orig[found] = function.func(me.dynamicsymbols._t)
        return found

    def is_dynamic(self, expr) -> bool:
        """Whether ``expr`` (in work symbols) changes with time: O(its size), not O(n)."""
        return any(s in self.xu_index or s in self._xq_set or s is self.t
                   or s in self.specified_work for s in expr.free_symbols)

    @property
    def dynamic_work(self) -> set:
        """Work symbols that change with time (states, time, specified inputs)."""
        return set(self.xq) | set(self.xu) | {self.t} | self.specified_work

    @property
    def back(self) -> dict:
        """Work symbols back to the model's own."""
        out = {w: o for o, w in zip(self.q, self.xq)}
        out.update({w: o for o, w in zip(self.u, self.xu)})
        out[self.t] = me.dynamicsymbols._t
        out.update(self.specified_orig)
        return out


def _checked_loads(loads) -> list:
    out = []
    for i, load in enumerate(loads or ()):
        try:
            where, vector = load
        except (TypeError, ValueError):
            raise ModelError(f"load {i} is {load!r}: a load is (Point, force Vector) or "
                             "(ReferenceFrame, torque Vector), or a sympy Force/Torque") from None
        if not isinstance(where, (me.Point, me.ReferenceFrame)):
            raise ModelError(f"load {i}: {where!r} is neither a Point nor a ReferenceFrame")
        if vector == 0:
            vector = me.Vector(0)
        if not isinstance(vector, me.Vector):
            raise ModelError(f"{load_name(i, where)}: {vector!r} is not a Vector (write it "
                             "with the unit vectors of a frame, e.g. F * N.x)")
        out.append((where, vector))
    return out


def _checked_bodies(bodies) -> list:
    out = list(bodies or ())
    for i, body in enumerate(out):
        if not isinstance(body, (me.RigidBody, me.Particle)):
            raise ModelError(f"body {i} is {body!r}: bodies are RigidBody or Particle")
    return out


def _system_loads(system: me.System) -> list:
    return list(system.loads) + [load for act in system.actuators for load in act.to_loads()]


def _kane_of_system(system: me.System) -> me.KanesMethod:
    """The KanesMethod ``form_eoms()`` would make, without forming."""
    loads = tuple(_system_loads(system))
    return me.KanesMethod(
        system.frame, system.q_ind, system.u_ind, kd_eqs=system.kdes,
        q_dependent=system.q_dep, u_dependent=system.u_dep,
        configuration_constraints=system.holonomic_constraints,
        velocity_constraints=system.velocity_constraints, u_auxiliary=system.u_aux,
        forcelist=loads if loads else None, bodies=system.bodies,
        explicit_kinematics=False)


def solve_kdes(kdes, q, u) -> dict:
    """``{q_i': expression}`` from kinematic equations linear in ``q'``.

    The equations are split into blocks that share rates (one equation per
    coordinate for ``q' = u``, three for a body's angular velocity) and each
    block is solved on its own: O(n) where KanesMethod's dense symbolic
    solve of all of them at once is O(n^3) (3 s at 33 coordinates, 46 s at
    101).
    """
    t = me.dynamicsymbols._t
    qdots = [qi.diff(t) for qi in q]
    if len(kdes) != len(q):
        raise ModelError(f"there are {len(kdes)} kinematic differential equations for "
                         f"{len(q)} coordinates: one per coordinate is needed")
    marks = [sm.Dummy(f"d{i}") for i in range(len(q))]
    to_mark = dict(zip(qdots, marks))
    back = dict(zip(marks, qdots))
    eqs = [sm.sympify(k).xreplace(to_mark) for k in kdes]
    mark_set = set(marks)
    position = {mark: i for i, mark in enumerate(marks)}    # marks.index is O(n) a call
    used = [e.free_symbols & mark_set for e in eqs]
    # Blocks: equations linked by the rates they share (union-find).
    parent = list(range(len(eqs)))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i
    owner: dict = {}
    for i, s in enumerate(used):
        if not s:
            raise ModelError(f"the kinematic equation {kdes[i]} = 0 has no coordinate rate q'")
        for mark in s:
            if mark in owner:
                parent[find(i)] = find(owner[mark])
            else:
                owner[mark] = i
    if len(owner) != len(q):
        missing = [str(qd) for qd, mark in to_mark.items() if mark not in owner]
        raise ModelError(f"no kinematic equation gives {', '.join(missing)}")
    blocks: dict = {}
    for i in range(len(eqs)):
        blocks.setdefault(find(i), []).append(i)
    out = {}
    for rows in blocks.values():
        unknowns = sorted(set().union(*(used[i] for i in rows)), key=position.__getitem__)
        if len(unknowns) != len(rows):
            raise ModelError(
                "the kinematic equations "
                + ", ".join(f"{kdes[i]} = 0" for i in rows)
                + f" do not determine {', '.join(str(back[m]) for m in unknowns)} one each")
        block = [eqs[i] for i in rows]
        if len(rows) == 1:
            # One rate (q' = u and its kind: nearly every block): its coefficient.
            mark = unknowns[0]
            a0 = block[0].diff(mark)
            if not a0.free_symbols & mark_set:
                out[back[mark]] = -block[0].xreplace({mark: 0}) / a0
                continue
        a, b = sm.linear_eq_to_matrix(block, unknowns)
        if a.free_symbols & mark_set:
            raise ModelError("the kinematic equations "
                             + ", ".join(f"{kdes[i]} = 0" for i in rows)
                             + " are not linear in the coordinates' rates")
        solution = [b[0] / a[0, 0]] if len(rows) == 1 else list(a.LUsolve(b))
        for mark, value in zip(unknowns, solution):
            out[back[mark]] = value
    return out


def _check_lagrange_style(system: me.System) -> None:
    """:class:`LagrangeStyle` for a System whose speeds are its ``q'`` (or absent).

    Speeds of their own with no kinematic equations relating them to ``q'``
    are a model half-made for Kane's method: refused, saying what to add.
    """
    t = me.dynamicsymbols._t
    rates = {qi.diff(t) for qi in system.q}
    own = [ui for ui in system.u if ui not in rates]
    if own:
        raise ModelError(
            f"the sympy System has speeds {', '.join(map(str, own))} but no kinematic "
            "differential equations relating them to the coordinates' rates: add them "
            f"(system.add_kdes({system.q[0].diff(t)} - ...)) for Kane's method, or, for "
            "Lagrange's method, make the joints with the rates as speeds "
            f"({system.q[0].diff(t)}) or call system.form_eoms(LagrangesMethod) first")
    raise LagrangeStyle(
        "the sympy System has no kinematic differential equations (its speeds are the "
        "coordinates' rates, as Lagrange's method takes them) and multibody's own forming "
        "is Kane's method, which needs them")


@gc_paused
def describe(eom_method, bodies=None, loads=None) -> Description:
    """Read and check an unformed model (see the module doc).

    Raises
    ------
    ModelError
        For bad input, naming it.
    Unsupported
        For what the recursive path does not handle.
    """
    if isinstance(eom_method, me.System):
        if bodies is not None or loads is not None:
            raise ModelError("a sympy System carries its own bodies and loads: add them "
                             "with add_bodies/add_loads instead of bodies=/loads=")
        if not eom_method.bodies:
            raise EquationsNotFormedError(
                "the sympy System has no equations of motion yet and no bodies to form "
                "them from: add bodies and joints, or call form_eoms() first")
        if not eom_method.kdes and eom_method.q:
            _check_lagrange_style(eom_method)
        system = eom_method
        bodies, loads = list(system.bodies), _system_loads(system)
        constrained = bool(len(system.q_dep) or len(system.u_dep) or len(system.u_aux)
                           or len(system.holonomic_constraints)
                           or len(system.nonholonomic_constraints))

        def fallback():
            system.form_eoms()
            return system
        if constrained:
            # KanesMethod's constraint matrices (A_rs and the acceleration rows)
            # are what Kane's method uses: take them from the one form_eoms() makes.
            kane = _kane_of_system(system)
        else:
            kane = None
            qdot_map = solve_kdes(list(system.kdes), list(system.q), list(system.u))
            desc = Description(frame=system.frame, q=tuple(system.q), u=tuple(system.u),
                               bodies=_checked_bodies(bodies), loads=_checked_loads(loads),
                               qdot_map=qdot_map, fallback=fallback)
            return desc
    elif isinstance(eom_method, me.KanesMethod):
        kane = eom_method
        if bodies is not None and not list(bodies):
            speeds = ", ".join(map(str, kane.u))
            raise ModelError(
                f"bodies=[] is empty: with no body, no speed ({speeds}) has inertia (the "
                "mass matrix would be zero). Pass the bodies that move, each a Particle (a "
                "point with a mass) or a RigidBody (a mass and an inertia): System(kane, "
                "bodies=[...], loads=[...]), what kanes_equations(bodies, loads) would take")
        if bodies is None:
            bodies = kane.bodylist
        if loads is None:
            loads = kane.forcelist
        if not bodies:
            raise EquationsNotFormedError(
                "the KanesMethod has no equations of motion yet and no bodies: call "
                "kanes_equations() first, or pass System(kane, bodies=[...], loads=[...]) "
                "and multibody forms them")
    else:
        raise TypeError(f"cannot form the equations of a {type(eom_method).__name__}")
    if getattr(kane, "_qdot_u_map", None) is None:
        raise ModelError("the KanesMethod was made without kd_eqs (kinematic differential "
                         "equations), so q' is unknown: pass kd_eqs=[...]")
    bodies = _checked_bodies(bodies)
    loads = _checked_loads(loads)
    n_dep = len(kane._udep)
    if isinstance(eom_method, me.KanesMethod):
        def fallback():
            kane.kanes_equations(bodies, loads or None)
            return kane
    desc = Description(frame=kane._inertial, q=tuple(kane.q), u=tuple(kane.u),
                       bodies=bodies, loads=loads, qdot_map=kane._qdot_u_map,
                       fallback=fallback, n_dep=n_dep, kane=kane)
    if len(kane._uaux):
        desc.unsupported = "it has auxiliary speeds (u_auxiliary)"
    if n_dep:
        desc.ars, desc.k_dnh, desc.f_dnh = kane._Ars, kane._k_dnh, kane._f_dnh
    return desc
