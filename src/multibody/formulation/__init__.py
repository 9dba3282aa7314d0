"""From a model to its equations of motion: taken as SymPy formed them, or formed here.

The package owns how a ``KanesMethod``, a ``LagrangesMethod`` or a sympy
``System`` becomes an :class:`~multibody.equations.EquationsOfMotion`:
:func:`equations_of_motion` takes what SymPy formed
(:mod:`~multibody.formulation.formed`) or forms it
(:mod:`~multibody.formulation.description`, :mod:`~multibody.formulation.kane`,
:mod:`~multibody.formulation.program`; for trees, the accelerations themselves in
O(n): :mod:`~multibody.formulation.articulated`). It may import :mod:`multibody.equations`
(the container it fills), :mod:`multibody.errors`, :mod:`multibody.progress`,
:mod:`multibody.dag` (its garbage-collector pause) and SymPy, never what builds on
the equations (codegen, integrators, the System); the container imports none of it.

multibody forms the equations of motion itself, for models of any size. Give
:class:`multibody.System` a ``KanesMethod`` whose ``kanes_equations()`` has not
been called (with ``bodies=`` and ``loads=``), or a sympy ``System`` whose
``form_eoms()`` has not been called, and :func:`form_equations` forms Kane's
equations as a straight-line program of small expressions
(:mod:`multibody.formulation.kane`): its cost and the generated code grow with
the number of bodies, not with the size of SymPy's expanded expressions. The
mass matrix and forcing are the ones ``kanes_equations()`` gives, regrouped.
For big trees (``formulation="auto"`` from :data:`ARTICULATED_FROM` speeds on,
or ``"articulated"``) the articulated-body recursion forms ``u'`` itself
instead, in O(n) (``M = 1``, ``f = u'``). A body frame needs no orientation of
its own, only an angular velocity (the Whipple bicycle's wheels); its inertia
may be written in another frame's basis. What the program path does not handle
(auxiliary speeds, a mass or an inertia that changes with time, a vector
written in a frame with no orientation) is formed by SymPy instead, with a
:class:`FormulationWarning` saying why; a sympy ``System`` with no kinematic
equations (speeds that are the ``q'``) by SymPy's ``LagrangesMethod``. Where
SymPy cannot form it either, the error says what multibody needed.

Examples
--------
>>> import sympy as sm, sympy.physics.mechanics as me
>>> q, u = me.dynamicsymbols('q u')
>>> m, g, l = sm.symbols('m g l')
>>> N = me.ReferenceFrame('N')
>>> A = N.orientnew('A', 'Axis', (q, N.z)); A.set_ang_vel(N, u * N.z)
>>> O = me.Point('O'); O.set_vel(N, 0)
>>> P = O.locatenew('P', -l * A.y); P.v2pt_theory(O, N, A)
l*u(t)*A.x
>>> kane = me.KanesMethod(N, [q], [u], kd_eqs=[q.diff() - u])
>>> eom = form_equations(kane, [me.Particle('bob', P, m)], [(P, -m * g * N.y)])
>>> len(eom.program) > 0, eom.speeds
(True, (u(t),))
"""

from __future__ import annotations

import warnings

import sympy as sm
import sympy.physics.mechanics as me

from ..equations import EquationsOfMotion
from ..errors import EquationsNotFormedError, ModelError, outside_multibody
from ..progress import progress_bar
from .description import LagrangeStyle, NotOriented, Unsupported, describe, is_unformed
from .formed import (
    FormulationWarning,
    _from_kane,
    _from_lagrange,
    kane_constraints,
)

__all__ = ["ARTICULATED_FROM", "FORMULATIONS", "FormulationWarning", "equations_of_motion",
           "form_equations", "is_unformed"]


#: How an unformed model's dynamics are formed (``formulation=``).
FORMULATIONS = ("auto", "articulated", "dense")
#: ``formulation="auto"`` takes the articulated-body recursion from this many speeds on
#: (below, the dense ``M`` and its factorization cost no more, and ``M`` is kept).
ARTICULATED_FROM = 16


def equations_of_motion(eom_method, bodies=None, loads=None,
                        formulation: str = "auto") -> EquationsOfMotion:
    """Take the equations of motion from a SymPy method, forming them if needed.

    Parameters
    ----------
    eom_method : KanesMethod, LagrangesMethod or sympy.physics.mechanics.System
        With its equations formed (``kanes_equations()``,
        ``form_lagranges_equations()`` or ``form_eoms()``): they are taken as
        they are. A KanesMethod or sympy System *not* formed yet is formed by
        multibody (:func:`multibody.formulation.form_equations`), with
        ``bodies`` and ``loads`` for a KanesMethod.
    bodies, loads : list, optional
        Only for an unformed KanesMethod: what ``kanes_equations`` would take.
    formulation : {"auto", "articulated", "dense"}
        Only for a model multibody forms: see :func:`form_equations`.

    Returns
    -------
    EquationsOfMotion

    Raises
    ------
    EquationsNotFormedError
        If the equations have not been formed yet.
    TypeError
        If ``eom_method`` is none of the three kinds.
    ModelError
        If multibody forms the equations and the model is unusable.
    """
    _check_formulation(formulation)
    if is_unformed(eom_method):
        return form_equations(eom_method, bodies, loads, formulation)
    if bodies is not None or loads is not None:
        raise ValueError("bodies= and loads= are for a KanesMethod whose equations are not "
                         "formed yet; this one's are (they used the bodies and loads given "
                         "to kanes_equations)")
    if isinstance(eom_method, me.System):
        if eom_method.eom_method is None:
            raise EquationsNotFormedError(
                "the sympy System has no equations of motion yet: call form_eoms() first")
        eom_method = eom_method.eom_method
    if isinstance(eom_method, me.KanesMethod):
        return _from_kane(eom_method)
    if isinstance(eom_method, me.LagrangesMethod):
        return _from_lagrange(eom_method)
    raise TypeError(
        "eom_method must be a KanesMethod, LagrangesMethod or sympy.physics.mechanics."
        f"System, not {type(eom_method).__name__}")


def _check_formulation(formulation) -> None:
    if formulation not in FORMULATIONS:
        raise ValueError(f"formulation={formulation!r}: it is one of "
                         f"{', '.join(map(repr, FORMULATIONS))}")


def form_equations(eom_method, bodies=None, loads=None,
                   formulation: str = "auto") -> EquationsOfMotion:
    """Kane's equations of an unformed model, as a program (see the module doc).

    Parameters
    ----------
    eom_method : KanesMethod or sympy.physics.mechanics.System
        Not formed yet.
    bodies, loads : list, optional
        For a KanesMethod: what ``kanes_equations(bodies, loads)`` would take
        (default: those given to the KanesMethod itself).
    formulation : {"auto", "articulated", "dense"}
        ``"dense"`` forms the mass matrix ``M`` and the forcing ``f``
        (solved at each evaluation: O(n^3)). ``"articulated"`` forms the
        accelerations ``u'`` themselves in O(n) by the articulated-body
        recursion (:mod:`multibody.formulation.articulated`; the equations
        then have ``M = 1`` and ``f = u'``) where the model's bodies form a
        tree of joints with no constraints, and warns
        (:class:`FormulationWarning`) and forms ``M`` and ``f`` where not.
        ``"auto"`` (the default) takes the recursion, where it applies,
        from :data:`ARTICULATED_FROM` speeds on.

    Raises
    ------
    ModelError
        A body or load refers to a point or frame the kinematics cannot
        reach, or the model has no kinematic equations (named in the message),
        and SymPy cannot form it either.
    """
    try:
        desc = describe(eom_method, bodies, loads)
    except LagrangeStyle as why:
        return _by_sympy(eom_method, lambda: _form_lagrange(eom_method), why,
                         "SymPy's form_eoms(LagrangesMethod) (from the bodies' energies "
                         "and the loads)")
    _check_formulation(formulation)
    from .kane import form_program  # only for unformed models: not at import multibody

    try:
        if desc.unsupported:
            raise Unsupported(desc.unsupported)
        formed = None
        if formulation == "articulated" or (formulation == "auto"
                                            and len(desc.u) >= ARTICULATED_FROM):
            formed = _articulated(desc, warn=formulation == "articulated")
        if formed is None:
            with progress_bar(len(desc.bodies) + len(desc.loads), "forming",
                              unit="body") as bar:
                formed = form_program(desc, bar)
    except NotOriented as why:
        return _by_sympy(eom_method, desc.fallback, why, "SymPy's kanes_equations()")
    except Unsupported as why:
        warnings.warn(f"multibody: SymPy's kanes_equations() forms these equations, "
                      f"not multibody, because {why} (slow for big models)",
                      FormulationWarning, stacklevel=outside_multibody())
        return equations_of_motion(desc.fallback())
    mass = sm.eye(len(desc.u)) if formed.mass_matrix is None else sm.Matrix(formed.mass_matrix)
    return EquationsOfMotion(desc.q, desc.u, sm.Matrix(formed.kinematics),
                             mass, sm.Matrix(formed.forcing),
                             program=tuple(formed.program),
                             **(kane_constraints(desc.kane) if desc.kane else {}))


def _articulated(desc, warn: bool):
    """The articulated-body program of ``desc``, or None where it does not apply."""
    from .articulated import form_articulated

    try:
        with progress_bar(len(desc.bodies) + len(desc.loads), "forming",
                          unit="body") as bar:
            return form_articulated(desc, bar)
    except NotOriented:
        raise
    except Unsupported as why:
        if warn:
            warnings.warn(f"multibody: the mass matrix and forcing are formed (dense), not "
                          f"the articulated-body recursion, because {why}",
                          FormulationWarning, stacklevel=outside_multibody())
        return None


def _form_lagrange(system: me.System):
    system.form_eoms(me.LagrangesMethod)
    return system


def _by_sympy(eom_method, form, why: Unsupported, who: str) -> EquationsOfMotion:
    """The equations ``form()`` makes with SymPy, with a note; ``why`` as the error if it fails.

    SymPy may not need what multibody's path does (an unoriented frame's
    orientation, kinematic equations): never a refusal where SymPy succeeds.
    Where SymPy fails too, the model is left unformed and ``why`` (which
    says what to add) is the error.
    """
    try:
        formed = form()
    except Exception as error:  # any failure of SymPy's: ours says more
        if isinstance(eom_method, me.System):
            eom_method._eom_method = None
        else:
            eom_method._fr = eom_method._frstar = None
        if isinstance(why, LagrangeStyle):
            raise ModelError(
                f"{why}, and {who} fails on it ({type(error).__name__}: {error}): give the "
                "System kinematic differential equations (add_kdes) for Kane's method, or "
                "fix what SymPy reports") from error
        raise ModelError(f"{why}; {who} cannot form it either ({type(error).__name__}: "
                         f"{error})") from error
    warnings.warn(f"multibody: {who} forms these equations, not multibody, because {why} "
                  "(slow for big models)", FormulationWarning,
                  stacklevel=outside_multibody())
    return equations_of_motion(formed)
