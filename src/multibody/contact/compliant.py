"""Compliant contact: a penalty normal force with Hunt–Crossley damping and regularized friction.

A :class:`Contact` between a point and a plane (fixed in the inertial frame or
in a body), or between two spheres, is a load like any other: its
generalized forces ``Jᵀ F`` are SymPy expressions of the states
(:func:`generalized_forces`) added to the right-hand side ``f`` of
``M u' = f`` (:func:`with_contacts`), so the generated C, its Jacobian for the
stiff integrator, sweeps and the analyses all see it. The force laws:

- penetration ``δ`` (``δ > 0`` in contact) and its rate ``δ'``;
- normal force ``F_n = δⁿ (k + c δ')`` while ``δ > 0`` and that is positive,
  else 0 (Hunt & Crossley 1975): no pull, no jump at first touch;
- friction ``F_t = -μ F_n v_t / sqrt(|v_t|² + v_s²)``, against the slip
  velocity ``v_t`` (the relative velocity in the tangent plane): Coulomb's
  ``μ F_n`` once ``|v_t| ≫ v_s``, a steep viscous law below ``v_s``.

Each branch of a ``Piecewise`` is finite at every state (``|δ|ⁿ``, used only
where ``δ > 0``), so neither NumPy (which evaluates every branch) nor the
generated code and its forward-mode derivatives meet a NaN.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import replace
from typing import Any

import sympy as sm
import sympy.physics.mechanics as me
from sympy.core.function import AppliedUndef

from ..equations import EquationsOfMotion
from ..errors import InputError, ModelError

__all__ = ["Contact", "contact_outputs", "generalized_forces", "inertial_frame",
           "with_contacts"]

#: The default ``slip_speed`` (in the model's units of speed, m/s in SI).
DEFAULT_SLIP_SPEED = 0.01


def _constant(name: str, value: Any, *, positive: bool = False, allow_zero: bool = True):
    """``value`` as a SymPy constant, refused (naming it) if it is no number or out of range."""
    if isinstance(value, bool) or value is None:
        raise InputError(f"Contact {name} must be a number or a constant symbol, not {value!r}")
    if isinstance(value, (me.Vector, sm.MatrixBase)):
        raise InputError(f"Contact {name} must be a scalar, not {type(value).__name__}")
    try:
        expr = sm.sympify(value)
    except (sm.SympifyError, TypeError) as error:
        raise InputError(f"Contact {name} is {value!r}: not a number or symbol") from error
    if not isinstance(expr, sm.Expr):
        raise InputError(f"Contact {name} is {value!r}: not a number or symbol")
    if expr.atoms(AppliedUndef) or expr.atoms(sm.Derivative):
        raise InputError(f"Contact {name} is {value}: it must be constant, not a function "
                         "of time")
    if expr.is_number:
        number = complex(expr)
        if number.imag or not math.isfinite(number.real):
            raise InputError(f"Contact {name} must be a finite real number, not {value!r}")
        if number.real < 0 or (number.real == 0 and not allow_zero):
            bound = "positive" if (positive or not allow_zero) else "zero or positive"
            raise InputError(f"Contact {name} must be {bound}, not {value!r}")
    return expr


def _unit_normal(normal: Any) -> tuple[me.Vector, me.ReferenceFrame]:
    """The plane's normal and the frame it is fixed in (the one frame it is written in)."""
    if not isinstance(normal, me.Vector):
        raise InputError(f"the plane's normal must be a sympy.physics.vector Vector (N.y), "
                         f"not {normal!r}")
    frames = {frame for _, frame in normal.args}
    if not frames:
        raise InputError("the plane's normal is the zero vector: give a unit vector (N.y)")
    if len(frames) > 1:
        raise InputError(f"the plane's normal {normal} is written in several frames: write it "
                         "in the one frame the plane is fixed in")
    frame = frames.pop()
    components = normal.to_matrix(frame)
    if any(c.atoms(AppliedUndef) or c.atoms(sm.Derivative) for c in components):
        raise InputError(f"the plane's normal {normal} changes with time in {frame}: write it "
                         "in the frame the plane is fixed in, with constant components")
    length2 = sm.simplify(sum(c**2 for c in components))
    if length2 == 0:
        raise InputError("the plane's normal is the zero vector: give a unit vector (N.y)")
    off = sm.simplify(length2 - 1)
    if off != 0 and not (off.is_number and abs(float(off)) < 1e-12):
        length = sm.sqrt(length2)
        shown = f"{float(length):.6g}" if length.is_number else str(length)
        raise InputError(f"the plane's normal {normal} has length {shown}, not 1: give a unit "
                         "vector (normal.normalize())")
    return normal, frame


class Contact:
    """Compliant contact of a point with a plane, or of two spheres.

    Parameters
    ----------
    point : sympy.physics.vector.Point or (Point, Point)
        The contact point (a foot, a ball's centre with ``radius``), or two
        sphere centres ``(P1, P2)`` with ``distance``.
    plane : (Point, Vector), optional
        ``(point_on_plane, normal)``: the plane through ``point_on_plane``
        with unit ``normal`` pointing to the free side. The plane is fixed in
        the frame the normal is written in (``N.y``: the ground; ``B.y``: a
        face of body ``B``, whose ``point_on_plane`` is fixed in ``B``).
    stiffness : number or symbol
        ``k`` of ``F_n = δⁿ (k + c δ')`` (force per length**exponent), ≥ 0.
    damping : number or symbol, default 0
        Hunt–Crossley's ``c`` (per unit speed), ≥ 0.
    friction : number or symbol, default 0
        Coulomb's coefficient ``μ``, ≥ 0.
    exponent : number or symbol, default 1
        ``n``: 1 for a linear spring, 1.5 for Hertz's sphere; > 0.
    slip_speed : number or symbol, default 0.01
        ``v_s``, the slip speed below which friction is regularized; > 0.
        Smaller is closer to Coulomb and stiffer (the implicit integrator,
        ``method='Radau'`` or the default ``'auto'``, handles it).
    distance : number or symbol, optional
        For two points: the sum of the spheres' radii (they touch when the
        centres are ``distance`` apart).
    radius : number or symbol, default 0
        For a plane contact: the ball's radius around ``point``.
    name : str, optional
        Prefix of the outputs (default the point's name, ``'P1_P2'`` for a pair).

    Raises
    ------
    InputError
        For a point that is not a Point, a plane that is not
        ``(Point, normal)``, ``plane`` with two points or ``distance`` with
        one, a negative constant (or a zero exponent, slip speed or
        distance), or a name that is not an identifier.

    Notes
    -----
    The outputs a System gets for it (see :func:`contact_outputs`) are
    ``<name>_penetration``, ``<name>_normal_force``, ``<name>_friction_force``
    (the friction's magnitude), ``<name>_slip_speed``, ``<name>_elastic_energy``
    (``k δⁿ⁺¹/(n+1)``) and ``<name>_dissipated_power`` (damping and friction,
    never negative).

    Examples
    --------
    >>> import sympy as sm, sympy.physics.mechanics as me
    >>> N = me.ReferenceFrame('N'); O = me.Point('O'); O.set_vel(N, 0)
    >>> k = sm.Symbol('k')
    >>> floor = Contact(me.Point('P'), plane=(O, N.y), stiffness=k, damping=0.5)
    >>> floor.name, floor.stiffness, floor.exponent
    ('P', k, 1)
    """

    def __init__(self, point: Any, plane: Sequence | None = None, *, stiffness: Any,
                 damping: Any = 0.0, friction: Any = 0.0, exponent: Any = 1,
                 slip_speed: Any = DEFAULT_SLIP_SPEED, distance: Any = None,
                 radius: Any = 0.0, name: str | None = None) -> None:
        pair = isinstance(point, (tuple, list))
        points = tuple(point) if pair else (point,)
        if pair and len(points) != 2:
            raise InputError(f"a sphere pair is two points, not {len(points)}")
        for p in points:
            if not isinstance(p, me.Point):
                raise InputError(f"a Contact's point must be a sympy.physics.vector Point, not "
                                 f"{p!r}")
        if pair:
            if plane is not None:
                raise InputError("a Contact between two points takes distance=, not plane=")
            if distance is None:
                raise InputError("a Contact between two points needs distance= (the sum of "
                                 "the spheres' radii)")
            if not (isinstance(radius, (int, float, sm.Basic)) and radius == 0):
                raise InputError("radius= is for a plane contact: a sphere pair's distance= "
                                 "is the sum of the two radii")
            if points[0] is points[1]:
                raise InputError(f"a sphere pair needs two different points, not {points[0]} "
                                 "twice")
            self.distance = _constant("distance", distance, positive=True, allow_zero=False)
            self.plane: tuple | None = None
            self.frame: me.ReferenceFrame | None = None
        else:
            if distance is not None:
                raise InputError("distance= is for a Contact between two points; a plane "
                                 "contact takes radius=")
            if plane is None:
                raise InputError("a Contact needs plane=(point_on_plane, normal), or two "
                                 "points and distance=")
            if not isinstance(plane, (tuple, list)) or len(plane) != 2:
                raise InputError(f"plane must be (point_on_plane, normal), not {plane!r}")
            origin, normal = plane
            if not isinstance(origin, me.Point):
                raise InputError(f"the plane's point must be a sympy.physics.vector Point, "
                                 f"not {origin!r}")
            normal, self.frame = _unit_normal(normal)
            self.plane = (origin, normal)
            self.distance = None
        self.points = points
        self.radius = _constant("radius", radius)
        self.stiffness = _constant("stiffness", stiffness)
        self.damping = _constant("damping", damping)
        self.friction = _constant("friction", friction)
        self.exponent = _constant("exponent", exponent, allow_zero=False)
        if self.exponent.is_Float and self.exponent == int(self.exponent):
            self.exponent = sm.Integer(int(self.exponent))     # x*x, not pow(x, 2.0)
        self.slip_speed = _constant("slip_speed", slip_speed, allow_zero=False)
        if name is None:
            name = "_".join(p.name for p in points)
        if not isinstance(name, str) or not name.isidentifier():
            raise InputError(f"a Contact's name (its outputs' prefix) must be an identifier, "
                             f"not {name!r}: give name='...'")
        self.name = name

    def __repr__(self) -> str:
        where = (f"plane=({self.plane[0]}, {self.plane[1]})" if self.plane
                 else f"distance={self.distance}")
        target = self.points[0] if self.plane else self.points
        return (f"Contact({target}, {where}, stiffness={self.stiffness}, "
                f"damping={self.damping}, friction={self.friction}, "
                f"exponent={self.exponent}, slip_speed={self.slip_speed})")

    # -- kinematics --------------------------------------------------------------------

    def _geometry(self, frame: me.ReferenceFrame) -> tuple:
        """``(δ, n, v_rel)``: penetration, unit normal (toward the free side), relative velocity.

        ``v_rel`` is the point's velocity relative to the body the plane is
        fixed in, taken at the point (for a pair: the second centre's relative
        to the first); ``δ' = -v_rel · n``.
        """
        try:
            if self.plane is not None:
                origin, normal = self.plane
                point = self.points[0]
                r = point.pos_from(origin)
                delta = self.radius - r.dot(normal)
                v_rel = point.vel(frame)
                body = self.frame
                if body is not None and body != frame:
                    # The plane's point coincident with the contact point moves with its body.
                    v_rel = v_rel - origin.vel(frame) - body.ang_vel_in(frame).cross(r)
                elif _moves(origin, frame):
                    raise ModelError(
                        f"contact {self.name}: the plane's point {origin} moves in {frame}, "
                        f"but its normal is written in {frame}: for a plane fixed in a moving "
                        "body, write the normal in the body's frame")
                return delta, normal, v_rel
            first, second = self.points
            r = second.pos_from(first)
            length = sm.sqrt(r.dot(r))
            return (self.distance - length, r / length,
                    second.vel(frame) - first.vel(frame))
        except ValueError as error:
            raise ModelError(f"contact {self.name}: {error}: are its points in the model?"
                             ) from error

    def forces(self, frame: me.ReferenceFrame, qdot: dict | None = None) -> dict:
        """The contact's scalars and vectors, in the model's symbols.

        Parameters
        ----------
        frame : ReferenceFrame
            The inertial frame.
        qdot : dict, optional
            ``{q': expression of the speeds}`` (Kane's ``kindiffdict()``), put in
            the velocities so that they are in the states.

        Returns
        -------
        dict
            ``penetration``, ``rate`` (``δ'``), ``normal`` (vector), ``velocity``
            (``v_rel``), ``slip`` (``v_t``), ``slip_speed`` (``|v_t|``),
            ``normal_force``, ``friction`` (vector, on the point or the second
            sphere), ``friction_force`` (its magnitude), ``elastic_energy`` and
            ``dissipated_power``.

        Examples
        --------
        A wall at ``x = 0`` facing -x: the mass presses into it for ``x > 0``.

        >>> from multibody.models.mass_spring_damper import derive
        >>> m = derive()
        >>> wall = Contact(m.P, plane=(m.O, -m.N.x), stiffness=100.0)
        >>> parts = wall.forces(m.N, m.kane.kindiffdict())
        >>> parts['penetration']
        x(t)
        """
        delta, normal, v_rel = self._geometry(frame)
        if qdot:
            delta = delta.xreplace(qdot)
            v_rel = v_rel.xreplace(qdot)
        rate = -v_rel.dot(normal)
        if qdot:
            rate = rate.xreplace(qdot)
        k, c, n = self.stiffness, self.damping, self.exponent
        inside = delta > 0
        # |δ|ⁿ, used only where δ > 0: finite at every state, so a branch that is not
        # taken (NumPy evaluates them all, CSE may hoist them) is never NaN.
        safe = sm.Abs(delta)
        push = safe**n * (k + c * rate)
        normal_force = sm.Piecewise((push, inside & (k + c * rate > 0)), (0, True))
        slip = v_rel - v_rel.dot(normal) * normal
        slip2 = slip.dot(slip)
        if qdot:
            slip2 = slip2.xreplace(qdot)
        root = sm.sqrt(slip2 + self.slip_speed**2)
        scale = -self.friction * normal_force / root
        slip_speed = sm.sqrt(slip2)
        elastic = sm.Piecewise((k * safe**(n + 1) / (n + 1), inside), (0, True))
        spring = sm.Piecewise((k * safe**n, inside), (0, True))
        power = ((normal_force - spring) * rate
                 + self.friction * normal_force * slip2 / root)
        return {"penetration": delta, "rate": rate, "normal": normal, "velocity": v_rel,
                "slip": slip, "slip_speed": slip_speed, "normal_force": normal_force,
                "friction": scale * slip, "friction_force": -scale * slip_speed,
                "elastic_energy": elastic, "dissipated_power": power}


def _moves(point: me.Point, frame: me.ReferenceFrame) -> bool:
    """Whether ``point`` has a velocity in ``frame`` that is not zero (unknown: taken as fixed)."""
    try:
        velocity = point.vel(frame)
    except ValueError:
        return False
    return velocity != me.Vector(0) and any(sm.simplify(component) != 0
                                             for component in velocity.to_matrix(frame))


# -- the model's frame and kinematics ------------------------------------------------------

def inertial_frame(eom_method: Any) -> me.ReferenceFrame:
    """The inertial frame of a KanesMethod, LagrangesMethod or sympy System."""
    if isinstance(eom_method, me.System):
        return eom_method.frame
    if isinstance(eom_method, me.KanesMethod):
        return eom_method._inertial
    if isinstance(eom_method, me.LagrangesMethod):
        return eom_method.inertial
    raise TypeError(f"contacts need a KanesMethod, LagrangesMethod or sympy System, not "
                    f"{type(eom_method).__name__}")


def _qdot_map(eom_method: Any, equations: EquationsOfMotion) -> dict:
    """``{q': expression}`` that puts the velocities in the states (empty for Lagrange's)."""
    if isinstance(eom_method, me.System):
        if eom_method.eom_method is not None:
            return _qdot_map(eom_method.eom_method, equations)
        kdes = list(eom_method.kdes)
        if not kdes:
            return {}
        t = equations.time
        qdots = [q.diff(t) for q in equations.coordinates]
        a, b = sm.linear_eq_to_matrix(kdes, qdots)
        return dict(zip(qdots, a.LUsolve(b)))
    if isinstance(eom_method, me.KanesMethod):
        return dict(eom_method.kindiffdict())
    return {}


def _check_states(contact: Contact, exprs: Iterable, equations: EquationsOfMotion) -> None:
    allowed = set(equations.states) | set(equations.specifieds)
    found: set = set()
    for expr in exprs:
        found |= (expr.atoms(AppliedUndef) | expr.atoms(sm.Derivative)) - allowed
    # A prescribed motion's rates (r' of the system's own input r) are inputs too.
    inputs = {r for r in equations.specifieds if isinstance(r, AppliedUndef)}
    found = {f for f in found if not (isinstance(f, sm.Derivative) and f.expr in inputs)}
    if found:
        raise ModelError(
            f"contact {contact.name} moves with {', '.join(sorted(map(str, found)))}, which "
            "the system has no state or input for: are its points in the model? (a "
            "prescribed motion must be an input the equations already have)")


def generalized_forces(eom_method: Any, equations: EquationsOfMotion,
                       contacts: Sequence[Contact]) -> sm.Matrix:
    """``Jᵀ F``: the contacts' generalized forces, one row per row of ``equations.forcing``.

    For each generalized speed ``u_r``, ``F_r = ∂v_rel/∂u_r · (F_n n + F_t)``.
    With Kane's dependent speeds (velocity constraints ``u_d = A u_i + b``),
    the rows of the independent speeds get ``F_i + Aᵀ F_d`` as Kane's method
    does with every load; the constraint rows get nothing. For Lagrange's
    method, the rows of the coordinates get ``F_r``, the multipliers' nothing.

    Parameters
    ----------
    eom_method : KanesMethod, LagrangesMethod or sympy System
        Where the inertial frame and the kinematical equations come from.
    equations : EquationsOfMotion
        The equations the forces join (their states, speeds and constraints).
    contacts : sequence of Contact
        The compliant contacts.

    Returns
    -------
    sympy.Matrix
        A column as long as ``equations.forcing``.

    Raises
    ------
    ModelError
        For a contact whose points the model does not move (no speed moves
        them relative to the plane, or they move with functions of time that
        are neither states nor inputs).

    Examples
    --------
    >>> import sympy as sm, sympy.physics.mechanics as me
    >>> from multibody.formulation import equations_of_motion
    >>> y, v = me.dynamicsymbols('y v'); m, g, k = sm.symbols('m g k')
    >>> N = me.ReferenceFrame('N'); O = me.Point('O'); O.set_vel(N, 0)
    >>> P = O.locatenew('P', y * N.y); P.set_vel(N, v * N.y)
    >>> kane = me.KanesMethod(N, [y], [v], kd_eqs=[y.diff() - v])
    >>> _ = kane.kanes_equations([me.Particle('ball', P, m)], [(P, -m * g * N.y)])
    >>> floor = Contact(P, plane=(O, N.y), stiffness=k)
    >>> generalized_forces(kane, equations_of_motion(kane), [floor])[0]
    Piecewise((k*Abs(y(t)), (k > 0) & (y(t) < 0)), (0, True))
    """
    frame = inertial_frame(eom_method)
    qdot = _qdot_map(eom_method, equations)
    speeds = list(equations.speeds)
    total = sm.zeros(len(speeds), 1)
    names: set = set()
    for contact in contacts:
        if not isinstance(contact, Contact):
            raise InputError(f"compliant contacts must be Contact objects, not {contact!r}")
        if contact.name in names:
            raise InputError(f"two contacts are called {contact.name!r}: give each its own "
                             "name=")
        names.add(contact.name)
        parts = contact.forces(frame, qdot)
        force = parts["normal_force"] * parts["normal"] + parts["friction"]
        partials = me.partial_velocity([parts["velocity"]], speeds, frame)[0]
        rows = [sm.sympify(w.dot(force)) for w in partials]
        _check_states(contact, [parts["penetration"], *rows], equations)
        if all(w == me.Vector(0) for w in partials):
            raise ModelError(
                f"contact {contact.name}: no generalized speed of the system moves "
                f"{' or '.join(p.name for p in contact.points)} relative to the "
                f"{'plane' if contact.plane else 'other sphere'}: is it a point of this model?")
        total += sm.Matrix(rows)
    return _in_forcing_rows(equations, total)


def _in_forcing_rows(equations: EquationsOfMotion, forces: sm.Matrix) -> sm.Matrix:
    """The per-speed forces placed in the rows of ``forcing`` (see :func:`generalized_forces`)."""
    rows = equations.forcing.shape[0]
    dependent = tuple(equations.dependent_speeds or ())
    out = sm.zeros(rows, 1)
    if not dependent:
        out[:len(forces), 0] = forces
        return out
    speeds = list(equations.speeds)
    independent = [u for u in speeds if u not in dependent]
    f_v = sm.Matrix(equations.velocity_constraints)
    b_dep = f_v.jacobian(list(dependent))
    b_ind = f_v.jacobian(independent)
    a = -b_dep.LUsolve(b_ind)                      # u_d = A u_i + ...
    f_ind = sm.Matrix([forces[speeds.index(u)] for u in independent])
    f_dep = sm.Matrix([forces[speeds.index(u)] for u in dependent])
    out[:len(independent), 0] = f_ind + a.T * f_dep
    return out


def with_contacts(eom_method: Any, equations: EquationsOfMotion,
                  contacts: Sequence[Contact]) -> EquationsOfMotion:
    """``equations`` with the contacts' generalized forces added to ``f`` (``M u' = f + Jᵀ F``).

    Parameters
    ----------
    eom_method : KanesMethod, LagrangesMethod or sympy System
        Where the inertial frame and the kinematical equations come from.
    equations : multibody.equations.EquationsOfMotion
        The equations formed without the contacts.
    contacts : sequence of Contact
        The compliant contacts.

    Returns
    -------
    multibody.equations.EquationsOfMotion
        A copy with the forcing changed (``equations`` itself without contacts).

    Examples
    --------
    >>> from multibody.models.mass_spring_damper import derive
    >>> from multibody.formulation import equations_of_motion
    >>> import sympy.physics.mechanics as me
    >>> m = derive()
    >>> wall = Contact(m.P, plane=(m.O, -m.N.x), stiffness=100.0)   # a wall at x = 0
    >>> eom = with_contacts(m.kane, equations_of_motion(m.kane), [wall])
    >>> eom.forcing[0].subs({m.x: 0.01, m.v: 0, m.F: 0, m.k: 0, m.c: 0})
    -1.00000000000000
    """
    if not contacts:
        return equations
    added = generalized_forces(eom_method, equations, contacts)
    return replace(equations, forcing=sm.Matrix(equations.forcing) + added)


def contact_outputs(eom_method: Any, equations: EquationsOfMotion,
                    contacts: Sequence[Contact]) -> dict:
    """``{name: expression}``: each contact's penetration, forces, slip, energy and power.

    ``<name>_penetration``, ``<name>_normal_force``, ``<name>_friction_force``,
    ``<name>_slip_speed``, ``<name>_elastic_energy`` and
    ``<name>_dissipated_power``, in the states (ready for ``sys.outputs``).

    Parameters
    ----------
    eom_method : KanesMethod, LagrangesMethod or sympy System
        Where the inertial frame and the kinematical equations come from.
    equations : multibody.equations.EquationsOfMotion
        The equations formed without the contacts.
    contacts : sequence of Contact
        The compliant contacts.

    Returns
    -------
    dict
        ``{output name: sympy expression}``, six per contact.

    Examples
    --------
    >>> from multibody.models.mass_spring_damper import derive
    >>> from multibody.formulation import equations_of_motion
    >>> m = derive()
    >>> wall = Contact(m.P, plane=(m.O, -m.N.x), stiffness=100.0, name='wall')
    >>> list(contact_outputs(m.kane, equations_of_motion(m.kane), [wall]))[:2]
    ['wall_penetration', 'wall_normal_force']
    """
    frame = inertial_frame(eom_method)
    qdot = _qdot_map(eom_method, equations)
    found = {}
    for contact in contacts:
        parts = contact.forces(frame, qdot)
        for key in ("penetration", "normal_force", "friction_force", "slip_speed",
                    "elastic_energy", "dissipated_power"):
            found[f"{contact.name}_{key}"] = parts[key]
    return found
