"""formulation="articulated": u' equal to the dense path's and to SymPy's KanesMethod."""

import warnings

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me
from sympy.printing.numpy import NumPyPrinter

from multibody import System
from multibody.formulation import ARTICULATED_FROM, FormulationWarning, equations_of_motion
from multibody.models.chain_3d import derive as derive_chain
from multibody.models.n_link_pendulum_on_cart import derive as derive_n_link


def accelerations(eom):
    """``g(t, x, p, r) -> u'``: M solved numerically (M = 1 on the articulated path)."""
    plain = eom.plain_symbols
    program = eom.plain_program()
    # (terms printed in SymPy's order, not sorted for display: most of the time)
    printer = NumPyPrinter({"fully_qualified_modules": False, "inline": True,
                            "allow_unknown_functions": True, "user_functions": {},
                            "order": "none"})
    f = sm.lambdify((plain["t"], plain["x"], plain["p"], plain["r"]), eom.plain(),
                    modules="numpy", printer=printer,
                    cse=(lambda exprs: (program, exprs)) if program else False)
    n_q, n_m = len(eom.coordinates), eom.mass_matrix.shape[0]

    def g(t, x, p, r):
        flat = np.array(f(t, x, p, r), dtype=float)
        m = flat[n_q:n_q + n_m * n_m].reshape(n_m, n_m)
        return np.linalg.solve(m, flat[n_q + n_m * n_m:])
    return g


def assert_same_accelerations(new, old, samples=3, seed=1):
    assert new.mass_matrix == sm.eye(len(new.speeds)), "not the articulated path"
    assert new.states == old.states and new.constants == old.constants
    assert new.specifieds == old.specifieds
    a, b = accelerations(new), accelerations(old)
    rng = np.random.default_rng(seed)
    for _ in range(samples):
        t = rng.uniform(0, 1)
        x = rng.uniform(-1, 1, len(new.states))
        p = rng.uniform(0.5, 2.0, len(new.constants))
        r = rng.normal(size=len(new.specifieds))
        got, want = a(t, x, p, r), b(t, x, p, r)
        assert np.max(np.abs(got - want)) <= 1e-10 * np.max(np.abs(want))


def _both(make):
    """The articulated and the dense equations of two fresh descriptions."""
    return (equations_of_motion(make().system, formulation="articulated"),
            equations_of_motion(make().system, formulation="dense"))


@pytest.mark.parametrize("n", [1, 2, 5, 32])
def test_n_link_pendulum_equals_the_dense_path(n):
    new, old = _both(lambda: derive_n_link(n, joint_torques=True))
    assert_same_accelerations(new, old)


@pytest.mark.parametrize("n", [1, 3, 8])
def test_chain_3d_with_products_of_inertia_equals_the_dense_path(n):
    new, old = _both(lambda: derive_chain(n, joint_torques=True))
    assert_same_accelerations(new, old)


def test_n_link_pendulum_equals_sympys_kanes_method():
    # A truth the recursion did not make: SymPy's kanes_equations() and M^-1 f.
    model = derive_n_link(3, joint_torques=True)
    new = equations_of_motion(model.system, formulation="articulated")
    assert_same_accelerations(new, equations_of_motion(derive_n_link(3, joint_torques=True,
                                                                     formed=True).kane))


@pytest.mark.parametrize("n", [1, 4, 32])
def test_points_located_only_equal_the_v2pt_description(n):
    # No v2pt_theory: multibody finds each velocity from the position, link by link.
    new = equations_of_motion(derive_n_link(n, joint_torques=True, v2pt=False).system,
                              formulation="articulated")
    assert_same_accelerations(new, equations_of_motion(
        derive_n_link(n, joint_torques=True).system, formulation="dense"))
    dense = equations_of_motion(derive_n_link(n, v2pt=False).system, formulation="dense")
    assert dense.mass_matrix != sm.eye(n + 1)
    assert_same_accelerations(equations_of_motion(derive_n_link(n, v2pt=False).system,
                                                  formulation="articulated"), dense)


def test_points_located_only_equal_sympys_automatic_velocities():
    # SymPy's own Point.vel (automatic velocities) and kanes_equations(): a truth
    # the recursion did not make; the points hang from a moving, tilted frame.
    q, u = me.dynamicsymbols("q0:3"), me.dynamicsymbols("u0:3")
    l, m, g = sm.symbols("l m g")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    cart = O.locatenew("C", q[0] * N.x)
    cart.set_vel(N, u[0] * N.x)
    A = N.orientnew("A", "Axis", (q[1], N.z))
    A.set_ang_vel(N, u[1] * N.z)
    B = A.orientnew("B", "Axis", (q[2], A.z))
    B.set_ang_vel(N, (u[1] + u[2]) * N.z)     # set in N: read directly
    P1 = cart.locatenew("P1", -l * A.y)
    P2 = P1.locatenew("P2", -l * B.y + l / 3 * A.x)
    bodies = [me.Particle("c", cart, m), me.Particle("p1", P1, 2 * m),
              me.Particle("p2", P2, m / 2)]
    loads = [(p.point, -p.mass * g * N.y) for p in bodies]
    kdes = [qi.diff() - ui for qi, ui in zip(q, u)]

    def system():
        s = me.System(N, O)
        s.add_coordinates(*q)
        s.add_speeds(*u)
        s.add_kdes(*kdes)
        s.add_bodies(*bodies)
        s.add_loads(*loads)
        return s
    new = equations_of_motion(system(), formulation="articulated")
    assert not P2._vel_dict, "multibody set no velocity on the points"
    kane = me.KanesMethod(N, q, u, kd_eqs=kdes)
    kane.kanes_equations(bodies, loads)           # SymPy's Point.vel fills them in
    assert_same_accelerations(new, equations_of_motion(kane))


def test_chain_3d_equals_sympys_kanes_method():
    new = equations_of_motion(derive_chain(2).system, formulation="articulated")
    assert_same_accelerations(new, equations_of_motion(derive_chain(2, formed=True).kane))


def _tree(formed=False):
    """A branching tree of rigid bodies: link 1 at O, links 2 and 3 on its tip, 4 on 2's.

    Each link oriented in N (body-fixed angular speeds, as chain_3d), its mass
    centre off the link's axis, a spring-damper torque in N.z on link 3 and
    a force on link 4's tip.
    """
    parent = [None, 0, 0, 1]
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    g, k, c = sm.symbols("g k c")
    tips, bodies, loads, q_all, u_all, kdes = [], [], [], [], [], []
    for i, up in enumerate(parent):
        q = me.dynamicsymbols(f"q{i}_1:4")
        u = me.dynamicsymbols(f"u{i}_1:4")
        m, l, d = sm.symbols(f"m{i} l{i} d{i}")
        A = N.orientnew(f"A{i}", "Body", q, "XYZ")
        w = A.ang_vel_in(N)
        kdes += [w.dot(A.x) - u[0], w.dot(A.y) - u[1], w.dot(A.z) - u[2]]
        A.set_ang_vel(N, u[0] * A.x + u[1] * A.y + u[2] * A.z)
        base = O if up is None else tips[up]
        G = base.locatenew(f"G{i}", d * A.x - l / 2 * A.y)
        G.v2pt_theory(base, N, A)
        P = base.locatenew(f"P{i}", -l * A.y)
        P.v2pt_theory(base, N, A)
        tips.append(P)
        inertia = me.inertia(A, *sm.symbols(f"Ixx{i} Iyy{i} Izz{i} Ixy{i} Iyz{i} Izx{i}"))
        bodies.append(me.RigidBody(f"link{i}", G, A, m, (inertia, G)))
        loads.append((G, -m * g * N.y))
        if i == 2:
            loads.append((A, (-k * q[2] - c * u[2]) * N.z))
        q_all += q
        u_all += u
    F = me.dynamicsymbols("F")
    loads.append((tips[3], F * N.x))
    system = me.System(N, O)
    system.add_coordinates(*q_all)
    system.add_speeds(*u_all)
    system.add_kdes(*kdes)
    system.add_bodies(*bodies)
    system.add_loads(*loads)
    kane = None
    if formed:
        kane = me.KanesMethod(N, q_all, u_all, kd_eqs=kdes)
        kane.kanes_equations(bodies, loads=loads)
    return system, kane


def test_a_branching_tree_equals_the_dense_path_and_sympy():
    new = equations_of_motion(_tree()[0], formulation="articulated")
    assert_same_accelerations(new, equations_of_motion(_tree()[0], formulation="dense"))
    assert_same_accelerations(new, equations_of_motion(_tree(formed=True)[1]))


def test_auto_takes_the_recursion_for_big_trees_only():
    small = equations_of_motion(derive_n_link(ARTICULATED_FROM - 2).system)
    assert small.mass_matrix != sm.eye(ARTICULATED_FROM - 1)
    big = equations_of_motion(derive_n_link(ARTICULATED_FROM).system)
    assert big.mass_matrix == sm.eye(ARTICULATED_FROM + 1)
    dense = equations_of_motion(derive_n_link(ARTICULATED_FROM).system, formulation="dense")
    assert dense.mass_matrix != sm.eye(ARTICULATED_FROM + 1)


def test_a_bad_formulation_is_named():
    with pytest.raises(ValueError, match="'aba'"):
        System(derive_n_link(2).system, formulation="aba")


def _rigid(name, frame=None):
    """A rigid link with its own mass and a full inertia (products of inertia too)."""
    frame = frame or me.ReferenceFrame(f"{name}_frame")
    centre = me.Point(f"{name}_centre")
    inertia = me.inertia(frame, *sm.symbols(f"{name}_Ixx {name}_Iyy {name}_Izz "
                                            f"{name}_Ixy {name}_Iyz {name}_Izx"))
    return me.RigidBody(name, centre, frame, sm.Symbol(f"{name}_m"), (inertia, centre))


def _pin_chain(n, cart=False, axes="z"):
    """Links on PinJoints (angles relative to the link before), a sympy System.

    With ``cart``, the chain hangs from a PrismaticJoint cart. Each link's
    joint is at its parent's tip, its mass centre off its axis; ``axes``
    cycles the joint axes (``"xz"``: a 3D chain of alternating axes). A
    torque input acts at the last joint, a force input on the last link.
    """
    ground = me.RigidBody("ground")
    system = me.System.from_newtonian(ground)
    g = sm.Symbol("g")
    parent, tip = ground, None
    if cart:
        parent = _rigid("cart")
        q, u = me.dynamicsymbols("x v")
        system.add_joints(me.PrismaticJoint("slider", ground, parent, q, u,
                                            joint_axis=ground.frame.x))
    for i in range(n):
        link = _rigid(f"link{i}")
        q, u = me.dynamicsymbols(f"q{i} u{i}")
        l, d = sm.symbols(f"l{i} d{i}")
        axis = getattr(parent.frame, axes[i % len(axes)])
        system.add_joints(me.PinJoint(f"J{i}", parent, link, q, u, parent_point=tip,
                                      child_point=l / 2 * link.frame.y + d * link.frame.x,
                                      joint_axis=axis))
        tip = -sm.Symbol(f"l{i}") / 2 * link.frame.y - d * link.frame.x
        parent = link
    system.apply_uniform_gravity(-g * ground.frame.y)
    T, F = me.dynamicsymbols("T F")
    system.add_loads(me.Torque(parent, T * parent.frame.z), me.Force(parent, F * ground.frame.x))
    return system


def _spherical_chain(n):
    """A 3D chain of rigid links on SphericalJoints (three speeds each, relative)."""
    ground = me.RigidBody("ground")
    system = me.System.from_newtonian(ground)
    parent, tip = ground, None
    for i in range(n):
        link = _rigid(f"link{i}")
        q, u = me.dynamicsymbols(f"q{i}_1:4"), me.dynamicsymbols(f"u{i}_1:4")
        l = sm.Symbol(f"l{i}")
        system.add_joints(me.SphericalJoint(f"J{i}", parent, link, q, u, parent_point=tip,
                                            child_point=l / 2 * link.frame.y))
        tip = -l / 2 * link.frame.y
        parent = link
    system.apply_uniform_gravity(-sm.Symbol("g") * ground.frame.y)
    return system


def _joint_tree():
    """A branching tree of joints: a cart, a link on it, two on that link's tip, one on one."""
    ground = me.RigidBody("ground")
    system = me.System.from_newtonian(ground)
    cart, a, b, c, e = (_rigid(name) for name in ["cart", "a", "b", "c", "e"])
    dyn = me.dynamicsymbols
    la, lb = sm.symbols("la lb")
    system.add_joints(
        me.PrismaticJoint("slider", ground, cart, dyn("x"), dyn("v"), joint_axis=ground.frame.x),
        me.PinJoint("Ja", cart, a, dyn("qa"), dyn("ua"), child_point=la * a.frame.y,
                    joint_axis=cart.frame.z),
        me.PinJoint("Jb", a, b, dyn("qb"), dyn("ub"), parent_point=-la * a.frame.y,
                    child_point=lb * b.frame.y, joint_axis=a.frame.x),
        me.SphericalJoint("Jc", a, c, dyn("qc1:4"), dyn("uc1:4"),
                          parent_point=-la * a.frame.y, child_point=lb * c.frame.x),
        me.PrismaticJoint("Je", b, e, dyn("s"), dyn("w"), parent_point=-lb * b.frame.y,
                          joint_axis=b.frame.y))
    system.apply_uniform_gravity(-sm.Symbol("g") * ground.frame.y)
    k = sm.Symbol("k")
    system.add_loads(me.Force(e, -k * dyn("s") * b.frame.y))
    return system


def _classic_relative(n, position_in_n=False):
    """Kane's textbook chain: B_i = B_(i-1).orientnew(q_i), set_ang_vel(B_(i-1)), v2pt_theory.

    With ``position_in_n`` each link's position is written in N's components
    (its absolute angle spelled out), so no link's velocity is a transfer.
    """
    q, u = me.dynamicsymbols(f"q1:{n + 1}"), me.dynamicsymbols(f"u1:{n + 1}")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    frames, points, bodies, loads = [N], [O], [], []
    for i in range(n):
        m, l = sm.symbols(f"m{i} l{i}")
        B = frames[-1].orientnew(f"B{i}", "Axis", (q[i], frames[-1].z))
        B.set_ang_vel(frames[-1], u[i] * frames[-1].z)
        angle = sum(q[:i + 1])
        r = l * (sm.cos(angle) * N.x + sm.sin(angle) * N.y) if position_in_n else l * B.x
        P = points[-1].locatenew(f"P{i}", r)
        P.v2pt_theory(points[-1], N, B)
        frames.append(B)
        points.append(P)
        bodies.append(me.Particle(f"pa{i}", P, m))
        loads.append((P, -m * sm.Symbol("g") * N.y))
    kdes = [qi.diff() - ui for qi, ui in zip(q, u)]
    return me.KanesMethod(N, q, u, kd_eqs=kdes), bodies, loads


def _formed_by_sympy(system):
    system.form_eoms()
    return equations_of_motion(system)


@pytest.mark.parametrize("n", [1, 3, 32])
def test_a_pin_joint_chain_on_a_cart_equals_the_dense_path(n):
    new = equations_of_motion(_pin_chain(n, cart=True), formulation="articulated")
    assert_same_accelerations(new, equations_of_motion(_pin_chain(n, cart=True),
                                                       formulation="dense"))


@pytest.mark.parametrize("n", [2, 16])
def test_a_planar_pin_joint_chain_equals_the_dense_path(n):
    new = equations_of_motion(_pin_chain(n), formulation="articulated")
    assert_same_accelerations(new, equations_of_motion(_pin_chain(n), formulation="dense"))


def test_pin_joint_chains_equal_sympys_form_eoms():
    # A truth the recursion did not make: SymPy's own System.form_eoms() and M^-1 f.
    for make in (lambda: _pin_chain(3, cart=True), lambda: _pin_chain(3, axes="xz")):
        new = equations_of_motion(make(), formulation="articulated")
        assert_same_accelerations(new, _formed_by_sympy(make()))


@pytest.mark.parametrize("n", [2, 12])
def test_a_3d_pin_joint_chain_of_alternating_axes_equals_the_dense_path(n):
    new = equations_of_motion(_pin_chain(n, axes="xz"), formulation="articulated")
    assert_same_accelerations(new, equations_of_motion(_pin_chain(n, axes="xz"),
                                                       formulation="dense"))


@pytest.mark.parametrize("n", [2, 8])
def test_a_spherical_joint_chain_equals_the_dense_path(n):
    new = equations_of_motion(_spherical_chain(n), formulation="articulated")
    assert_same_accelerations(new, equations_of_motion(_spherical_chain(n),
                                                       formulation="dense"))


def test_a_spherical_joint_chain_equals_sympys_form_eoms():
    new = equations_of_motion(_spherical_chain(2), formulation="articulated")
    assert_same_accelerations(new, _formed_by_sympy(_spherical_chain(2)))


def _interframe_chain(n):
    """PinJoints between intermediate frames (aligned to vectors) and about frames' z."""
    ground = me.RigidBody("ground")
    system = me.System.from_newtonian(ground)
    parent = ground
    for i in range(n):
        link = _rigid(f"link{i}")
        q, u = me.dynamicsymbols(f"q{i} u{i}")
        l = sm.Symbol(f"l{i}")
        if i % 2:
            kw = dict(parent_interframe=parent.frame.x + parent.frame.y,
                      child_interframe=link.frame.z, parent_point=-l * parent.frame.y)
        else:       # the first in the ground's own z, the others in their parent's
            kw = dict(joint_axis=ground.frame.z if i == 0 else parent.frame.z)
        system.add_joints(me.PinJoint(f"J{i}", parent, link, q, u,
                                      child_point=l * link.frame.y, **kw))
        parent = link
    system.apply_uniform_gravity(-sm.Symbol("g") * ground.frame.y)
    return system


def test_pin_joints_between_intermediate_frames_equal_the_dense_path():
    new = equations_of_motion(_interframe_chain(6), formulation="articulated")
    assert_same_accelerations(new, equations_of_motion(_interframe_chain(6),
                                                       formulation="dense"))


def test_a_branching_tree_of_joints_equals_the_dense_path_and_sympy():
    new = equations_of_motion(_joint_tree(), formulation="articulated")
    assert_same_accelerations(new, equations_of_motion(_joint_tree(), formulation="dense"))
    assert_same_accelerations(new, _formed_by_sympy(_joint_tree()))


@pytest.mark.parametrize("n", [1, 4, 20])
def test_the_classic_relative_angle_kane_chain_equals_the_dense_path(n):
    kane, bodies, loads = _classic_relative(n)
    new = equations_of_motion(kane, bodies, loads, formulation="articulated")
    kane, bodies, loads = _classic_relative(n)
    assert_same_accelerations(new, equations_of_motion(kane, bodies, loads, formulation="dense"))
    if n <= 4:
        kane, bodies, loads = _classic_relative(n)
        kane.kanes_equations(bodies, loads)
        assert_same_accelerations(new, equations_of_motion(kane))


def test_relative_joints_are_formed_in_o_n():
    # auto takes the recursion; the program grows like n (the dense M like n^2).
    sizes = {}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for n in (16, 32):
            eom = equations_of_motion(_pin_chain(n, cart=True))
            assert eom.mass_matrix == sm.eye(n + 1)
            sizes[n] = len(eom.program)
        # (SymPy's v2pt_theory description is O(n^2): 3/2 of the links, not twice)
        small, big = ARTICULATED_FROM, 3 * ARTICULATED_FROM // 2
        for n in (small, big):
            kane, bodies, loads = _classic_relative(n)
            eom = equations_of_motion(kane, bodies, loads)
            assert eom.mass_matrix == sm.eye(n)
            sizes[n, "classic"] = len(eom.program)
    assert 1.8 < sizes[32] / sizes[16] < 2.2
    assert 1.35 < sizes[big, "classic"] / sizes[small, "classic"] < 1.65


def test_velocities_holding_every_speed_before_are_formed_dense_with_a_note():
    # Positions written in N's components: no link's velocity is omega x r of a
    # frame, so each holds every speed before it and the groups merge.
    kane, bodies, loads = _classic_relative(8, position_in_n=True)
    with pytest.warns(FormulationWarning, match="share their velocities"):
        eom = equations_of_motion(kane, bodies, loads, formulation="articulated")
    assert eom.mass_matrix != sm.eye(8)
    kane, bodies, loads = _classic_relative(4, position_in_n=True)
    kane.kanes_equations(bodies, loads)
    kane4, bodies4, loads4 = _classic_relative(4, position_in_n=True)
    dense = equations_of_motion(kane4, bodies4, loads4, formulation="dense")
    a, b = accelerations(dense), accelerations(equations_of_motion(kane))
    x = np.linspace(-0.7, 0.9, 8)
    p = np.linspace(0.6, 1.7, len(dense.constants))
    np.testing.assert_allclose(a(0.0, x, p, []), b(0.0, x, p, []), rtol=1e-10)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # auto: silently dense
        kane, bodies, loads = _classic_relative(ARTICULATED_FROM, position_in_n=True)
        assert equations_of_motion(kane, bodies, loads).mass_matrix != sm.eye(ARTICULATED_FROM)


def test_a_pin_joint_trajectory_equals_the_dense_path():
    def make(formulation):
        return System(_pin_chain(12, cart=True), formulation=formulation,
                      times=np.linspace(0, 0.5, 11))
    new, old = make("articulated"), make("dense")
    assert new.equations.mass_matrix == sm.eye(13)
    assert old.equations.mass_matrix != sm.eye(13)

    def value(name):
        if name == "g":
            return 9.81
        if name[0] in "ld" and name[1:].isdigit():
            return 0.05
        if "_I" in name:
            return 0.02 if name[-2] == name[-1] else 0.001
        return 0.1
    for sys in (new, old):
        sys.constants = {c: value(str(c)) for c in sys.equations.constants}
        sys.specifieds = dict.fromkeys(sys.equations.specifieds, 0.01)
        sys.initial_conditions = {qi: 0.1 * (-1) ** i
                                  for i, qi in enumerate(sys.equations.coordinates)}
    x_new = new.integrate(rtol=1e-11, atol=1e-11)
    x_old = old.integrate(rtol=1e-11, atol=1e-11)
    assert np.max(np.abs(x_new - x_old)) <= 1e-8
    assert np.max(np.abs(x_old[-1] - x_old[0])) > 1e-3       # it moved


def test_a_constrained_model_is_formed_dense_with_a_note():
    q1, q2, u1, u2 = me.dynamicsymbols("q1 q2 u1 u2")
    m, l = sm.symbols("m l")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", q1 * N.x + q2 * N.y)
    P.set_vel(N, u1 * N.x + u2 * N.y)
    kane = me.KanesMethod(N, [q1], [u1], kd_eqs=[q1.diff() - u1, q2.diff() - u2],
                          q_dependent=[q2], u_dependent=[u2],
                          configuration_constraints=[q1 ** 2 + q2 ** 2 - l ** 2],
                          velocity_constraints=[q1 * u1 + q2 * u2])
    with pytest.warns(FormulationWarning, match="constraints"):
        eom = equations_of_motion(kane, [me.Particle("p", P, m)], [(P, -m * N.y)],
                                  formulation="articulated")
    assert eom.mass_matrix.shape == (2, 2) and eom.mass_matrix != sm.eye(2)


def test_compiled_trajectory_equals_the_dense_path():
    def run(formulation):
        model = derive_n_link(20)
        constants = dict.fromkeys(model.m, 0.05)
        constants.update(dict.fromkeys(model.l[1:], 0.05))
        constants[model.g] = 9.81
        sys = System(model.system, constants=constants, specifieds={model.F: 0.1},
                     initial_conditions={qi: 0.05 * (-1) ** i for i, qi in enumerate(model.q)},
                     times=np.linspace(0, 0.5, 11), formulation=formulation)
        return sys, sys.integrate(rtol=1e-11, atol=1e-11)
    new, x_new = run("articulated")
    assert new.equations.mass_matrix == sm.eye(21)
    old, x_old = run("dense")
    assert np.max(np.abs(x_new - x_old)) <= 1e-8
    state = x_old[5]
    assert np.allclose(new.rhs(state, 0.1), old.rhs(state, 0.1), rtol=1e-10, atol=1e-12)


def test_c_numpy_engines_and_jacobian_split_in_parts_equal_the_dense_path(monkeypatch, tmp_path):
    from multibody.codegen import c_engine, program_c
    from multibody.codegen import compile as compile_module
    from multibody.codegen.c_engine import CEngine
    from multibody.codegen.numpy_engine import NumpyEngine

    new, old = _both(lambda: derive_n_link(6, joint_torques=True))
    c_old = CEngine(old, {})
    c_whole = CEngine(new, {})
    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(c_engine, "LOCALS_LIMIT", 10)
    monkeypatch.setattr(compile_module, "STATEMENTS_PER_PART", 40)
    monkeypatch.setattr(c_engine, "_generator_digest", lambda: "articulated split for the test")
    monkeypatch.setattr(program_c, "LOCALS_LIMIT", 10)
    monkeypatch.setattr(program_c, "CHUNK", 25)
    c_split = CEngine(new, {})
    assert len(list(c_split.library_path.parent.glob("model_part*.c"))) >= 2
    numpy = NumpyEngine(new, {})
    rng = np.random.default_rng(7)
    for _ in range(3):
        x = rng.uniform(-1, 1, len(new.states))
        p = rng.uniform(0.5, 2, len(new.constants))
        r = rng.normal(size=len(new.specifieds))
        want = c_old.rhs(0.2, x, p, r)
        for engine in (c_whole, c_split, numpy):
            np.testing.assert_allclose(engine.rhs(0.2, x, p, r), want, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(c_whole.jacobian(0.2, x, p, r), c_old.jacobian(0.2, x, p, r),
                                   rtol=1e-8, atol=1e-10)


def test_a_speed_that_moves_no_mass_is_named():
    from multibody.errors import ModelError
    q1, q2, u1, u2 = me.dynamicsymbols("q1 q2 u1 u2")
    m = sm.Symbol("m")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", q1 * N.x)
    P.set_vel(N, u1 * N.x)
    Q = P.locatenew("Q", q2 * N.y)
    Q.set_vel(N, u1 * N.x + u2 * N.y)
    kane = me.KanesMethod(N, [q1, q2], [u1, u2], kd_eqs=[q1.diff() - u1, q2.diff() - u2])
    with pytest.raises(ModelError, match="u2"), warnings.catch_warnings():
        warnings.simplefilter("ignore", FormulationWarning)
        System(kane, bodies=[me.Particle("p", P, m)], loads=[(Q, -m * N.y)],
               formulation="articulated")


def test_linearize_equals_the_dense_path():
    def linear(formulation):
        model = derive_n_link(4)
        constants = dict.fromkeys(model.m, 0.3)
        constants.update(dict.fromkeys(model.l[1:], 0.25))
        constants[model.g] = 9.81
        sys = System(model.system, constants=constants, formulation=formulation)
        point = {qi: 0.1 * i for i, qi in enumerate(model.q)}
        point.update({ui: 0.2 - 0.05 * i for i, ui in enumerate(model.u)})
        return sys.linearize(point)
    new, old = linear("articulated"), linear("dense")
    np.testing.assert_allclose(new.A, old.A, rtol=1e-9, atol=1e-9 * np.abs(old.A).max())
    np.testing.assert_allclose(new.B, old.B, rtol=1e-9, atol=1e-9 * np.abs(old.B).max())
