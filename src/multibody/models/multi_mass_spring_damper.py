"""A chain of masses hanging on springs and dampers: PyDy's ``multi_mass_spring_damper``.

Mass ``i`` hangs below mass ``i - 1`` (the first from the ceiling) on a
spring ``k_i`` and a damper ``c_i``; its coordinate ``x_i`` is how far it is
below the one above, its speed ``v_i = x_i'``. Gravity ``g`` pulls down (the
``x`` direction) and a specified force ``f_i`` may act on each mass. The
signature and the symbols (``m0, k0, c0, g, x0, v0, f0``, ...) are PyDy's.
"""

from __future__ import annotations

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from ..system import System

__all__ = ["multi_mass_spring_damper"]


def multi_mass_spring_damper(n: int = 1, apply_gravity: bool = False,
                             apply_external_forces: bool = False) -> System:
    """A chain of ``n`` masses on springs and dampers, as PyDy's model of that name.

    As PyDy returns it: no constants, specified inputs, initial conditions
    or times are set (PyDy code sets them; the states start at 0.0). Unlike
    PyDy, a constant left without a value is an error, not 1.0.

    Parameters
    ----------
    n : int, default 1
        The number of masses.
    apply_gravity : bool, default False
        Gravity on every mass.
    apply_external_forces : bool, default False
        A specified force ``f_i(t)`` on every mass.

    Examples
    --------
    >>> sys = multi_mass_spring_damper(2, apply_gravity=True)
    >>> sys.states, sorted(map(str, sys.constants_symbols))
    ([x0(t), x1(t), v0(t), v1(t)], ['c0', 'c1', 'g', 'k0', 'k1', 'm0', 'm1'])
    >>> sys.constants = {s: {'m': 1.0, 'k': 10.0, 'c': 0.5, 'g': 9.81}[str(s)[0]]
    ...                  for s in sys.constants_symbols}
    >>> sys.times = np.linspace(0.0, 100.0, 11)
    >>> x = sys.integrate()      # it settles where the springs carry the weight:
    >>> np.round(x[-1, :2], 3)   # x0 = 2 m g / k, x1 = m g / k
    array([1.962, 0.981])
    """
    if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 1:
        raise ValueError(f"n must be a positive whole number of masses, not {n!r}")
    m = sm.symbols(f"m:{n}")
    k = sm.symbols(f"k:{n}")
    c = sm.symbols(f"c:{n}")
    g = sm.symbols("g")
    x = me.dynamicsymbols(f"x:{n}")
    v = me.dynamicsymbols(f"v:{n}")
    f = me.dynamicsymbols(f"f:{n}")
    ceiling = me.ReferenceFrame("N")
    above = me.Point("origin")
    above.set_vel(ceiling, 0)
    particles, loads = [], []
    for i in range(n):
        centre = above.locatenew(f"center{i}", x[i] * ceiling.x)
        centre.set_vel(ceiling, above.vel(ceiling) + v[i] * ceiling.x)
        # The spring and damper above pull it back; the ones below (if any) pull it down.
        force = -k[i] * x[i] - c[i] * v[i]
        if i + 1 < n:
            force += k[i + 1] * x[i + 1] + c[i + 1] * v[i + 1]
        if apply_gravity:
            force += m[i] * g
        if apply_external_forces:
            force += f[i]
        particles.append(me.Particle(f"block{i}", centre, m[i]))
        loads.append((centre, force * ceiling.x))
        above = centre
    kane = me.KanesMethod(ceiling, q_ind=x, u_ind=v,
                          kd_eqs=[vi - xi.diff() for xi, vi in zip(x, v)])
    kane.kanes_equations(particles, loads)
    return System(kane)
