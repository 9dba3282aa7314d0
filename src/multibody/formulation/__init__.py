"""multibody forms the equations of motion itself, for models of any size.

Give :class:`multibody.System` a ``KanesMethod`` whose ``kanes_equations()``
has not been called (with ``bodies=`` and ``loads=``), or a sympy ``System``
whose ``form_eoms()`` has not been called, and :func:`form_equations` forms
Kane's equations as a straight-line program of small expressions
(:mod:`multibody.formulation.kane`): its cost and the generated code grow
with the number of bodies, not with the size of SymPy's expanded
expressions. The mass matrix and forcing are the ones ``kanes_equations()``
gives, regrouped. What the program path does not handle (auxiliary speeds,
a mass or an inertia that changes with time) is formed by SymPy instead,
with a :class:`FormulationWarning` saying why.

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

from ..equations import EquationsOfMotion, equations_of_motion
from .description import Unsupported, describe, is_unformed
from .kane import form_program
from ..progress import progress_bar

__all__ = ["FormulationWarning", "form_equations", "is_unformed"]


class FormulationWarning(UserWarning):
    """multibody handed the forming to SymPy; the message says why."""


def form_equations(eom_method, bodies=None, loads=None) -> EquationsOfMotion:
    """Kane's equations of an unformed model, as a program (see the module doc).

    Parameters
    ----------
    eom_method : KanesMethod or sympy.physics.mechanics.System
        Not formed yet.
    bodies, loads : list, optional
        For a KanesMethod: what ``kanes_equations(bodies, loads)`` would take
        (default: those given to the KanesMethod itself).

    Raises
    ------
    ModelError
        A body or load refers to a point or frame the kinematics cannot
        reach, or the model has no kinematic equations (named in the message).
    """
    desc = describe(eom_method, bodies, loads)
    try:
        if desc.unsupported:
            raise Unsupported(desc.unsupported)
        with progress_bar(len(desc.bodies) + len(desc.loads), "forming",
                          unit="body") as bar:
            formed = form_program(desc, bar)
    except Unsupported as why:
        warnings.warn(f"multibody: SymPy's kanes_equations() forms these equations, "
                      f"not multibody, because {why} (slow for big models)",
                      FormulationWarning, stacklevel=3)
        return equations_of_motion(desc.fallback())
    from ..equations import kane_constraints

    return EquationsOfMotion(desc.q, desc.u, sm.Matrix(formed.kinematics),
                             sm.Matrix(formed.mass_matrix), sm.Matrix(formed.forcing),
                             program=tuple(formed.program),
                             **(kane_constraints(desc.kane) if desc.kane else {}))
