"""The optimal control tests' models: a block (on a spring, k) and opty's pendulum."""

from types import SimpleNamespace

import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System


def block_model(k: float = 0.0) -> SimpleNamespace:
    """A unit mass on a spring of stiffness k pushed by F and a known G: x'' = F + G - k x."""
    x, v, F, G = me.dynamicsymbols("x v F G")
    m, ks = sm.symbols("m k")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    P = O.locatenew("P", x * N.x)
    P.set_vel(N, v * N.x)
    kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
    kane.kanes_equations([me.Particle("p", P, m)], [(P, (F + G - ks * x) * N.x)])
    system = System(kane, constants={m: 1.0, ks: k})
    return SimpleNamespace(system=system, x=x, v=v, F=F, G=G, m=m, k=ks, t=me.dynamicsymbols._t)


def pendulum_model() -> SimpleNamespace:
    """opty's swing-up pendulum: I θ'' + m g d sin θ = T, I = m = d = 1, g = 9.81."""
    theta, omega, T = me.dynamicsymbols("theta omega T")
    m, g, d, I = sm.symbols("m g d I")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (theta, N.z))
    A.set_ang_vel(N, omega * N.z)
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", -d * A.y)
    P.v2pt_theory(O, N, A)
    body = me.RigidBody("b", P, A, m, (me.inertia(A, 0, 0, I - m * d ** 2), P))
    kane = me.KanesMethod(N, [theta], [omega], kd_eqs=[theta.diff() - omega])
    kane.kanes_equations([body], [(P, -m * g * N.y), (A, T * N.z)])
    system = System(kane, constants={m: 1.0, g: 9.81, d: 1.0, I: 1.0})
    return SimpleNamespace(system=system, theta=theta, omega=omega, T=T, m=m, g=g, d=d, I=I,
                           t=me.dynamicsymbols._t)


@pytest.fixture
def block():
    return block_model()


@pytest.fixture
def spring_block():
    return block_model(1.0)


@pytest.fixture
def pendulum():
    return pendulum_model()
