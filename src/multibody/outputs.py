"""Outputs: named SymPy expressions evaluated along every trajectory.

``System(..., outputs={name: expr})`` and the live ``sys.outputs`` take
expressions of the states, the specified inputs, the constants, the time
and the state derivatives (``q'`` and ``u'``; for Lagrange's method ``q''``),
compiled with the equations (:mod:`multibody.codegen.functions`) and
evaluated at every output time of :meth:`System.integrate`: ``sys.results[name]``,
and a column of ``to_dataframe()`` and the CSV. A constant symbol that only
an output uses (a reference height ``h0``) becomes a constant of the system,
to be given in ``sys.constants``.

The helpers here build the expressions people ask for most: energies
(:func:`kinetic_energy`, :func:`gravitational_potential_energy`,
:func:`spring_potential_energy`), a point's :func:`position` and
:func:`velocity` in a frame, and the noncontributing (constraint) forces that
Kane's auxiliary speeds expose (:func:`auxiliary_reactions`, which a
:class:`~multibody.System` makes outputs by itself: ``sys.reactions``; and
:func:`constraint_forces`, for forces you name).

Examples
--------
>>> import sympy.physics.mechanics as me
>>> from multibody.models import mass_spring_damper
>>> from multibody.models.mass_spring_damper import derive
>>> m = derive()
>>> sys = mass_spring_damper()
>>> sys.outputs['energy'] = (kinetic_energy(m.N, me.Particle('p', m.P, m.m))
...                          + spring_potential_energy(m.k, m.x))
>>> _ = sys.integrate()
>>> energy = sys.results['energy']              # 1/2 k x0^2 = 2, conserved (c = 0)
>>> bool(abs(energy - 2.0).max() < 1e-7)
True
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me
from sympy.core.function import AppliedUndef

from .equations import EquationsOfMotion, symbol_name
from .errors import InputError
from .formulation.formed import auxiliary_reactions, auxiliary_zero
from .keys import SymbolDict

__all__ = ["OutputDict", "check_output", "output_symbols", "kinetic_energy",
           "gravitational_potential_energy", "spring_potential_energy", "position",
           "velocity", "constraint_forces", "auxiliary_reactions"]


def check_output(name, expr, equations: EquationsOfMotion):
    """``expr`` as a SymPy expression if it is a valid output called ``name``.

    Parameters
    ----------
    name : str
        The output's name (not a state's).
    expr : sympy expression or number
        Of the states, their derivatives, the specified inputs, constants
        and time.
    equations : multibody.equations.EquationsOfMotion
        The system's equations (its states and specified inputs).

    Returns
    -------
    sympy.Expr
        ``expr`` sympified.

    Raises
    ------
    InputError
        For a name that is not a string or is a state's name, a value that is
        not an expression, a function of time that is no state or specified
        input, or a derivative other than a state's first.

    Examples
    --------
    >>> from multibody.models.mass_spring_damper import derive
    >>> from multibody.formulation import equations_of_motion
    >>> m = derive()
    >>> check_output('power', m.F * m.v, equations_of_motion(m.kane))
    F(t)*v(t)
    """
    if not isinstance(name, str) or not name:
        raise InputError(f"an output's name must be a non-empty string, not {name!r}")
    states = {symbol_name(s) for s in equations.states}
    if name in states or name in ("time", "t"):
        raise InputError(f"the output name {name!r} is already a state's (or the time's): "
                         "choose another")
    if callable(expr) and not isinstance(expr, sm.Basic):
        raise InputError(f"outputs[{name!r}] must be a SymPy expression, not a function")
    if isinstance(expr, (me.Vector, me.Dyadic, sm.MatrixBase)):
        raise InputError(f"outputs[{name!r}] must be a scalar expression, not "
                         f"{type(expr).__name__} (give one output per component, e.g. "
                         "multibody.outputs.position)")
    try:
        value = sm.sympify(expr)
    except (sm.SympifyError, TypeError) as error:
        raise InputError(f"outputs[{name!r}] is {expr!r}: not a SymPy expression") from error
    if not isinstance(value, sm.Expr):
        raise InputError(f"outputs[{name!r}] must be a scalar expression, not "
                         f"{type(value).__name__} (give one output per component)")
    t = equations.time
    allowed = set(equations.states) | set(equations.specifieds)
    first = {s.diff(t) for s in equations.states}
    derivatives = value.atoms(sm.Derivative) - allowed
    bad = derivatives - first
    if bad:
        raise InputError(
            f"outputs[{name!r}] contains {', '.join(sorted(map(str, bad)))}: an output may "
            "use the states' first time derivatives (q', u'), not others")
    stripped = value.xreplace({d: sm.Dummy() for d in derivatives})
    # A plain symbol named like a state or input (the string 'x**2' makes
    # Symbol('x'), not x(t)) would be taken as a new constant: refused here, as
    # events refuse it, rather than asked for as a "missing constant x" later.
    named = {symbol_name(s): s for s in (*equations.states, *equations.specifieds)}
    twins = sorted(str(s) for s in value.free_symbols
                   if s.name in named and s != t and not isinstance(s, sm.Dummy))
    if twins:
        given = f" (the string {expr!r} makes plain symbols)" if isinstance(expr, str) else ""
        raise InputError(
            f"outputs[{name!r}] uses {', '.join(twins)}, which the system does not have"
            f"{given}: the system's {', '.join(str(named[n]) for n in twins)} "
            f"{'is a function' if len(twins) == 1 else 'are functions'} of time. An output "
            f"may use its states, their derivatives, specified inputs, constants and the time "
            f"{t}: build it from sys.states, e.g. sys.states[0]**2")
    unknown = stripped.atoms(AppliedUndef) - allowed
    if unknown:
        raise InputError(
            f"outputs[{name!r}] uses {', '.join(sorted(map(str, unknown)))}, a function of "
            "time that is neither a state nor a specified input of the system")
    return value


def output_symbols(outputs: Mapping, time: sm.Symbol) -> set:
    """The constant symbols ``outputs`` use (each a constant of the system).

    Parameters
    ----------
    outputs : dict
        ``{name: sympy expression}``.
    time : sympy.Symbol
        The time symbol, which is no constant.

    Returns
    -------
    set
        The free symbols but time (and SymPy's dummies).

    Examples
    --------
    >>> import sympy as sm, sympy.physics.mechanics as me
    >>> k, t, x = sm.Symbol('k'), me.dynamicsymbols._t, me.dynamicsymbols('x')
    >>> output_symbols({'force': -k * x * t}, t)
    {k}
    """
    found = set()
    for expr in outputs.values():
        found |= expr.free_symbols
    found.discard(time)
    return {s for s in found if not isinstance(s, sm.Dummy)}


class OutputDict(SymbolDict):
    """``{name: expression}``, checked on every write (see :func:`check_output`).

    Unlike the constants (checked before the next integration, as PyDy does),
    an output is new to PyDy users, so a mistake fails on the line that makes it.

    Parameters
    ----------
    equations : multibody.equations.EquationsOfMotion
        What the outputs are checked against.
    data : dict, optional
        The first items.

    Examples
    --------
    >>> from multibody.models.mass_spring_damper import derive
    >>> from multibody.formulation import equations_of_motion
    >>> m = derive()
    >>> eom = equations_of_motion(m.kane)
    >>> outputs = OutputDict(eom, {'spring': -m.k * m.x})
    >>> outputs['x'] = m.k                  # a state's name: refused on this line
    Traceback (most recent call last):
    ...
    multibody.errors.InputError: the output name 'x' is already a state's ...
    """

    def __init__(self, equations: EquationsOfMotion, data=None):
        self._equations = equations
        super().__init__(lambda key: key, data)

    def __setitem__(self, name, expr):
        super().__setitem__(name, check_output(name, expr, self._equations))


def kinetic_energy(frame: me.ReferenceFrame, *bodies) -> sm.Expr:
    """The kinetic energy of ``bodies`` (particles, rigid bodies) in ``frame``.

    SymPy's :func:`~sympy.physics.mechanics.kinetic_energy`: in terms of the
    velocities the bodies' points and frames were given.

    Parameters
    ----------
    frame : sympy.physics.mechanics.ReferenceFrame
        The frame the velocities are taken in (the inertial one).
    *bodies : sympy.physics.mechanics.Particle or RigidBody
        At least one.

    Returns
    -------
    sympy.Expr
        ``sum (m v.v / 2 + w.I.w / 2)``: an output for ``sys.outputs``.

    Raises
    ------
    InputError
        Without bodies.

    Examples
    --------
    >>> import sympy as sm, sympy.physics.mechanics as me
    >>> q, u = me.dynamicsymbols('q u'); m, g, k = sm.symbols('m g k')
    >>> N = me.ReferenceFrame('N'); O = me.Point('O')
    >>> P = O.locatenew('P', q * N.y); P.set_vel(N, u * N.y)
    >>> bob = me.Particle('bob', P, m)
    >>> kinetic_energy(N, bob)
    m*u(t)**2/2
    """
    if not bodies:
        raise InputError("kinetic_energy needs at least one body")
    return me.kinetic_energy(frame, *bodies)


def gravitational_potential_energy(gravity: me.Vector, origin: me.Point, *bodies) -> sm.Expr:
    """``-sum m (g . r)``: the potential of uniform ``gravity`` (a vector, e.g. ``-g*N.y``).

    ``r`` is each body's mass centre (a particle's point) from ``origin``.

    Parameters
    ----------
    gravity : sympy.physics.mechanics.Vector
        The acceleration of gravity, e.g. ``-g * N.y``.
    origin : sympy.physics.mechanics.Point
        Where the potential is zero.
    *bodies : sympy.physics.mechanics.Particle or RigidBody
        At least one.

    Returns
    -------
    sympy.Expr
        The potential energy.

    Raises
    ------
    InputError
        Without bodies, or for one with no mass centre or point.

    Examples
    --------
    >>> import sympy as sm, sympy.physics.mechanics as me
    >>> q, u = me.dynamicsymbols('q u'); m, g, k = sm.symbols('m g k')
    >>> N = me.ReferenceFrame('N'); O = me.Point('O')
    >>> P = O.locatenew('P', q * N.y); P.set_vel(N, u * N.y)
    >>> bob = me.Particle('bob', P, m)
    >>> gravitational_potential_energy(-g * N.y, O, bob)
    g*m*q(t)
    """
    if not bodies:
        raise InputError("gravitational_potential_energy needs at least one body")
    total = sm.S.Zero
    for body in bodies:
        point = getattr(body, "masscenter", None) or getattr(body, "point", None)
        if point is None:
            raise InputError(f"{body!r} has no mass centre or point")
        total += -body.mass * gravity.dot(point.pos_from(origin))
    return total


def spring_potential_energy(stiffness, extension) -> sm.Expr:
    """``stiffness * extension**2 / 2``: a linear (or torsional) spring's energy.

    Parameters
    ----------
    stiffness : sympy.Expr or float
        The spring constant.
    extension : sympy.Expr or float
        How far it is stretched (or turned) from rest.

    Returns
    -------
    sympy.Expr
        ``stiffness * extension**2 / 2``.

    Examples
    --------
    >>> import sympy as sm, sympy.physics.mechanics as me
    >>> spring_potential_energy(sm.Symbol('k'), me.dynamicsymbols('q'))
    k*q(t)**2/2
    """
    return sm.Rational(1, 2) * sm.sympify(stiffness) * sm.sympify(extension) ** 2


def _components(vector: me.Vector, frame: me.ReferenceFrame, name: str) -> dict:
    return {f"{name}_{axis}": vector.dot(unit)
            for axis, unit in zip("xyz", (frame.x, frame.y, frame.z))}


def position(point: me.Point, origin: me.Point, frame: me.ReferenceFrame,
             name: str | None = None) -> dict:
    """``{name_x, name_y, name_z}``: ``point``'s position from ``origin``, measured in ``frame``.

    Parameters
    ----------
    point, origin : sympy.physics.mechanics.Point
        The point, and where it is measured from.
    frame : sympy.physics.mechanics.ReferenceFrame
        Whose axes the components are along.
    name : str, optional
        The outputs' prefix; default the point's name.

    Returns
    -------
    dict
        Three outputs, for ``sys.outputs.update(...)``.

    Examples
    --------
    >>> import sympy.physics.mechanics as me
    >>> q = me.dynamicsymbols('q'); N = me.ReferenceFrame('N'); O = me.Point('O')
    >>> position(O.locatenew('P', q * N.x), O, N, 'P')
    {'P_x': q(t), 'P_y': 0, 'P_z': 0}
    """
    return _components(point.pos_from(origin), frame, name or point.name)


def velocity(point: me.Point, frame: me.ReferenceFrame, name: str | None = None,
             express_in: me.ReferenceFrame | None = None) -> dict:
    """``{name_vx, name_vy, name_vz}``: ``point``'s velocity in ``frame``.

    Measured along ``express_in``'s axes (default ``frame``'s).

    Parameters
    ----------
    point : sympy.physics.mechanics.Point
        A point whose velocity in ``frame`` is set or can be found.
    frame : sympy.physics.mechanics.ReferenceFrame
        The frame the velocity is taken in.
    name : str, optional
        The outputs' prefix; default the point's name.
    express_in : sympy.physics.mechanics.ReferenceFrame, optional
        Whose axes the components are along.

    Returns
    -------
    dict
        Three outputs, for ``sys.outputs.update(...)``.

    Examples
    --------
    >>> import sympy as sm, sympy.physics.mechanics as me
    >>> q, u = me.dynamicsymbols('q u'); m, g, k = sm.symbols('m g k')
    >>> N = me.ReferenceFrame('N'); O = me.Point('O')
    >>> P = O.locatenew('P', q * N.y); P.set_vel(N, u * N.y)
    >>> bob = me.Particle('bob', P, m)
    >>> velocity(P, N)
    {'P_vx': 0, 'P_vy': u(t), 'P_vz': 0}
    """
    vector = point.vel(frame)
    axes = express_in or frame
    name = name or point.name
    return {f"{name}_v{axis}": vector.dot(unit)
            for axis, unit in zip("xyz", (axes.x, axes.y, axes.z))}


def constraint_forces(kane: me.KanesMethod, forces, names=None) -> dict:
    """The noncontributing forces that Kane's auxiliary speeds expose, as outputs.

    Give ``KanesMethod(..., u_auxiliary=[...])`` an auxiliary speed per
    constraint force, apply the unknown forces (specified-like functions of
    time, e.g. ``me.dynamicsymbols('R')``) in the loads on the auxiliary
    directions; ``kane.auxiliary_eqs`` are then linear in them. This solves
    them for ``forces``: expressions of the states and the speed derivatives.
    A :class:`~multibody.System` does this by itself (:attr:`System.reactions`,
    :func:`auxiliary_reactions`); this names them as you choose. The
    auxiliary speeds are zero in the result, as in the motion.

    Parameters
    ----------
    kane : KanesMethod
        With ``kanes_equations()`` done and ``u_auxiliary`` given.
    forces : list
        The force symbols, one per auxiliary equation.
    names : list of str, optional
        Output names; default the forces' names.

    Returns
    -------
    dict
        ``{name: expression}``, ready for ``sys.outputs.update(...)``.

    Raises
    ------
    InputError
        Without auxiliary speeds, with a force count other than theirs, or
        forces the auxiliary equations do not determine.

    Examples
    --------
    A particle on a frictionless floor: the floor's normal force exposed by
    an auxiliary speed along ``N.y`` is its weight.

    >>> import sympy as sm, sympy.physics.mechanics as me
    >>> x, v, ua, R = me.dynamicsymbols('x v ua R')
    >>> m, g = sm.symbols('m g')
    >>> N = me.ReferenceFrame('N'); O = me.Point('O'); O.set_vel(N, 0)
    >>> P = O.locatenew('P', x * N.x); P.set_vel(N, v * N.x + ua * N.y)
    >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v], u_auxiliary=[ua])
    >>> _ = kane.kanes_equations([me.Particle('p', P, m)],
    ...                          [(P, -m * g * N.y + R * N.y)])
    >>> constraint_forces(kane, [R], ['normal'])
    {'normal': g*m}
    """
    forces = list(forces)
    try:
        equations = sm.Matrix(kane.auxiliary_eqs).xreplace(auxiliary_zero(kane))
    except ValueError as error:
        raise InputError(f"constraint_forces needs auxiliary speeds: {error}") from error
    if len(equations) != len(forces):
        raise InputError(f"there are {len(equations)} auxiliary equations for {len(forces)} "
                         "forces: give one force per auxiliary speed")
    coefficients, rest = sm.linear_eq_to_matrix(list(equations), forces)
    if coefficients.det() == 0:
        raise InputError("the auxiliary equations do not determine these forces (their "
                         "coefficient matrix is singular)")
    solution = coefficients.LUsolve(rest)
    names = names or [symbol_name(f) for f in forces]
    return dict(zip(names, solution))


def evaluate_along(functions, engine, times, states, p, plan, needs_derivatives: bool
                   ) -> np.ndarray:
    """The outputs at every row of ``states`` (used by :meth:`System.integrate`).

    The state derivatives come from the engine's rhs at each time, only if an
    output uses them; inputs given by callbacks are called at each time.
    """
    n = len(times)
    derivatives = np.zeros_like(states)
    # The outputs use none of the event functions' numbers c (compiled with
    # them), but a NumPy function still takes them all.
    unused = np.zeros(functions.n_c)
    if not plan.callbacks and not needs_derivatives:
        # Inputs that are constants or compiled expressions: nothing per time here.
        r_all = np.tile(np.asarray(plan.constant, dtype=float), (n, 1))
        return functions.outputs(times, states, derivatives, p, r_all, unused)
    r_all = np.empty((n, len(plan.symbols)))
    for i, (t, x) in enumerate(zip(times, states)):
        r = plan.values(x, t)
        r_all[i] = r
        if needs_derivatives:
            derivatives[i] = engine.rhs(t, x, p, r)
    return functions.outputs(times, states, derivatives, p, r_all, unused)
