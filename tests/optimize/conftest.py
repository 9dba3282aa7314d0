"""The optimal control tests' models: a block (on a spring, k) and the catalog's pendulum."""

from types import SimpleNamespace

import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System
from multibody.models.problems import pendulum_model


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


@pytest.fixture
def block():
    return block_model()


@pytest.fixture
def spring_block():
    return block_model(1.0)


@pytest.fixture
def pendulum():
    return pendulum_model()
