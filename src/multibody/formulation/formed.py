"""Equations taken as they are from a model SymPy has formed: Kane's, Lagrange's, a sympy System.

A :class:`~sympy.physics.mechanics.KanesMethod` after ``kanes_equations()``, a
:class:`~sympy.physics.mechanics.LagrangesMethod` after
``form_lagranges_equations()`` (and a sympy ``System`` after ``form_eoms()``,
which holds one of them) become an :class:`~multibody.equations.EquationsOfMotion`
here, with their constraints and, for Kane's auxiliary speeds, the
noncontributing forces those expose (:func:`auxiliary_reactions`).
:func:`multibody.formulation.equations_of_motion` chooses between this and
multibody's own forming.
"""

from __future__ import annotations

import warnings

import sympy as sm
import sympy.physics.mechanics as me
from sympy.core.function import AppliedUndef

from ..equations import EquationsOfMotion, symbol_name
from ..errors import EquationsNotFormedError, outside_multibody

__all__ = ["FormulationWarning", "auxiliary_reactions", "auxiliary_zero", "kane_constraints"]


class FormulationWarning(UserWarning):
    """multibody handed the forming to SymPy; the message says why."""


def _from_kane(kane: me.KanesMethod) -> EquationsOfMotion:
    if getattr(kane, "_fr", None) is None or getattr(kane, "_frstar", None) is None:
        raise EquationsNotFormedError(
            "the KanesMethod has no equations of motion yet: call kanes_equations() first")
    q, u = tuple(kane.q), tuple(kane.u)
    try:
        qdot = kane.kindiffdict()
    except AttributeError as error:
        raise EquationsNotFormedError(
            "the KanesMethod was made without kd_eqs, so q' is unknown") from error
    kinematics = sm.Matrix([qdot[qi.diff(me.dynamicsymbols._t)] for qi in q])
    mass_matrix, forcing = sm.Matrix(kane.mass_matrix), sm.Matrix(kane.forcing)
    constraints = kane_constraints(kane)
    reactions = ()
    if len(getattr(kane, "_uaux", ())):
        # Auxiliary speeds are zero in the motion (SymPy's mass_matrix_full and
        # forcing_full set them so): never a state, never an input.
        zero = auxiliary_zero(kane)
        kinematics, mass_matrix, forcing = (m.xreplace(zero) for m in
                                            (kinematics, mass_matrix, forcing))
        constraints = {k: v.xreplace(zero) if isinstance(v, sm.MatrixBase) else v
                       for k, v in constraints.items()}
        eom = EquationsOfMotion(q, u, kinematics, mass_matrix, forcing, **constraints)
        reactions = auxiliary_reactions(kane, eom.states, eom.specifieds)
    return EquationsOfMotion(q, u, kinematics, mass_matrix, forcing, **constraints,
                             reactions=reactions,
                             auxiliary_speeds=tuple(getattr(kane, "_uaux", None) or ()))


def kane_constraints(kane: me.KanesMethod) -> dict:
    """A KanesMethod's constraints as :class:`EquationsOfMotion` takes them (formed or not).

    Kane's method orders q and u as [independent, dependent]; its velocity
    constraints are ``f_v = k_nh u + f_nh`` (q' already replaced by the speeds).
    """
    u = tuple(kane.u)
    configuration = sm.Matrix(getattr(kane, "_f_h", None) or sm.Matrix())
    k_nh, f_nh = getattr(kane, "_k_nh", None), getattr(kane, "_f_nh", None)
    velocity = (sm.Matrix(k_nh) * sm.Matrix(u) + sm.Matrix(f_nh)) if k_nh else sm.Matrix()
    return {"configuration_constraints": configuration, "velocity_constraints": velocity,
            "dependent_coordinates": tuple(getattr(kane, "_qdep", ()) or ()),
            "dependent_speeds": tuple(getattr(kane, "_udep", ()) or ())}


def _from_lagrange(lagrange: me.LagrangesMethod) -> EquationsOfMotion:
    if getattr(lagrange, "eom", None) is None:
        raise EquationsNotFormedError(
            "the LagrangesMethod has no equations of motion yet: call "
            "form_lagranges_equations() first")
    q = tuple(lagrange.q)
    t = me.dynamicsymbols._t
    speeds = tuple(qi.diff(t) for qi in q)
    n = len(q)
    # mass_matrix_full is [[I, 0], [0, M_aug]] over [q', q'', lambda]; its
    # lower-right block is the square dynamic system, constraints included.
    full_m, full_f = lagrange.mass_matrix_full, lagrange.forcing_full
    configuration = sm.Matrix(getattr(lagrange, "_hol_coneqs", None) or sm.Matrix())
    velocity = sm.Matrix(getattr(lagrange, "coneqs", None) or sm.Matrix())
    return EquationsOfMotion(q, speeds, sm.Matrix(speeds), sm.Matrix(full_m[n:, n:]),
                             sm.Matrix(full_f[n:, :]),
                             configuration_constraints=configuration,
                             velocity_constraints=velocity,
                             dependent_coordinates=None if len(configuration) else (),
                             dependent_speeds=None if len(velocity) else ())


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
        assert solution is not None     # else why says what is wrong
        left = set().union(*(s.atoms(AppliedUndef) for s in solution)) - known
        if not left:
            return tuple(out) + tuple((symbol_name(f), value)
                                      for f, value in zip(unknown, solution))
        why = f"the solved forces contain {', '.join(map(str, left))}"
    warnings.warn(f"multibody: no reaction outputs for {names}: {why} (give one unknown "
                  "force per auxiliary speed, applied along it)", FormulationWarning,
                  stacklevel=outside_multibody())
    return tuple(out)
