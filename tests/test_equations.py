"""Kane's method, Lagrange's method and sympy's System give the same motion."""

import os
import subprocess
import sys as python
import textwrap

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System
from multibody.equations import equations_of_motion, symbol_name

m, l, g = sm.symbols("m l g", positive=True)
TIMES = np.linspace(0.0, 5.0, 101)
CONSTANTS = {m: 1.5, l: 0.8, g: 9.81}


def kane_pendulum():
    q, u = me.dynamicsymbols("theta omega")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (q, N.z))
    A.set_ang_vel(N, u * N.z)
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", -l * A.y)
    P.v2pt_theory(O, N, A)
    kane = me.KanesMethod(N, [q], [u], kd_eqs=[q.diff() - u])
    kane.kanes_equations([me.Particle("bob", P, m)], [(P, -m * g * N.y)])
    sys = System(kane, constants=CONSTANTS, initial_conditions={q: 1.0}, times=TIMES)
    return sys, sys.integrate()


def test_lagrange_matches_kane():
    _, kane_x = kane_pendulum()
    q = me.dynamicsymbols("theta")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (q, N.z))
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", -l * A.y)
    P.v2pt_theory(O, N, A)
    bob = me.Particle("bob", P, m)
    bob.potential_energy = m * g * P.pos_from(O).dot(N.y)
    lagrange = me.LagrangesMethod(me.Lagrangian(N, bob), [q])
    lagrange.form_lagranges_equations()
    sys = System(lagrange, constants=CONSTANTS, initial_conditions={q: 1.0}, times=TIMES)
    assert sys.states == [q, q.diff()]
    assert [symbol_name(s) for s in sys.states] == ["theta", "theta_d"]
    np.testing.assert_allclose(sys.integrate(), kane_x, atol=1e-7)


def sys_constants(method):
    return equations_of_motion(method).constants


def test_lagrange_with_constraint_and_multiplier():
    """A pendulum in Cartesian coordinates, held by x² + y² = l²."""
    _, kane_x = kane_pendulum()
    x, y = me.dynamicsymbols("x y")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", x * N.x + y * N.y)
    P.set_vel(N, P.pos_from(O).dt(N))
    bob = me.Particle("bob", P, m)
    bob.potential_energy = m * g * y
    lagrange = me.LagrangesMethod(me.Lagrangian(N, bob), [x, y],
                                  hol_coneqs=[x ** 2 + y ** 2 - l ** 2])
    lagrange.form_lagranges_equations()
    # l is only in the configuration constraint (the acceleration-level one
    # does not contain it): still a constant of the system, to be given.
    assert l in sys_constants(lagrange)
    sys = System(lagrange, constants={m: 1.5, g: 9.81, l: 0.8}, times=TIMES)
    assert sys.equations.n_extra == 1
    theta0 = 1.0
    sys.initial_conditions = {x: 0.8 * np.sin(theta0), y: -0.8 * np.cos(theta0)}
    states = sys.integrate(method="DOP853", rtol=1e-11, atol=1e-11)
    theta = np.arctan2(states[:, 0], -states[:, 1])
    np.testing.assert_allclose(theta, kane_x[:, 0], atol=1e-5)


def test_sympy_system_matches_kane():
    _, kane_x = kane_pendulum()
    q, u = me.dynamicsymbols("theta omega")
    ground = me.RigidBody("ground")
    bob = me.Particle("bob", me.Point("P"), m)
    system = me.System.from_newtonian(ground)
    link = me.ReferenceFrame("A")
    joint = me.PinJoint("pin", ground, bob, coordinates=q, speeds=u,
                        child_point=l * link.y, child_interframe=link,
                        joint_axis=ground.z)
    system.add_joints(joint)
    system.apply_uniform_gravity(-g * ground.y)
    system.form_eoms()
    sys = System(system, constants=CONSTANTS, initial_conditions={q: 1.0}, times=TIMES)
    assert sys.states == [q, u]
    np.testing.assert_allclose(sys.integrate(), kane_x, atol=1e-7)


def test_symbols_are_found_and_classified(seed_model):
    eom = equations_of_motion(seed_model.kane)
    assert [str(s) for s in eom.constants] == [
        "I_{B_bo}", "c", "g", "k", "k_T", "l", "m_a", "m_b", "m_c"]
    assert eom.specifieds == (seed_model.F, seed_model.T)
    assert eom.angle_coordinates == seed_model.q[1:]


@pytest.mark.parametrize("hash_seed", ["1", "2", "12345"])
def test_orders_do_not_depend_on_hash_seed(hash_seed):
    script = textwrap.dedent("""
        from multibody.models import n_link_pendulum_on_cart
        sys = n_link_pendulum_on_cart(3, joint_torques=True)
        print(sys.states, sys.constants_symbols, sys.specifieds_symbols)
    """)
    env = {"PYTHONHASHSEED": hash_seed, "PATH": "/usr/bin:/bin"}
    if "PYTHONPATH" in os.environ:  # the sources under test, not an installed copy
        env["PYTHONPATH"] = os.environ["PYTHONPATH"]
    out = subprocess.run([python.executable, "-c", script], env=env, check=True,
                         capture_output=True, text=True).stdout
    assert out.strip() == ("[q0(t), q1(t), q2(t), q3(t), u0(t), u1(t), u2(t), u3(t)] "
                           "SymbolSet({g, l1, l2, l3, m0, m1, m2, m3}) "
                           "SymbolSet({F(t), T1(t), T2(t), T3(t)})")
