"""Models whose exact motion is known: what the integrators' accuracy is measured against.

Each function returns a :class:`Problem`: a configured ``multibody.System``
(a ``sympy.physics.mechanics`` model, so PyDy can run it too) and the exact
answer at its output times, worked out independently of any integrator:

- ``driven_oscillator``: ``m x'' + c x' + k x = 2 sin 1.5 t`` from rest
  (m = 1, c = 0.4, k = 4: issue 12's model), exact by ``sympy.dsolve``;
- ``free_oscillator``: the undamped and the lightly damped free oscillator,
  closed form;
- ``pendulum``: a simple pendulum released at a large angle, exact by Jacobi's
  elliptic functions (its period is ``4 K(sin(theta0/2)) sqrt(l/g)``);
- ``kepler``: a body on an eccentric Kepler orbit (e = 0.9 by default), exact
  by solving Kepler's equation;
- ``two_mode_chain``: two masses and three springs with modes 20 times apart,
  exact by the modal solution;
- ``pendulum_chain_energy``: a 3-link pendulum on a free cart, whose
  mechanical energy is constant;
- ``stiff_link``: a light mass on a stiff damped link to a sprung mass
  (k2 = 1e8, c2 = 1e3), linear, exact by its eigen-decomposition;
- ``stiff_spring``: a single mass on an undamped k = 1e8 spring.

Exact values are computed with mpmath at 30 digits and then rounded to doubles.
The seed is not here: its truth is a tight reference (see ``work_precision.py``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import mpmath
import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System

__all__ = ["Problem", "driven_oscillator", "free_oscillator", "damped_free_oscillator",
           "pendulum", "kepler", "two_mode_chain", "pendulum_chain_energy", "stiff_link",
           "stiff_spring", "exact_problems"]

_DIGITS = 30


@dataclass
class Problem:
    """A configured system and its exact answer.

    ``exact`` is the exact state at ``system.times`` (shape ``(n_times,
    n_states)``), or None when ``invariant`` is given instead: a function of
    the trajectory returning a quantity that is exactly constant (energy).
    ``pydy_specifieds`` are the inputs as PyDy takes them (functions, not
    SymPy expressions). ``scale`` is the size of each state, for reporting
    errors relative to it.
    """

    name: str
    system: System
    exact: np.ndarray | None
    pydy_specifieds: dict = field(default_factory=dict)
    invariant: Callable[[np.ndarray], np.ndarray] | None = None

    def errors(self, states: np.ndarray) -> np.ndarray:
        """``|states - exact|`` per output time and state, or the invariant's drift."""
        if self.exact is not None:
            return np.abs(states - self.exact)
        values = self.invariant(states)
        return np.abs(values - values[0])[:, None]

    def pydy_system(self):
        """The same model as a PyDy 0.9.4 ``System`` (PyDy: a test and benchmark oracle)."""
        from pydy.system import System as PyDySystem

        s = self.system
        return PyDySystem(s.eom_method, constants=dict(s.constants),
                          specifieds=dict(self.pydy_specifieds) or None,
                          initial_conditions={x: s.initial_conditions.get(x, 0.0)
                                              for x in s.states},
                          times=s.times)


def _mp_rows(function, times) -> np.ndarray:
    with mpmath.workdps(_DIGITS):
        return np.array([[float(v) for v in function(mpmath.mpf(float(t)))] for t in times])


def _oscillator(c: float, k: float, drive: bool, x0: float, v0: float, times):
    x, v, F = me.dynamicsymbols("x v F")
    m_, c_, k_ = sm.symbols("m c k")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", x * N.x)
    P.set_vel(N, v * N.x)
    kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
    force = (F if drive else 0) - k_ * x - c_ * v
    kane.kanes_equations([me.Particle("mass", P, m_)], [(P, force * N.x)])
    t = me.dynamicsymbols._t
    system = System(kane, constants={m_: 1.0, c_: c, k_: k},
                    specifieds={F: 2 * sm.sin(1.5 * t)} if drive else None,
                    initial_conditions={x: x0, v: v0}, times=times)
    pydy = {F: lambda state, time: 2.0 * np.sin(1.5 * time)} if drive else {}
    # The exact solution, with the constants as exact rationals.
    s = sm.symbols("t")
    X = sm.Function("X")
    rational = sm.nsimplify
    ode = (X(s).diff(s, 2) + rational(c) * X(s).diff(s) + rational(k) * X(s)
           - (2 * sm.sin(sm.Rational(3, 2) * s) if drive else 0))
    solution = sm.dsolve(ode, X(s), ics={X(0): rational(x0),
                                         X(s).diff(s).subs(s, 0): rational(v0)}).rhs
    exact = sm.lambdify(s, [solution, solution.diff(s)], "mpmath")
    return system, _mp_rows(exact, times), pydy


def driven_oscillator(times=None) -> Problem:
    """Issue 12's model: m = 1, c = 0.4, k = 4, F = 2 sin 1.5 t, from rest, 2001 times over 20 s."""
    times = np.linspace(0.0, 20.0, 2001) if times is None else times
    system, exact, pydy = _oscillator(0.4, 4.0, True, 0.0, 0.0, times)
    return Problem("driven oscillator", system, exact, pydy)


def free_oscillator(times=None) -> Problem:
    """x'' + 4 x = 0 from x = 1 at rest: x = cos 2t, 2001 times over 20 s."""
    times = np.linspace(0.0, 20.0, 2001) if times is None else times
    system, exact, pydy = _oscillator(0.0, 4.0, False, 1.0, 0.0, times)
    return Problem("free oscillator", system, exact, pydy)


def damped_free_oscillator(times=None) -> Problem:
    """x'' + 0.1 x' + 25 x = 0 from x = 0.3, v = -2, 2001 times over 20 s."""
    times = np.linspace(0.0, 20.0, 2001) if times is None else times
    system, exact, pydy = _oscillator(0.1, 25.0, False, 0.3, -2.0, times)
    return Problem("damped free oscillator", system, exact, pydy)


def pendulum(theta0: float = 2.8, times=None) -> Problem:
    """A simple pendulum (l = 1, g = 9.81) released at rest from ``theta0`` rad.

    ``theta = 2 asin(k sn(K - w t | k^2))``, ``theta' = -2 k w cn(K - w t | k^2)``
    with ``k = sin(theta0/2)``, ``w = sqrt(g/l)`` and ``K = K(k^2)`` (period 4 K / w).
    """
    times = np.linspace(0.0, 20.0, 2001) if times is None else times
    theta, omega = me.dynamicsymbols("theta omega")
    m_, l_, g_ = sm.symbols("m l g")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (theta, N.z))
    A.set_ang_vel(N, omega * N.z)
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", -l_ * A.y)
    P.v2pt_theory(O, N, A)
    kane = me.KanesMethod(N, [theta], [omega], kd_eqs=[theta.diff() - omega])
    kane.kanes_equations([me.Particle("bob", P, m_)], [(P, -m_ * g_ * N.y)])
    system = System(kane, constants={m_: 1.0, l_: 1.0, g_: 9.81},
                    initial_conditions={theta: theta0}, times=times)
    with mpmath.workdps(_DIGITS):
        k = mpmath.sin(mpmath.mpf(theta0) / 2)
        w = mpmath.sqrt(mpmath.mpf("9.81"))
        K = mpmath.ellipk(k**2)

        def exact(t):
            u = K - w * t
            return (2 * mpmath.asin(k * mpmath.ellipfun("sn", u, m=k**2)),
                    -2 * k * w * mpmath.ellipfun("cn", u, m=k**2))
        values = _mp_rows(exact, times)
    return Problem(f"pendulum, {theta0:g} rad", system, values)


def kepler(eccentricity: float = 0.9, periods: int = 3, n_times: int = 2001) -> Problem:
    """A unit mass on a Kepler orbit (mu = 1, a = 1: period 2 pi) from the pericentre.

    Exact by Kepler's equation ``E - e sin E = t`` (solved by mpmath):
    ``x = cos E - e``, ``y = sqrt(1 - e^2) sin E``.
    """
    times = np.linspace(0.0, 2 * np.pi * periods, n_times)
    x, y, vx, vy = me.dynamicsymbols("x y v_x v_y")
    m_, mu = sm.symbols("m mu")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", x * N.x + y * N.y)
    P.set_vel(N, vx * N.x + vy * N.y)
    r3 = (x**2 + y**2) ** sm.Rational(3, 2)
    kane = me.KanesMethod(N, [x, y], [vx, vy], kd_eqs=[x.diff() - vx, y.diff() - vy])
    kane.kanes_equations([me.Particle("body", P, m_)],
                         [(P, -mu * m_ * (x * N.x + y * N.y) / r3)])
    e = eccentricity
    system = System(kane, constants={m_: 1.0, mu: 1.0},
                    initial_conditions={x: 1.0 - e, vy: np.sqrt((1 + e) / (1 - e))},
                    times=times)
    with mpmath.workdps(_DIGITS):
        em = mpmath.mpf(e)
        b = mpmath.sqrt(1 - em**2)

        def exact(t):
            E = mpmath.findroot(lambda E: E - em * mpmath.sin(E) - t, t + em * mpmath.sin(t))
            d = 1 - em * mpmath.cos(E)
            return (mpmath.cos(E) - em, b * mpmath.sin(E),
                    -mpmath.sin(E) / d, b * mpmath.cos(E) / d)
        values = _mp_rows(exact, times)
    return Problem(f"Kepler orbit, e = {e:g}", system, values)


def two_mode_chain(times=None) -> Problem:
    """Wall - k1 - m1 - k2 - m2 - k1 - wall with m = 1, k1 = 1, k2 = 199.5: modes 1 and 20 rad/s.

    From x1 = 1, x2 = 0.5 at rest, exact by the modes (x1 +- x2).
    """
    times = np.linspace(0.0, 20.0, 2001) if times is None else times
    x1, x2, v1, v2 = me.dynamicsymbols("x1 x2 v1 v2")
    m_, k1, k2 = sm.symbols("m k1 k2")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P1 = O.locatenew("P1", x1 * N.x)
    P1.set_vel(N, v1 * N.x)
    P2 = O.locatenew("P2", x2 * N.x)
    P2.set_vel(N, v2 * N.x)
    kane = me.KanesMethod(N, [x1, x2], [v1, v2], kd_eqs=[x1.diff() - v1, x2.diff() - v2])
    kane.kanes_equations([me.Particle("m1", P1, m_), me.Particle("m2", P2, m_)],
                         [(P1, (-k1 * x1 - k2 * (x1 - x2)) * N.x),
                          (P2, (-k1 * x2 - k2 * (x2 - x1)) * N.x)])
    system = System(kane, constants={m_: 1.0, k1: 1.0, k2: 199.5},
                    initial_conditions={x1: 1.0, x2: 0.5}, times=times)
    # Modes: s = x1 + x2 at w = 1, d = x1 - x2 at w = sqrt(1 + 2 k2) = 20.
    with mpmath.workdps(_DIGITS):
        ws, wd = mpmath.mpf(1), mpmath.sqrt(1 + 2 * mpmath.mpf("199.5"))

        def exact(t):
            s, d = mpmath.mpf("1.5") * mpmath.cos(ws * t), mpmath.mpf("0.5") * mpmath.cos(wd * t)
            vs = -mpmath.mpf("1.5") * ws * mpmath.sin(ws * t)
            vd = -mpmath.mpf("0.5") * wd * mpmath.sin(wd * t)
            return ((s + d) / 2, (s - d) / 2, (vs + vd) / 2, (vs - vd) / 2)
        values = _mp_rows(exact, times)
    return Problem("two-mode chain (1 and 20 rad/s)", system, values)


def pendulum_chain_energy(n: int = 3, times=None) -> Problem:
    """An ``n``-link pendulum on a free cart (no force), links released at 0.5 rad.

    Its energy is constant.
    """
    from multibody.models.n_link_pendulum_on_cart import derive

    model = derive(n, cart_force=False, formed=True)
    times = np.linspace(0.0, 10.0, 1001) if times is None else times
    constants = dict.fromkeys(model.m, 1.0)
    constants.update(dict.fromkeys(model.l[1:], 1.0))
    constants[model.g] = 9.81
    system = System(model.kane, constants=constants,
                    initial_conditions=dict.fromkeys(model.q[1:], 0.5), times=times)
    kinetic = sum(body.kinetic_energy(model.N) for body in model.bodies)
    potential = sum(body.mass * model.g * body.point.pos_from(model.O).dot(model.N.y)
                    for body in model.bodies)
    energy = sm.lambdify([system.states], (kinetic + potential).subs(constants), "numpy")

    def invariant(states):
        return np.array([energy(row) for row in states])
    return Problem(f"{n}-link pendulum on a cart, energy", system, None, invariant=invariant)


def _stiff_link_model():
    """m1 on a soft spring k1 to the wall, m2 on a stiff spring k2 and damper c2 to m1."""
    x1, x2, v1, v2 = me.dynamicsymbols("x1 x2 v1 v2")
    m1, m2, k1, k2, c2 = sm.symbols("m1 m2 k1 k2 c2")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P1 = O.locatenew("P1", x1 * N.x)
    P1.set_vel(N, v1 * N.x)
    P2 = O.locatenew("P2", x2 * N.x)
    P2.set_vel(N, v2 * N.x)
    link = k2 * (x2 - x1) + c2 * (v2 - v1)
    kane = me.KanesMethod(N, [x1, x2], [v1, v2], kd_eqs=[x1.diff() - v1, x2.diff() - v2])
    kane.kanes_equations([me.Particle("p1", P1, m1), me.Particle("p2", P2, m2)],
                         [(P1, (-k1 * x1 + link) * N.x), (P2, -link * N.x)])
    return kane, (x1, x2, v1, v2), (m1, m2, k1, k2, c2)


def _linear_exact(A: list, x0: list, times) -> np.ndarray:
    """``expm(A t) x0`` at ``times`` by mpmath's eigen-decomposition at 30 digits."""
    with mpmath.workdps(_DIGITS):
        M = mpmath.matrix(A)
        E, V = mpmath.eig(M)
        coefficients = mpmath.lu_solve(V, mpmath.matrix(x0))
        n = len(x0)

        def exact(t):
            return [mpmath.re(sum(V[i, j] * coefficients[j] * mpmath.exp(E[j] * t)
                                  for j in range(n))) for i in range(n)]
        return _mp_rows(exact, times)


def stiff_link(k2: float = 1e8, c2: float = 1e3, t_end: float = 100.0,
               n_times: int = 1001) -> Problem:
    """Issue 12's stiff damped link, linear and so exactly solvable.

    m1 = 1 on k1 = 1 (a 1 rad/s mode); m2 = 0.01 on k2 = 1e8, c2 = 1e3 to m1:
    the relative mode has eigenvalues -5e4 +- 8.7e4 i, so an explicit method
    needs steps of about 3e-5 over the whole run. From x1 = 1, x2 = 1.001
    (the link stretched by 1 mm) at rest.
    """
    kane, (x1, x2, v1, v2), (m1, m2, k1, k2_, c2_) = _stiff_link_model()
    numbers = {m1: 1.0, m2: 0.01, k1: 1.0, k2_: k2, c2_: c2}
    times = np.linspace(0.0, t_end, n_times)
    x0 = [1.0, 1.001, 0.0, 0.0]
    system = System(kane, constants=numbers,
                    initial_conditions=dict(zip((x1, x2, v1, v2), x0)), times=times)
    with mpmath.workdps(_DIGITS):
        a, b = mpmath.mpf(1), mpmath.mpf("0.01")
        K1, K2, C2 = mpmath.mpf(1), mpmath.mpf(k2), mpmath.mpf(c2)
        A = [[0, 0, 1, 0], [0, 0, 0, 1],
             [(-K1 - K2) / a, K2 / a, -C2 / a, C2 / a],
             [K2 / b, -K2 / b, C2 / b, -C2 / b]]
        x0_exact = [mpmath.mpf(1), mpmath.mpf("1.001"), 0, 0]
    return Problem(f"stiff damped link (k2 = {k2:g}, c2 = {c2:g})", system,
                   _linear_exact(A, x0_exact, times))


def stiff_spring(k: float = 1e8, t_end: float = 1.0, n_times: int = 1001) -> Problem:
    """A unit mass on an undamped spring of stiffness ``k`` from x = 1e-3 at rest.

    Exactly x = 1e-3 cos(sqrt(k) t).
    """
    times = np.linspace(0.0, t_end, n_times)
    system, _, _ = _oscillator(0.0, k, False, 1e-3, 0.0, times)
    with mpmath.workdps(_DIGITS):
        w = mpmath.sqrt(mpmath.mpf(k))
        amplitude = mpmath.mpf("1e-3")
        values = _mp_rows(lambda t: (amplitude * mpmath.cos(w * t),
                                     -amplitude * w * mpmath.sin(w * t)), times)
    return Problem(f"mass on a k = {k:g} spring", system, values)


def exact_problems() -> list[Problem]:
    """The non-stiff problems with exact answers, as the defaults are checked on."""
    return [driven_oscillator(), free_oscillator(), damped_free_oscillator(), pendulum(),
            kepler(), two_mode_chain(), pendulum_chain_energy()]
