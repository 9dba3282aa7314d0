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

import warnings
from collections.abc import Mapping

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me
from sympy.core.function import AppliedUndef

from .equations import EquationsOfMotion, symbol_name
from .errors import InputError
from .keys import SymbolDict

__all__ = ["OutputDict", "check_output", "output_symbols", "kinetic_energy",
           "gravitational_potential_energy", "spring_potential_energy", "position",
           "velocity", "constraint_forces", "auxiliary_reactions"]


def check_output(name, expr, equations: EquationsOfMotion):
    """``expr`` as a SymPy expression if it is a valid output called ``name``.

    Raises
    ------
    InputError
        For a name that is not a string or is a state's name, a value that is
        not an expression, a function of time that is no state or specified
        input, or a derivative other than a state's first.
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
    unknown = stripped.atoms(AppliedUndef) - allowed
    if unknown:
        raise InputError(
            f"outputs[{name!r}] uses {', '.join(sorted(map(str, unknown)))}, a function of "
            "time that is neither a state nor a specified input of the system")
    return value


def output_symbols(outputs: Mapping, time: sm.Symbol) -> set:
    """The constant symbols ``outputs`` use (each a constant of the system)."""
    found = set()
    for expr in outputs.values():
        found |= expr.free_symbols
    found.discard(time)
    return {s for s in found if not isinstance(s, sm.Dummy)}


class OutputDict(SymbolDict):
    """``{name: expression}``, checked on every write (see :func:`check_output`).

    Unlike the constants (checked before the next integration, as PyDy does),
    an output is new to PyDy users, so a mistake fails on the line that makes it.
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
    """
    if not bodies:
        raise InputError("kinetic_energy needs at least one body")
    return me.kinetic_energy(frame, *bodies)


def gravitational_potential_energy(gravity: me.Vector, origin: me.Point, *bodies) -> sm.Expr:
    """``-sum m (g . r)``: the potential of uniform ``gravity`` (a vector, e.g. ``-g*N.y``).

    ``r`` is each body's mass centre (a particle's point) from ``origin``.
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
    """``stiffness * extension**2 / 2``: a linear (or torsional) spring's energy."""
    return sm.Rational(1, 2) * sm.sympify(stiffness) * sm.sympify(extension) ** 2


def _components(vector: me.Vector, frame: me.ReferenceFrame, name: str) -> dict:
    return {f"{name}_{axis}": vector.dot(unit)
            for axis, unit in zip("xyz", (frame.x, frame.y, frame.z))}


def position(point: me.Point, origin: me.Point, frame: me.ReferenceFrame,
             name: str | None = None) -> dict:
    """``{name_x, name_y, name_z}``: ``point``'s position from ``origin``, measured in ``frame``.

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
    """
    vector = point.vel(frame)
    axes = express_in or frame
    name = name or point.name
    return {f"{name}_v{axis}": vector.dot(unit)
            for axis, unit in zip("xyz", (axes.x, axes.y, axes.z))}


def auxiliary_zero(kane: me.KanesMethod) -> dict:
    """``{u_aux: 0, u_aux': 0}``: Kane's auxiliary speeds are zero in the motion."""
    aux = list(getattr(kane, "_uaux", None) or ())
    t = me.dynamicsymbols._t
    return {**dict.fromkeys(aux, sm.S.Zero), **{ua.diff(t): sm.S.Zero for ua in aux}}


def auxiliary_reactions(kane: me.KanesMethod, states, specifieds) -> tuple:
    """The noncontributing forces a formed KanesMethod's auxiliary speeds expose.

    Kane's auxiliary equation of each auxiliary speed ``u_a`` is ``F_a + F*_a``
    with the speed at zero (``kane.auxiliary_eqs``); the constraint supplies
    the rest. Where the loads carry unknown forces (functions of time that
    are in the auxiliary equations only, as ``R(t)`` along a rod), one per
    auxiliary speed, the equations are solved for them and each is named as
    the force (``'R'``). Along an auxiliary speed that no unknown force acts
    along, the generalized reaction ``-(F_a + F*_a)`` is named
    ``'reaction_<u_a>'``.
    Both are expressions of the states, their derivatives, the inputs and
    the constants, evaluated as outputs along a run.

    Parameters
    ----------
    kane : KanesMethod
        With ``kanes_equations()`` done.
    states, specifieds : sequence
        The system's states and specified inputs (known along a run).

    Returns
    -------
    tuple of (str, sympy.Expr)
        Empty without auxiliary speeds; without the unknown forces (and a
        :class:`FormulationWarning`) when their equations do not determine them.

    Examples
    --------
    >>> import sympy as sm, sympy.physics.mechanics as me
    >>> q, u, ua, R = me.dynamicsymbols('q u ua R')
    >>> m, l, g = sm.symbols('m l g')
    >>> N = me.ReferenceFrame('N'); A = N.orientnew('A', 'Axis', (q, N.z))
    >>> A.set_ang_vel(N, u * N.z)
    >>> O = me.Point('O'); O.set_vel(N, 0); P = O.locatenew('P', -l * A.y)
    >>> P.set_vel(N, l * u * A.x + ua * A.y)        # ua: along the rod
    >>> kane = me.KanesMethod(N, [q], [u], kd_eqs=[q.diff() - u], u_auxiliary=[ua])
    >>> _ = kane.kanes_equations([me.Particle('bob', P, m)], [(P, -m * g * N.y + R * A.y)])
    >>> (name, tension), = auxiliary_reactions(kane, [q, u], [])
    >>> name, sm.simplify(tension)
    ('R', m*(g*cos(q(t)) + l*u(t)**2))
    """
    from .formulation import FormulationWarning

    zero = auxiliary_zero(kane)
    if not zero:
        return ()
    aux = list(kane._uaux)
    equations = [sm.sympify(e).xreplace(zero) for e in kane.auxiliary_eqs]
    known = set(states) | set(specifieds)
    found = [{f for f in e.atoms(AppliedUndef) if f not in known} for e in equations]
    unknown = sorted(set().union(*found), key=sm.default_sort_key)
    # An auxiliary speed no unknown force acts along: its generalized reaction.
    out = [(f"reaction_{symbol_name(ua)}", -e)
           for ua, e, f in zip(aux, equations, found) if not f]
    if not unknown:
        return tuple(out)
    equations = [e for e, f in zip(equations, found) if f]
    names = ", ".join(map(str, unknown))
    why = None
    if len(unknown) != len(equations):
        why = (f"{len(equations)} auxiliary equation(s) contain them, not one per force")
    else:
        try:
            coefficients, rest = sm.linear_eq_to_matrix(equations, unknown)
        except ValueError:                      # NonlinearError is one
            coefficients = None
        if coefficients is None or coefficients.atoms(AppliedUndef) & set(unknown):
            why = f"the auxiliary equations are not linear in {names}"
        else:
            try:
                solution = list(coefficients.LUsolve(rest))
            except (ValueError, ZeroDivisionError):
                solution = None
            if solution is None or any(s.has(sm.nan, sm.zoo) for s in solution):
                why = f"the auxiliary equations do not determine {names}"
    if why is None:
        left = set().union(*(s.atoms(AppliedUndef) for s in solution)) - known
        if left:
            why = f"the solved forces contain {', '.join(map(str, left))}"
    if why is not None:
        warnings.warn(f"multibody: no reaction outputs for {names}: {why} (give one unknown "
                      "force per auxiliary speed, applied along it)", FormulationWarning,
                      stacklevel=5)
        return tuple(out)
    return tuple(out) + tuple((symbol_name(f), value) for f, value in zip(unknown, solution))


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
    return {name: value for name, value in zip(names, solution)}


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
