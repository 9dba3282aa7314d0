"""Rigid impacts: the :class:`Impact` a user sets, and its laws in a model's symbols.

An :class:`Impact` is a unilateral contact between a point and a plane fixed
in the inertial frame, or between two points kept at least ``distance``
apart (spheres whose radii add to it). :func:`impact_laws` turns each into
the SymPy expressions a run needs (:class:`ImpactLaw`): the gap, the normal
speed and its Jacobian, the impulse maps, and the plane's tangent rows a
resting contact sticks with (:mod:`.modes` holds it). With ``v_n = J u`` the
normal speed, ``G = Jᵀ`` the generalized direction of a normal impulse and
``M`` the mass matrix, an impulse ``Λ`` changes the speeds by ``M⁻¹ G Λ``;
Newton's law ``v_n⁺ = -e v_n⁻`` gives ``Λ = -(1 + e) v_n⁻ / (J M⁻¹ Jᵀ)``.
With Kane's dependent speeds the impulse acts in the independent ones
(:func:`impulse_directions`), so the speeds after it keep the constraints.
With friction ``mu > 0`` (point and plane), the tangential impulse opposes
the slip before the impact: the impulse that stops the slip if it lies in
the friction cone (sticking), else ``mu`` times the normal one (sliding).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import sympy as sm
import sympy.physics.mechanics as me

from ..equations import EquationsOfMotion
from ..errors import InputError

__all__ = ["Impact", "ImpactLaw", "checked_contacts", "impact_laws", "impulse_directions",
           "inertial_frame", "laws_of"]


class Impact:
    """A rigid unilateral contact: a point on a fixed plane, or two spheres.

    Parameters
    ----------
    point : sympy.physics.mechanics.Point or (Point, Point)
        The point that meets the plane, or the centres of two spheres.
    plane : (Point, normal), optional
        A point of the plane and its unit normal (a Vector, or its three
        components in the inertial frame), both fixed in the inertial
        frame; the gap ``(P - A)·n`` stays ``>= 0``.
    distance : number or sympy.Expr, optional
        For two points: the sum of the radii; the gap ``|P2 - P1| - d`` stays
        ``>= 0``.
    restitution : number or sympy.Expr
        Newton's coefficient ``e`` in [0, 1]: the normal speed after an
        impact is ``-e`` times the one before.
    friction : number or sympy.Expr, default 0
        Coulomb's coefficient on the impulse (point and plane only).
    name : str, optional
        How ``results.events`` calls the contact; default ``P``'s name
        (``P1-P2`` for a pair).

    Raises
    ------
    InputError
        For a point that is not a Point, neither or both of ``plane`` and
        ``distance`` (a plane with two points, a distance with one), a
        restitution outside [0, 1], a negative friction (or friction for a
        pair), a distance that is not positive, or a name that is not a string.

    Notes
    -----
    Constants in ``plane``, ``distance``, ``restitution`` and ``friction`` may
    be symbols of the system (set in ``sys.constants``, checked at the run).

    Examples
    --------
    >>> import sympy.physics.mechanics as me
    >>> N = me.ReferenceFrame('N'); O = me.Point('O'); z = me.dynamicsymbols('z')
    >>> P = O.locatenew('P', z * N.z)
    >>> Impact(P, plane=(O, N.z), restitution=0.5)
    Impact(P, plane=(O, N.z), restitution=0.5, friction=0)
    """

    def __init__(self, point: Any, plane: tuple | None = None, *, distance: Any = None,
                 restitution: Any, friction: Any = 0.0, name: str | None = None) -> None:
        pair = isinstance(point, (tuple, list))
        points = tuple(point) if pair else (point,)
        if pair and len(points) != 2:
            raise InputError(f"Impact((P1, P2), distance=d) takes two points, not {len(points)}")
        for p in points:
            if not isinstance(p, me.Point):
                raise InputError(f"an Impact's point must be a sympy.physics.mechanics.Point, "
                                 f"not {p!r}")
        if pair == (distance is None) or (plane is not None) == pair:
            raise InputError("give Impact(P, plane=(point_on_plane, normal), ...) for a point "
                             "and a fixed plane, or Impact((P1, P2), distance=d, ...) for two "
                             "spheres")
        self.points = points
        #: The constants of its points' positions, known once its laws are made.
        self._geometry_symbols: frozenset = frozenset()
        self.plane_point: me.Point | None = None
        self.normal: tuple | None = None
        if plane is not None:
            try:
                anchor, normal = plane
            except (TypeError, ValueError) as error:
                raise InputError(f"plane must be (point_on_plane, normal), not {plane!r}") \
                    from error
            if not isinstance(anchor, me.Point):
                raise InputError(f"the plane's first item must be a Point on it, not {anchor!r}")
            self.plane_point = anchor
            self._normal_given = normal
            self.normal = None   # components, set against the inertial frame by impact_laws
        self.distance = None if distance is None else _number(distance, "distance")
        self.restitution = _number(restitution, "restitution")
        self.friction = _number(friction, "friction")
        if pair and self.friction.is_zero is not True:
            raise InputError("friction is for Impact(P, plane=...); a pair of spheres "
                             "takes restitution only")
        self.name = name if name is not None else "-".join(p.name for p in points)
        if not isinstance(self.name, str):
            raise InputError(f"an Impact's name must be a string, not {name!r}")
        self.check_numbers({})
        if plane is not None and not isinstance(normal, me.Vector):
            self.normal = _components(normal)
            self._check_normal(self.normal, {})

    def __repr__(self) -> str:
        if self.plane_point is not None:
            normal = self._normal_given
            where = f"{self.points[0].name}, plane=({self.plane_point.name}, {normal})"
        else:
            pair = f"{self.points[0].name}, {self.points[1].name}"
            where = f"({pair}), distance={_show(self.distance)}"
        friction = f", friction={_show(self.friction)}" if self.plane_point is not None else ""
        return f"Impact({where}, restitution={_show(self.restitution)}{friction})"

    def symbols(self) -> set:
        """The constants the contact uses (with its points' geometry, once its laws are made).

        Returns
        -------
        set
            SymPy symbols, to be given in ``sys.constants``.

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); z = me.dynamicsymbols('z')
        >>> e = sm.Symbol('e')
        >>> Impact(O.locatenew('P', z * N.z), plane=(O, N.z), restitution=e).symbols()
        {e}
        """
        found: set = set(self._geometry_symbols)
        for value in (self.distance, self.restitution, self.friction, *(self.normal or ())):
            if isinstance(value, sm.Basic):
                found |= value.free_symbols
        return found

    def check_numbers(self, constants: dict) -> None:
        """Check ``e`` in [0, 1], ``mu >= 0``, ``d > 0`` and a unit normal, with ``constants``.

        Parameters
        ----------
        constants : dict
            ``{symbol: value}`` for the symbols among them (those not given
            are not checked).

        Raises
        ------
        InputError
            Naming the contact and the value out of range.

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); z = me.dynamicsymbols('z')
        >>> e = sm.Symbol('e')
        >>> bounce = Impact(O.locatenew('P', z * N.z), plane=(O, N.z), restitution=e)
        >>> bounce.check_numbers({e: 1.5})
        Traceback (most recent call last):
        ...
        multibody.errors.InputError: the Impact 'P' has restitution 1.5: e must be in [0, 1] ...
        """
        constants = {k: sm.Float(float(v)) for k, v in constants.items()}
        def value(x: Any) -> float | None:
            x = sm.sympify(x).xreplace(constants)
            return float(x) if x.is_number else None
        e = value(self.restitution)
        if e is not None and not 0.0 <= e <= 1.0:
            raise InputError(f"the Impact {self.name!r} has restitution {e:g}: e must be in "
                             "[0, 1] (1: elastic, 0: plastic)")
        mu = value(self.friction)
        if mu is not None and mu < 0.0:
            raise InputError(f"the Impact {self.name!r} has friction {mu:g}: mu must be >= 0")
        if self.distance is not None:
            d = value(self.distance)
            if d is not None and d < 0.0:
                raise InputError(f"the Impact {self.name!r} has distance {d:g}: the sum of "
                                 "the radii must be >= 0")
        if self.normal is not None:
            self._check_normal(self.normal, constants)

    def _check_normal(self, normal: tuple, constants: dict) -> None:
        values = [sm.sympify(c).xreplace(constants) for c in normal]
        if not all(v.is_number for v in values):
            return
        norm = float(sm.sqrt(sum(v**2 for v in values)))
        if norm == 0.0:
            raise InputError(f"the Impact {self.name!r} has a zero normal: give the plane's "
                             "unit normal")
        if abs(norm - 1.0) > 1e-12:
            raise InputError(f"the Impact {self.name!r} has a normal of length {norm:.12g}: "
                             "give the plane's unit normal (divide it by its length)")


def _show(value: Any) -> str:
    return f"{float(value):g}" if getattr(value, "is_number", False) else str(value)


def _number(value: Any, what: str) -> sm.Expr:
    try:
        expr = sm.sympify(value)
    except (sm.SympifyError, TypeError) as error:
        raise InputError(f"an Impact's {what} must be a number or a constant symbol, "
                         f"not {value!r}") from error
    from sympy.core.function import AppliedUndef

    if isinstance(expr, sm.Expr) and (expr.atoms(AppliedUndef) or expr.atoms(sm.Derivative)):
        raise InputError(f"an Impact's {what} must be a number or a constant symbol, not "
                         f"{value!r}, which changes in time")
    if not isinstance(expr, sm.Expr) or expr.has(sm.zoo, sm.nan, sm.oo):
        raise InputError(f"an Impact's {what} must be a finite number or a constant symbol, "
                         f"not {value!r}")
    return expr


def _components(normal: Any) -> tuple:
    try:
        values = tuple(sm.sympify(c) for c in normal)
    except (TypeError, sm.SympifyError) as error:
        raise InputError(f"a plane's normal must be a Vector or three components, not "
                         f"{normal!r}") from error
    if len(values) != 3:
        raise InputError(f"a plane's normal has three components, not {len(values)}")
    return values


def as_contact_list(value: Any) -> list:
    """What ``sys.contacts = value`` keeps: a list (one contact, or None for none).

    Parameters
    ----------
    value : Impact, Contact, iterable of them, or None
        What was assigned.

    Returns
    -------
    list
        The contacts (not checked yet: see :func:`checked_contacts`).

    Raises
    ------
    InputError
        For a value that is neither a contact, None nor iterable.

    Examples
    --------
    >>> import sympy.physics.mechanics as me
    >>> N = me.ReferenceFrame('N'); O = me.Point('O'); z = me.dynamicsymbols('z')
    >>> bounce = Impact(O.locatenew('P', z * N.z), plane=(O, N.z), restitution=0.5)
    >>> as_contact_list(bounce), as_contact_list(None)
    ([Impact(P, plane=(O, N.z), restitution=0.5, friction=0)], [])
    """
    from .compliant import Contact

    if value is None:
        return []
    if isinstance(value, (Impact, Contact)):
        return [value]
    try:
        return list(value)
    except TypeError as error:
        raise InputError(f"sys.contacts must be a list of Impact or Contact, not {value!r}"
                         ) from error


def checked_contacts(system: Any, value: Any) -> list[Impact]:
    """``sys.contacts`` checked (Impacts and Contacts, named apart): its Impacts.

    The Impacts' laws are :func:`laws_of`'s, derived once the compliant
    contacts' loads are in the equations (the System does both).

    Parameters
    ----------
    system : multibody.System
        The system they are for.
    value : Impact, Contact, iterable of them, or None
        What was assigned to ``sys.contacts``.

    Returns
    -------
    list of Impact
        The Impacts among them.

    Raises
    ------
    InputError
        For an item that is no Impact or Contact, or two with one name.

    Examples
    --------
    >>> import sympy.physics.mechanics as me
    >>> N = me.ReferenceFrame('N'); O = me.Point('O'); z = me.dynamicsymbols('z')
    >>> bounce = Impact(O.locatenew('P', z * N.z), plane=(O, N.z), restitution=0.5)
    >>> checked_contacts(None, [bounce])
    [Impact(P, plane=(O, N.z), restitution=0.5, friction=0)]
    """
    from .compliant import Contact

    contacts = as_contact_list(value)
    names: set = set()
    for contact in contacts:
        if not isinstance(contact, (Impact, Contact)):
            raise InputError(f"sys.contacts must be a list of multibody.contact.Impact or "
                             f"Contact, not {contact!r}")
        if contact.name in names:
            raise InputError(f"two contacts are named {contact.name!r}: give each its own "
                             "name= so that sys.results.events and the outputs tell them apart")
        names.add(contact.name)
    return [contact for contact in contacts if isinstance(contact, Impact)]


def laws_of(system: Any, contacts: list[Impact]) -> list[ImpactLaw]:
    """The contacts' :class:`ImpactLaw` for the System, derived once.

    Parameters
    ----------
    system : multibody.System
        The system (its equations, and the cache the laws are kept in).
    contacts : list of Impact
        Its Impacts.

    Returns
    -------
    list of ImpactLaw
        One per contact: its gap, normal speed and impulse's effect.

    Raises
    ------
    InputError
        For a contact point the model does not locate.

    Examples
    --------
    >>> from multibody.models import bouncing_ball
    >>> sys = bouncing_ball()
    >>> len(laws_of(sys, sys.contacts))
    1
    """
    key = ("contact laws", tuple(id(c) for c in contacts))
    cache = system._analysis
    if key not in cache:
        cache[key] = (contacts, impact_laws(system.equations, system.eom_method, contacts))
    return cache[key][1]


def inertial_frame(eom_method: Any) -> me.ReferenceFrame:
    """The inertial frame of a KanesMethod, LagrangesMethod or sympy System."""
    for name in ("_inertial", "inertial", "frame"):
        frame = getattr(eom_method, name, None)
        if isinstance(frame, me.ReferenceFrame):
            return frame
    raise InputError(f"no inertial frame found in {type(eom_method).__name__}: contacts "
                     "need the frame their plane is fixed in")


@dataclass
class ImpactLaw:
    """One contact's expressions in the model's symbols (the states, constants and time).

    ``gap`` (``>= 0`` apart), ``normal_speed`` ``v_n``, its Jacobian
    ``jacobian`` in the speeds (``v_n = J u``), ``bias`` (``dv_n/dt = J u' +
    bias``), and the speeds after an impact, ``bounce`` (Newton's law with
    ``e``) and ``plastic`` (``e = 0``), each followed by the normal impulse.
    With friction and a normal of numbers, ``tangents`` (rows: the
    tangential speeds' Jacobian along a basis of the plane, those the model
    can move in) and ``tangent_bias``: a resting contact then sticks.
    """

    impact: Impact
    gap: sm.Expr
    normal_speed: sm.Expr
    jacobian: sm.Matrix
    bias: sm.Expr
    bounce: list
    plastic: list
    tangents: sm.Matrix | None = None
    tangent_bias: list | None = None

    @property
    def name(self) -> str:
        return self.impact.name


def impact_laws(equations: EquationsOfMotion, eom_method: Any,
                contacts: list[Impact]) -> list[ImpactLaw]:
    """Each contact's :class:`ImpactLaw` for ``equations``.

    Raises
    ------
    InputError
        A point not in the model (its position or velocity is not known in
        the model's coordinates and speeds), a normal fixed in no frame of
        it, or a constrained system.
    """
    frame = inertial_frame(eom_method)
    t = equations.time
    u = sm.Matrix(equations.speeds)
    rule = {q.diff(t): kin for q, kin in zip(equations.coordinates, equations.kinematics)}
    M, _ = _expanded(equations)
    impulse = impulse_directions(equations, M)
    states = set(equations.states)
    laws = []
    for contact in contacts:
        basis, n, local = _basis(contact, frame)
        position, velocity = _kinematics(contact, frame, basis, rule, states, t)
        if contact.plane_point is not None:
            gap = (position.T * n)[0]
        else:
            gap = sm.sqrt((position.T * position)[0]) - contact.distance
            n = position / sm.sqrt((position.T * position)[0])
        vn = (velocity.T * n)[0]
        V = velocity.jacobian(u)               # the point's velocity is V u (+ time terms)
        J = (n.T * V)                          # row: v_n = J u
        bias = _bias(vn, equations)
        # M⁻¹ G: the speeds' change per unit impulse (G = Jᵀ without constraints).
        w = M.LUsolve(impulse(J))[:len(u), :]
        W = (J * w)[0]                         # 1 / m_eff
        e = contact.restitution

        bounce, plastic = _newton(u, w, W, vn, e), _newton(u, w, W, vn, sm.S.Zero)
        # A length in the point's position only (a spoke) is a constant of the system too.
        contact._geometry_symbols = frozenset((gap.free_symbols | vn.free_symbols) - {t})
        law = ImpactLaw(contact, gap, vn, J, bias, bounce, plastic)
        if contact.friction.is_zero is not True:
            change = M.LUsolve(impulse(V))[:len(u), :]
            law.bounce = _with_friction(contact, velocity, n, vn, V, change, u, e)
            law.plastic = _with_friction(contact, velocity, n, vn, V, change, u, sm.S.Zero)
            if local:                          # the plane's own directions: it can stick
                rows = [V[i, :] for i in (1, 2) if any(sm.simplify(c) != 0 for c in V[i, :])]
                if rows:
                    law.tangents = sm.Matrix.vstack(*rows)
                    law.tangent_bias = [_bias((row * u)[0], equations) for row in rows]
        laws.append(law)
    return laws


def _basis(contact: Impact, frame: me.ReferenceFrame
           ) -> tuple[list[me.Vector], sm.Matrix, bool]:
    """Three orthonormal directions to take components in, the normal's, and if local.

    Local: the normal first, then two directions of the plane (the other
    axes of the frame whose axis the normal is, or computed from a normal
    of numbers), which friction needs. Else the inertial axes.
    """
    axes = [frame.x, frame.y, frame.z]
    if contact.plane_point is None:
        return axes, sm.Matrix([1, 0, 0]), False
    given = contact._normal_given
    if isinstance(given, me.Vector):
        components = _normal_components(contact, frame)
        parts = given.args
        if len(parts) == 1:
            column, owner = parts[0]
            ones = [i for i, c in enumerate(column) if c != 0]
            if len(ones) == 1 and column[ones[0]] == 1:
                own = [owner.x, owner.y, owner.z]
                i = ones[0]
                # Right-handed: n, then the next two axes in cyclic order.
                return [own[i], own[(i + 1) % 3], own[(i + 2) % 3]], sm.Matrix([1, 0, 0]), True
    else:
        assert contact.normal is not None
        components = contact.normal
    if all(sm.sympify(c).is_number for c in components):
        n = sm.Matrix(components)
        t1, t2 = _plane_basis(n)
        vectors = [sum((c * a for c, a in zip(v, axes)), 0 * frame.x) for v in (n, t1, t2)]
        return vectors, sm.Matrix([1, 0, 0]), True
    return axes, sm.Matrix(components), False


def impulse_directions(equations: EquationsOfMotion, M: sm.Matrix
                       ) -> Callable[[sm.Matrix], sm.Matrix]:
    """``G(R)``: the generalized impulse (rows of ``M``) of impulses along rows ``R`` (v = R u).

    Without constraints ``G = Rᵀ``. With dependent speeds (Kane's), the
    first rows of ``M`` are the dynamics in the independent speeds and the
    last the velocity constraints' (``C u' + ...``): ``G = [(R B)ᵀ; 0]`` with
    ``u = B u_i`` (``B`` from ``C u = 0``), so the speeds after an impulse
    keep the constraints (the constrained mass matrix).

    Raises
    ------
    InputError
        Constraints whose dependent speeds are not known (Lagrange's
        multipliers), or a mass matrix of another layout.
    """
    speeds = list(equations.speeds)
    if not equations.constrained and not equations.n_extra:
        return lambda R: R.T
    dependent = list(equations.dependent_speeds or ())
    C = sm.Matrix(equations.velocity_constraints).jacobian(speeds) \
        if len(equations.velocity_constraints) else sm.zeros(0, len(speeds))
    if equations.n_extra or not dependent or C.rows != len(dependent):
        raise InputError(
            "Impact takes systems with constraints through Kane's dependent speeds "
            "(KanesMethod(u_dependent=..., velocity_constraints=...)); this one's constraints "
            "have Lagrange multipliers or no dependent speeds named")
    independent = [s for s in speeds if s not in dependent]
    n_i = len(independent)
    rows = M[n_i:, :]
    if any(sm.simplify(a - b) != 0 and sm.simplify(a + b) != 0 for a, b in zip(rows, C)):
        raise InputError("the mass matrix's last rows are not the velocity constraints': "
                         "Impact cannot keep the constraints in this form")
    columns_d = [speeds.index(s) for s in dependent]
    columns_i = [speeds.index(s) for s in independent]
    A = -C[:, columns_d].LUsolve(C[:, columns_i])          # u_d = A u_i
    B = sm.zeros(len(speeds), n_i)
    for k, column in enumerate(columns_i):
        B[column, k] = 1
    for k, column in enumerate(columns_d):
        B[column, :] = A[k, :]
    return lambda R: (R * B).T.col_join(sm.zeros(len(dependent), R.rows))


def _plane_basis(n: sm.Matrix) -> list[sm.Matrix]:
    """Two unit vectors of the plane normal to ``n`` (numbers): a basis for its friction."""
    import numpy as np

    normal = np.array([float(c) for c in n])
    axis = np.eye(3)[int(np.argmin(np.abs(normal)))]
    t1 = np.cross(normal, axis)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(normal, t1)
    # Exact zeros where the numbers give them, so a planar model's unused row drops out.
    return [sm.Matrix([sm.Float(c) if abs(c) > 1e-15 else 0 for c in t]) for t in (t1, t2)]


def _newton(u: sm.Matrix, w: sm.Matrix, W: sm.Expr, vn: sm.Expr, e: sm.Expr) -> list:
    """The speeds after a frictionless impact, then the normal impulse."""
    impulse = -(1 + e) * vn / W
    return [*(u + w * impulse), impulse]


def _bias(vn: sm.Expr, equations: EquationsOfMotion) -> sm.Expr:
    """``dv_n/dt - J u'``: the part of the normal acceleration the speeds' rates leave out."""
    dummies = {s: sm.Dummy(str(s)) for s in equations.states}
    back = {d: s for s, d in dummies.items()}
    plain = vn.xreplace(dummies)
    rate = plain.diff(equations.time)
    for q, kin in zip(equations.coordinates, equations.kinematics):
        rate += plain.diff(dummies[q]) * sm.sympify(kin).xreplace(dummies)
    return rate.xreplace(back)


def _with_friction(contact: Impact, velocity: sm.Matrix, n: sm.Matrix, vn: sm.Expr,
                   V: sm.Matrix, MinvVt: sm.Matrix, u: sm.Matrix, e: sm.Expr) -> list:
    """The speeds after an impact with Coulomb friction on the impulse, then the normal one.

    The tangential impulse acts against the slip ``v_t`` before the impact
    (unit ``t``): sticking (the slip stopped) if that impulse is within
    ``mu`` times the normal one, else sliding (``-mu`` times it).
    """
    mu = contact.friction
    vt = velocity - n * vn
    slip = sm.sqrt((vt.T * vt)[0])
    tangent = vt / slip
    K = V * MinvVt                             # impulse (inertial comps) -> velocity change
    w_nn = (n.T * K * n)[0]
    w_nt = (n.T * K * tangent)[0]
    w_tt = (tangent.T * K * tangent)[0]
    det = w_nn * w_tt - w_nt**2
    target_n = -(1 + e) * vn
    stick_n = (target_n * w_tt + slip * w_nt) / det
    stick_t = (-slip * w_nn - target_n * w_nt) / det
    slide_n = target_n / (w_nn - mu * w_nt)
    slide_t = -mu * slide_n

    def speeds(normal: sm.Expr, tangential: sm.Expr) -> list:
        return [*(u + MinvVt * (n * normal + tangent * tangential)), normal]
    frictionless = [*(u + MinvVt * n * (target_n / w_nn)), target_n / w_nn]
    stick, slide = speeds(stick_n, stick_t), speeds(slide_n, slide_t)
    sticks = sm.Abs(stick_t) <= mu * stick_n
    return [sm.Piecewise((a, sm.Eq(slip, 0)), (b, sticks), (c, True))
            for a, b, c in zip(frictionless, stick, slide)]


def _expanded(equations: EquationsOfMotion) -> tuple[sm.Matrix, sm.Matrix]:
    """The mass matrix and forcing with the intermediates of the program substituted."""
    M, F = sm.Matrix(equations.mass_matrix), sm.Matrix(equations.forcing)
    if equations.program:
        values: dict = {}
        for symbol, expr in equations.program:
            values[symbol] = sm.sympify(expr).xreplace(values)
        M, F = M.xreplace(values), F.xreplace(values)
    return M, F


def _kinematics(contact: Impact, frame: me.ReferenceFrame, basis: list, rule: dict,
                states: set, t: sm.Symbol) -> tuple[sm.Matrix, sm.Matrix]:
    """Position (from the plane's point, or P1) and velocity, their components along ``basis``."""
    points = contact.points
    base = contact.plane_point if contact.plane_point is not None else points[0]
    tip = points[0] if contact.plane_point is not None else points[1]
    try:
        position = tip.pos_from(base)
    except ValueError as error:
        raise InputError(f"the point {tip.name} of the Impact {contact.name!r} is not "
                         f"connected to {base.name}: it is not in the model") from error
    r = sm.Matrix([position.dot(axis) for axis in basis])
    try:
        velocities = [p.vel(frame) for p in (tip, base)] if contact.plane_point is None \
            else [tip.vel(frame)]
    except ValueError as error:
        raise InputError(f"the velocity of the point of the Impact {contact.name!r} in "
                         f"{frame.name} is not known: it is not in the model") from error
    v = velocities[0] - (velocities[1] if len(velocities) > 1 else 0 * frame.x)
    v = sm.Matrix([v.dot(axis) for axis in basis]).xreplace(rule)
    from sympy.core.function import AppliedUndef

    for what, expr in (("position", r), ("velocity", v)):
        functions = expr.atoms(AppliedUndef) | expr.atoms(sm.Derivative)
        unknown = {f for f in functions if f not in states}
        if unknown:
            raise InputError(
                f"the {what} of the Impact {contact.name!r} uses "
                f"{', '.join(sorted(map(str, unknown)))}, which is not a state of the system: "
                "its point is not in the model")
    if contact.plane_point is not None:
        anchor = contact.plane_point.vel(frame) if _has_velocity(contact.plane_point, frame) \
            else None
        if anchor is not None and sm.Matrix([anchor.dot(a) for a in
                                             (frame.x, frame.y, frame.z)]).xreplace(rule) \
                .applyfunc(sm.simplify) != sm.zeros(3, 1):
            raise InputError(f"the plane of the Impact {contact.name!r} moves in "
                             f"{frame.name}: its point must be fixed in the inertial frame")
    return r, v


def _has_velocity(point: me.Point, frame: me.ReferenceFrame) -> bool:
    try:
        point.vel(frame)
        return True
    except ValueError:
        return False


def _normal_components(contact: Impact, frame: me.ReferenceFrame) -> tuple:
    normal = contact._normal_given
    try:
        components = tuple(normal.dot(axis) for axis in (frame.x, frame.y, frame.z))
    except ValueError as error:
        raise InputError(f"the normal of the Impact {contact.name!r} is in a frame not "
                         f"oriented relative to {frame.name}") from error
    for c in components:
        if c.atoms(sm.Function) or c.atoms(sm.Derivative):
            raise InputError(f"the normal of the Impact {contact.name!r} turns with the "
                             f"model: the plane must be fixed in {frame.name}")
    contact.normal = components
    contact._check_normal(components, {})
    return components
