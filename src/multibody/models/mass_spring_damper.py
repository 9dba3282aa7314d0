"""A mass on a linear spring and damper, with a specified force: the 1-DOF classic.

``m x'' + c x' + k x = F(t)``; with ``F = 0`` it has the closed-form solution
of :func:`~multibody.models.mass_spring_damper.closed_form`.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from ..system import System

__all__ = ["derive", "mass_spring_damper", "closed_form"]


def derive() -> SimpleNamespace:
    """Kane's method for the mass: coordinate ``x``, speed ``v``, force ``F``.

    Returns
    -------
    types.SimpleNamespace
        ``x, v, F, m, c, k``, the frame ``N``, the points ``O, P`` and ``kane``.

    Examples
    --------
    >>> model = derive()
    >>> model.kane.mass_matrix
    Matrix([[m]])
    """
    x, v, F = me.dynamicsymbols("x v F")
    m, c, k = sm.symbols("m c k", positive=True)
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", x * N.x)
    P.set_vel(N, v * N.x)
    kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
    kane.kanes_equations([me.Particle("mass", P, m)], [(P, (F - k * x - c * v) * N.x)])
    return SimpleNamespace(x=x, v=v, F=F, m=m, c=c, k=k, N=N, O=O, P=P, kane=kane)


def mass_spring_damper(m: float = 1.0, c: float = 0.0, k: float = 4.0, x0: float = 1.0,
                       v0: float = 0.0) -> System:
    """A configured mass-spring-damper with ``F = 0``, over 10 s at 201 times.

    Parameters
    ----------
    m, c, k : float
        Mass, damping and stiffness (defaults 1, 0 and 4: ``x = cos 2t``).
    x0, v0 : float
        Initial position and velocity.

    Returns
    -------
    multibody.System
        Ready to ``integrate()``.

    Examples
    --------
    >>> sys = mass_spring_damper(c=0.2)
    >>> x = sys.integrate()
    >>> bool(np.allclose(x[:, 0], closed_form(sys.times, 1.0, 0.2, 4.0, 1.0, 0.0), atol=1e-7))
    True
    """
    model = derive()
    return System(model.kane, constants={model.m: m, model.c: c, model.k: k},
                  specifieds={model.F: 0.0}, initial_conditions={model.x: x0, model.v: v0},
                  times=np.linspace(0.0, 10.0, 201))


def closed_form(t: np.ndarray, m: float, c: float, k: float, x0: float, v0: float) -> np.ndarray:
    """``x(t)`` of the free, under-damped oscillator (``c < 2 sqrt(k m)``).

    ``x = e^(-zeta w t) (x0 cos(wd t) + (v0 + zeta w x0) / wd sin(wd t))`` with
    ``w = sqrt(k/m)``, ``zeta = c / (2 m w)``, ``wd = w sqrt(1 - zeta²)``.

    Parameters
    ----------
    t : numpy.ndarray
        The times.
    m, c, k : float
        Mass, damping and stiffness.
    x0, v0 : float
        Position and speed at ``t = 0``.

    Returns
    -------
    numpy.ndarray
        ``x`` at the times.

    Examples
    --------
    >>> import numpy as np
    >>> closed_form(np.array([0.0, np.pi]), m=1.0, c=0.0, k=1.0, x0=1.0, v0=0.0).round(12)
    array([ 1., -1.])
    """
    t = np.asarray(t, dtype=float)
    w = np.sqrt(k / m)
    zeta = c / (2.0 * m * w)
    if zeta >= 1.0:
        raise ValueError(f"closed_form is for under-damped motion; zeta = {zeta:g} >= 1")
    wd = w * np.sqrt(1.0 - zeta**2)
    return np.exp(-zeta * w * t) * (x0 * np.cos(wd * t)
                                     + (v0 + zeta * w * x0) / wd * np.sin(wd * t))
