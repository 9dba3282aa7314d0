"""multibody's own forming against SymPy's kanes_equations(): same M and f, clear errors."""

import warnings

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System
from multibody.codegen.c_engine import CEngine
from multibody.codegen.numpy_engine import NumpyEngine
from multibody.errors import ModelError
from multibody.formulation import FormulationWarning, equations_of_motion, form_equations
from multibody.models import chain_3d, n_link_pendulum_on_cart
from multibody.models import chain_3d as chain_module  # noqa: F401
from multibody.models.chain_3d import derive as derive_chain
from multibody.models.multidof_holonomic import derive as derive_seed
from multibody.models.n_link_pendulum_on_cart import derive as derive_n_link


def evaluator(eom):
    """``f(t, x, p, r)`` -> kinematics, M row-major and f, as numbers (the program included)."""
    plain = eom.plain_symbols
    program = eom.plain_program()
    return sm.lambdify((plain["t"], plain["x"], plain["p"], plain["r"]), eom.plain(),
                       cse=(lambda exprs: (program, exprs)) if program else False)


def assert_same_equations(new, old, samples=4, seed=0):
    """The same states, constants, inputs; kinematics, M and f equal to 1e-10 relative."""
    assert new.program, "not formed by multibody"
    assert not old.program
    assert new.states == old.states
    assert new.constants == old.constants
    assert new.specifieds == old.specifieds
    assert new.mass_matrix.shape == old.mass_matrix.shape
    f_new, f_old = evaluator(new), evaluator(old)
    rng = np.random.default_rng(seed)
    n_q, n_m = len(new.coordinates), new.mass_matrix.shape[0]
    for _ in range(samples):
        t = rng.uniform(0, 1)
        x = rng.uniform(-1, 1, len(new.states))
        p = rng.uniform(0.5, 2.0, len(new.constants))
        r = rng.normal(size=len(new.specifieds))
        a = np.array(f_new(t, x, p, r), dtype=float)
        b = np.array(f_old(t, x, p, r), dtype=float)
        for part in (slice(0, n_q), slice(n_q, n_q + n_m * n_m), slice(n_q + n_m * n_m, None)):
            scale = max(np.max(np.abs(b[part]), initial=0.0), 1e-300)
            assert np.max(np.abs(a[part] - b[part]), initial=0.0) <= 1e-10 * scale


def test_seed():
    new = derive_seed(formed=False)
    eom = equations_of_motion(new.kane, new.bodies, new.loads)
    assert_same_equations(eom, equations_of_motion(derive_seed().kane))
    # The hand-written velocities are used as they are: the seed's u2 is not a q'.
    assert eom.kinematics != sm.Matrix(eom.speeds)


@pytest.mark.parametrize("n", [1, 3])
def test_n_link_pendulum_with_specified_force_and_torques(n):
    model = derive_n_link(n, joint_torques=True, formed=True)
    new = System(derive_n_link(n, joint_torques=True).system, constants={})
    assert len(new.specifieds_symbols) == n + 1
    assert_same_equations(new.equations, equations_of_motion(model.kane))


def test_chain_3d_with_products_of_inertia_and_torques():
    model = derive_chain(2, joint_torques=True, formed=True)
    eom = form_equations(derive_chain(2, joint_torques=True).system)
    assert_same_equations(eom, equations_of_motion(model.kane), samples=3)


def test_catalog_uses_the_new_path():
    assert n_link_pendulum_on_cart(2).equations.program
    sys = chain_3d(1)
    assert sys.equations.program
    x = sys.integrate()
    assert np.all(np.isfinite(x))


def _hand_written():
    """Velocities set by hand (no positions), an acceleration set by hand, a specified force."""
    q1, q2, u1, u2 = me.dynamicsymbols("q1 q2 u1 u2")
    F = me.dynamicsymbols("F")
    m, c, k, j, a = sm.symbols("m c k j a")
    N = me.ReferenceFrame("N")
    B = N.orientnew("B", "Axis", (q2, N.z))
    B.set_ang_vel(N, u2 * N.z)
    P = me.Point("P")
    P.set_vel(N, u1 * N.x + a * u2 * sm.cos(q2) * B.y)
    Q = me.Point("Q")
    Q.set_vel(N, u1 * B.x)
    Q.set_acc(N, Q.vel(N).dt(N))
    bodies = [me.RigidBody("plate", P, B, m, (me.inertia(B, j, 2 * j, 3 * j, j / 5), P)),
              me.Particle("bead", Q, m / 3)]
    loads = [(P, (F - k * q1 - c * u1) * N.x), (B, -c * u2 * N.z), (Q, -m * 9.81 * N.y)]
    # u1 is not q1': the kinematics are q1' = u1 - a u2, q2' = u2 / 2.
    kdes = [q1.diff() - u1 + a * u2, 2 * q2.diff() - u2]
    return N, (q1, q2), (u1, u2), kdes, bodies, loads


def test_hand_written_velocities():
    N, q, u, kdes, bodies, loads = _hand_written()
    new = equations_of_motion(me.KanesMethod(N, q, u, kd_eqs=kdes), bodies, loads)
    old = me.KanesMethod(N, q, u, kd_eqs=kdes)
    old.kanes_equations(bodies, loads)
    assert_same_equations(new, equations_of_motion(old))


def _rolling_disc():
    """A disc rolling without slip: 3 dependent speeds (nonholonomic constraints)."""
    q1, q2, q3, q4, q5 = me.dynamicsymbols("q1:6")
    u1, u2, u3, u4, u5, u6 = me.dynamicsymbols("u1:7")
    r, m, g = sm.symbols("r m g")
    N = me.ReferenceFrame("N")
    Y = N.orientnew("Y", "Axis", (q1, N.z))
    L = Y.orientnew("L", "Axis", (q2, Y.x))
    R = L.orientnew("R", "Axis", (q3, L.y))
    w = R.ang_vel_in(N)
    R.set_ang_vel(N, u1 * L.x + u2 * L.y + u3 * L.z)
    C = me.Point("C")
    C.set_vel(N, u4 * L.x + u5 * (Y.z ^ L.x) + u6 * Y.z)
    Dmc = C.locatenew("Dmc", r * L.z)
    Dmc.v2pt_theory(C, N, R)
    vc = [C.vel(N) & uv for uv in (L.x, L.y, L.z)]
    kdes = [w.dot(L.x) - u1, w.dot(L.y) - u2, w.dot(L.z) - u3,
            q4.diff() - u4, q5.diff() - u5]
    # q4, q5: where the contact point is (a simplified planar location).
    inertia = me.inertia(L, m * r**2 / 4, m * r**2 / 2, m * r**2 / 4)
    disc = me.RigidBody("disc", Dmc, R, m, (inertia, Dmc))
    loads = [(Dmc, -m * g * Y.z)]
    return (N, (q1, q2, q3, q4, q5), (u1, u2, u3), (u4, u5, u6), kdes, vc, [disc], loads)


def test_dependent_speeds():
    N, q, u_ind, u_dep, kdes, vc, bodies, loads = _rolling_disc()

    def kane():
        return me.KanesMethod(N, q, u_ind, kd_eqs=kdes, u_dependent=u_dep,
                              velocity_constraints=vc)
    new = equations_of_motion(kane(), bodies, loads)
    old = kane()
    old.kanes_equations(bodies, loads)
    assert_same_equations(new, equations_of_motion(old), samples=3)


def test_sympy_system_with_joints():
    """A sympy System built from joints, unformed: the same as its form_eoms()."""
    def build():
        q1, q2, u1, u2 = me.dynamicsymbols("q1 q2 u1 u2")
        m, l, g, k = sm.symbols("m l g k")
        ground = me.RigidBody("ground")
        system = me.System.from_newtonian(ground)
        cart = me.RigidBody("cart", mass=m)
        arm = me.RigidBody("arm", mass=m)
        slider = me.PrismaticJoint("slider", ground, cart, q1, u1, joint_axis=ground.x)
        pin = me.PinJoint("pin", cart, arm, q2, u2, child_point=l * arm.y,
                          joint_axis=cart.frame.z)
        system.add_joints(slider, pin)
        system.add_loads(me.Force(arm, -m * g * ground.y), me.Force(cart, -k * q1 * ground.x))
        return system
    new = System(build(), constants={})
    old = build()
    old.form_eoms()
    assert_same_equations(new.equations, equations_of_motion(old))


def test_auxiliary_speeds_are_formed_by_sympy_with_a_note():
    q, u, ua = me.dynamicsymbols("q u ua")
    m = sm.symbols("m")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", q * N.x)
    P.set_vel(N, u * N.x + ua * N.y)
    kane = me.KanesMethod(N, [q], [u], kd_eqs=[q.diff() - u], u_auxiliary=[ua])
    with pytest.warns(FormulationWarning, match="auxiliary speeds"):
        eom = equations_of_motion(kane, [me.Particle("p", P, m)], [(P, -q * N.x)])
    assert not eom.program and eom.mass_matrix == sm.Matrix([[m]])
    assert eom.auxiliary_speeds == (ua,) and not eom.specifieds
    assert eom.reactions == (("reaction_ua", 0),)      # nothing pulls off the line


def test_a_formulation_warning_names_the_line_that_made_the_system():
    """Through System and the names multibody.equations and multibody.formulation give
    equations_of_motion, a FormulationWarning points at the caller's line (here), not
    into multibody: its filters and its once-per-line display are the user's."""
    import multibody.formulation

    q, u, ua, R = me.dynamicsymbols("q u ua R")
    m = sm.symbols("m")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", q * N.x)
    P.set_vel(N, u * N.x + ua * N.y)

    def kane():
        return me.KanesMethod(N, [q], [u], kd_eqs=[q.diff() - u], u_auxiliary=[ua])
    bodies, loads = [me.Particle("p", P, m)], [(P, -q * N.x)]
    for make in (lambda: System(kane(), bodies=bodies, loads=loads),
                 lambda: equations_of_motion(kane(), bodies, loads),
                 lambda: multibody.formulation.equations_of_motion(kane(), bodies, loads)):
        with pytest.warns(FormulationWarning, match="auxiliary speeds") as record:
            make()
        assert [w.filename for w in record] == [__file__]
    ub = me.dynamicsymbols("ub")
    P.set_vel(N, u * N.x + ua * N.y + ub * N.z)
    formed = me.KanesMethod(N, [q], [u], kd_eqs=[q.diff() - u], u_auxiliary=[ua, ub])
    formed.kanes_equations(bodies, [(P, -q * N.x + R * N.y + R * N.z)])
    with pytest.warns(FormulationWarning, match="no reaction outputs") as record:
        System(formed)
    assert [w.filename for w in record] == [__file__]


def test_an_orientation_that_is_a_rotation_only_on_a_constraint_is_formed_by_sympy():
    """A body oriented by a quaternion: its DCM is a rotation only where |q| = 1.

    multibody's path dots vectors in N through the DCMs; SymPy dots within a
    frame. Off |q| = 1 (and so in the derivatives a linearization takes)
    the two differ: such a model is formed by SymPy, with a note, and its
    equations are SymPy's (checked off the unit sphere).
    """
    def body():
        q = me.dynamicsymbols("q0:4")
        u = me.dynamicsymbols("u1:4")
        I1, I2, I3, c = sm.symbols("I1 I2 I3 c")
        N, B = me.ReferenceFrame("N"), me.ReferenceFrame("B")
        B.orient_quaternion(N, q)
        q0, q1, q2, q3 = q
        E = sm.Matrix([[-q1, -q2, -q3], [q0, -q3, q2], [q3, q0, -q1], [-q2, q1, q0]])
        qd = E * sm.Matrix(u) / 2
        B.set_ang_vel(N, u[0] * B.x + u[1] * B.y + u[2] * B.z)
        O = me.Point("O")
        O.set_vel(N, 0)
        rigid = me.RigidBody("b", O, B, sm.Symbol("m"), (me.inertia(B, I1, I2, I3), O))
        kane = me.KanesMethod(N, q, u, kd_eqs=[q[i].diff() - qd[i] for i in range(4)])
        return kane, [rigid], [(B, -c * B.ang_vel_in(N))]

    kane, bodies, loads = body()
    with pytest.warns(FormulationWarning, match="orientation of B in N is a rotation only"):
        unformed = equations_of_motion(kane, bodies, loads)
    kane, bodies, loads = body()
    kane.kanes_equations(bodies, loads)
    formed = equations_of_motion(kane)
    assert not unformed.program
    f_new, f_old = evaluator(unformed), evaluator(formed)
    rng = np.random.default_rng(1)
    for _ in range(3):
        x = np.r_[1.3 * rng.normal(size=4), rng.normal(size=3)]      # |q| != 1
        p = rng.uniform(0.5, 2.0, len(formed.constants))
        np.testing.assert_allclose(np.array(f_new(0.0, x, p, []), dtype=float),
                                   np.array(f_old(0.0, x, p, []), dtype=float), rtol=1e-12)


# -- what SymPy takes, the unformed path takes (issue 17) -------------------------------------

def _whipple_bicycle():
    """SymPy's Whipple bicycle of test_kane3, rebuilt: the wheel frames are not oriented.

    "rotation angle is ignorable coordinate so not oriented": WR and WF have
    angular velocities (relative to the frame and fork) but no orientation,
    and their inertias are written in the frame and fork bases.
    """
    q1, q2, q4, q5 = me.dynamicsymbols("q1 q2 q4 q5")
    u1, u2, u3, u4, u5, u6 = me.dynamicsymbols("u1:7")
    (WFrad, WRrad, htangle, forkoffset, forklength, framelength, forkcg1, forkcg3,
     framecg1, framecg3, Iwr11, Iwr22, Iwf11, Iwf22, Iframe11, Iframe22, Iframe33,
     Iframe31, Ifork11, Ifork22, Ifork33, Ifork31, g, mframe, mfork, mwf, mwr) = sm.symbols(
        "WFrad WRrad htangle forkoffset forklength framelength forkcg1 forkcg3 framecg1 "
        "framecg3 Iwr11 Iwr22 Iwf11 Iwf22 Iframe11 Iframe22 Iframe33 Iframe31 Ifork11 "
        "Ifork22 Ifork33 Ifork31 g mframe mfork mwf mwr")
    N = me.ReferenceFrame("N")
    Y = N.orientnew("Y", "Axis", [q1, N.z])
    R = Y.orientnew("R", "Axis", [q2, Y.x])
    Frame = R.orientnew("Frame", "Axis", [q4 + htangle, R.y])
    WR = me.ReferenceFrame("WR")
    TempFrame = Frame.orientnew("TempFrame", "Axis", [-htangle, Frame.y])
    Fork = Frame.orientnew("Fork", "Axis", [q5, Frame.x])
    TempFork = Fork.orientnew("TempFork", "Axis", [-htangle, Fork.y])
    WF = me.ReferenceFrame("WF")
    WR_cont = me.Point("WR_cont")
    WR_mc = WR_cont.locatenew("WR_mc", WRrad * R.z)
    Steer = WR_mc.locatenew("Steer", framelength * Frame.z)
    Frame_mc = WR_mc.locatenew("Frame_mc", -framecg1 * Frame.x + framecg3 * Frame.z)
    Fork_mc = Steer.locatenew("Fork_mc", -forkcg1 * Fork.x + forkcg3 * Fork.z)
    WF_mc = Steer.locatenew("WF_mc", forklength * Fork.x + forkoffset * Fork.z)
    WF_cont = WF_mc.locatenew("WF_cont", WFrad * (me.dot(Fork.y, Y.z) * Fork.y
                                                  - Y.z).normalize())
    Y.set_ang_vel(N, u1 * Y.z)
    R.set_ang_vel(Y, u2 * R.x)
    WR.set_ang_vel(Frame, u3 * Frame.y)
    Frame.set_ang_vel(R, u4 * Frame.y)
    Fork.set_ang_vel(Frame, u5 * Fork.x)
    WF.set_ang_vel(Fork, u6 * Fork.y)
    WR_cont.set_vel(N, 0)
    WR_mc.v2pt_theory(WR_cont, N, WR)
    Steer.v2pt_theory(WR_mc, N, Frame)
    Frame_mc.v2pt_theory(WR_mc, N, Frame)
    Fork_mc.v2pt_theory(Steer, N, Fork)
    WF_mc.v2pt_theory(Steer, N, Fork)
    WF_cont.v2pt_theory(WF_mc, N, WF)
    bodies = [
        me.RigidBody("BodyFrame", Frame_mc, Frame, mframe, (me.inertia(
            TempFrame, Iframe11, Iframe22, Iframe33, 0, 0, Iframe31), Frame_mc)),
        me.RigidBody("BodyFork", Fork_mc, Fork, mfork, (me.inertia(
            TempFork, Ifork11, Ifork22, Ifork33, 0, 0, Ifork31), Fork_mc)),
        me.RigidBody("BodyWR", WR_mc, WR, mwr, (me.inertia(Frame, Iwr11, Iwr22, Iwr11), WR_mc)),
        me.RigidBody("BodyWF", WF_mc, WF, mwf, (me.inertia(Fork, Iwf11, Iwf22, Iwf11), WF_mc))]
    loads = [(Frame_mc, -mframe * g * Y.z), (Fork_mc, -mfork * g * Y.z),
             (WF_mc, -mwf * g * Y.z), (WR_mc, -mwr * g * Y.z)]
    kane = me.KanesMethod(
        N, q_ind=[q1, q2, q5], q_dependent=[q4],
        configuration_constraints=[WF_cont.pos_from(WR_cont) & Y.z],
        u_ind=[u2, u3, u5], u_dependent=[u1, u4, u6],
        velocity_constraints=[WF_cont.vel(N) & Y.x, WF_cont.vel(N) & Y.y,
                              WF_cont.vel(N) & Y.z],
        kd_eqs=[q1.diff() - u1, q2.diff() - u2, q4.diff() - u4, q5.diff() - u5],
        constraint_solver="CRAMER")
    return kane, bodies, loads


def test_sympys_whipple_bicycle_with_unoriented_wheels_is_formed_by_multibody():
    """Kane's method needs the wheels' angular velocities and inertias, not their orientation.

    Refused before ("frame WR is not oriented"); now formed natively, with no
    note, and equal to SymPy's kanes_equations() at random states.
    """
    kane, bodies, loads = _whipple_bicycle()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        new = System(kane, bodies=bodies, loads=loads).equations
    kane, bodies, loads = _whipple_bicycle()
    kane.kanes_equations(bodies, loads)
    assert_same_equations(new, equations_of_motion(kane), samples=3)


def _flywheel():
    """A wheel described wholly in its own frame W, which is not oriented at all."""
    q, u, T = me.dynamicsymbols("q u T")
    I, J, c, m = sm.symbols("I J c m")
    N, W = me.ReferenceFrame("N"), me.ReferenceFrame("W")
    W.set_ang_vel(N, u * W.z)
    O = me.Point("O")
    O.set_vel(N, 0)
    wheel = me.RigidBody("wheel", O, W, m, (me.inertia(W, I, I, J), O))
    kane = me.KanesMethod(N, [q], [u], kd_eqs=[q.diff() - u])
    return kane, [wheel], [(W, (T - c * u) * W.z)], (u, T, J, c)


def test_a_body_in_an_unoriented_frame_only_sympy_can_dot_in_is_formed_by_sympy():
    """multibody's path needs W's orientation (to take W.z to N); SymPy dots within W."""
    kane, bodies, loads, (u, T, J, c) = _flywheel()
    with pytest.warns(FormulationWarning, match="frame W is not oriented"):
        eom = System(kane, bodies=bodies, loads=loads).equations
    assert eom.mass_matrix == sm.Matrix([[J]])
    assert sm.simplify(eom.forcing[0] - (T - c * u)) == 0
    assert kane.mass_matrix == sm.Matrix([[J]])        # formed in place, as SymPy does


def test_an_unoriented_frame_sympy_cannot_use_either_is_refused_and_left_unformed():
    N, A, O, P, m, kane = _pendulum()
    loose = me.ReferenceFrame("Loose")
    loose.set_ang_vel(N, 0)
    with pytest.raises(ModelError, match="cannot form it either"):
        System(kane, bodies=[me.Particle("bob", P, m)], loads=[(P, m * loose.x)])
    # the half-formed KanesMethod was reset: corrected, it forms
    System(kane, bodies=[me.Particle("bob", P, m)], loads=[(P, -m * N.y)])


def _lagrange_cart_pendulum():
    """SymPy's test_system_class cart pendulum for Lagrange's method: speeds are q'."""
    g, l, mc, mp, k = sm.symbols("g l mc mp k")
    F, qp, qc = me.dynamicsymbols("F qp qc")
    rail = me.RigidBody("rail")
    cart = me.RigidBody("cart", mass=mc)
    bob = me.Particle("bob", mass=mp)
    bob_frame = me.ReferenceFrame("bob_frame")
    system = me.System.from_newtonian(rail)
    slider = me.PrismaticJoint("slider", rail, cart, qc, qc.diff(), joint_axis=rail.x)
    pin = me.PinJoint("pin", cart, bob, qp, qp.diff(), joint_axis=cart.z,
                      child_interframe=bob_frame, child_point=l * bob_frame.y)
    system.add_joints(slider, pin)
    for body in system.bodies:
        body.potential_energy = body.mass * g * body.masscenter.pos_from(
            system.fixed_point).dot(system.y)
    system.add_loads((cart.masscenter, F * rail.x))
    system.add_actuators(me.TorqueActuator(k * qp, cart.z, bob_frame, cart))
    return system


def test_a_lagrange_style_sympy_system_unformed_is_formed_by_lagranges_method():
    """No kinematic equations (speeds are q'): refused before, now SymPy's LagrangesMethod."""
    with pytest.warns(FormulationWarning, match=r"form_eoms\(LagrangesMethod\)"):
        sys = System(_lagrange_cart_pendulum())
    new = sys.equations
    old = _lagrange_cart_pendulum()
    old.form_eoms(me.LagrangesMethod)
    old = equations_of_motion(old)
    assert new.states == old.states and new.specifieds == old.specifieds
    f_new, f_old = evaluator(new), evaluator(old)
    rng = np.random.default_rng(2)
    for _ in range(3):
        x = rng.uniform(-1, 1, 4)
        p = rng.uniform(0.5, 2.0, len(new.constants))
        r = rng.normal(size=1)
        np.testing.assert_allclose(np.array(f_new(0.0, x, p, r), dtype=float),
                                   np.array(f_old(0.0, x, p, r), dtype=float), rtol=1e-13)
    # gravity came from the bodies' potential energies (Kane's method ignores them)
    sys.constants = {**dict.fromkeys(sys.constants_symbols, 1.0), "k": 0.0}
    sys.specifieds = {"F": 0.0}
    assert abs(sys.rhs(np.array([0.0, 0.5, 0.0, 0.0]))[3]) > 0.1


def test_a_sympy_system_with_speeds_and_no_kinematic_equations_says_what_to_add():
    q, u = me.dynamicsymbols("q u")
    m = sm.symbols("m")
    system = me.System()
    bob = me.Particle("bob", mass=m)
    system.add_bodies(bob)
    bob.masscenter.set_pos(system.fixed_point, q * system.x)
    bob.masscenter.set_vel(system.frame, u * system.x)
    system.add_coordinates(q)
    system.add_speeds(u)
    with pytest.raises(ModelError, match=r"add_kdes.*form_eoms\(LagrangesMethod\)"):
        System(system)


# -- the numbers downstream ---------------------------------------------------------------

def test_c_and_numpy_engines_and_jacobian_match_the_classic_path():
    n = 2
    formed = System(derive_n_link(n, joint_torques=True, formed=True).kane)
    new = System(derive_n_link(n, joint_torques=True).system)
    eq_new, eq_old = new.equations, formed.equations
    rng = np.random.default_rng(3)
    c_new, c_old, np_new = CEngine(eq_new, {}), CEngine(eq_old, {}), NumpyEngine(eq_new, {})
    for _ in range(3):
        x = rng.uniform(-1, 1, len(eq_new.states))
        p = rng.uniform(0.5, 2, len(eq_new.constants))
        r = rng.normal(size=len(eq_new.specifieds))
        want = c_old.rhs(0.3, x, p, r)
        np.testing.assert_allclose(c_new.rhs(0.3, x, p, r), want, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(np_new.rhs(0.3, x, p, r), want, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(c_new.jacobian(0.3, x, p, r), c_old.jacobian(0.3, x, p, r),
                                   rtol=1e-9, atol=1e-10)


def test_big_programs_are_split_into_parallel_parts(monkeypatch, tmp_path):
    from multibody.codegen import c_engine
    from multibody.codegen import compile as compile_module

    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(c_engine, "LOCALS_LIMIT", 10)
    monkeypatch.setattr(compile_module, "STATEMENTS_PER_PART", 40)
    monkeypatch.setattr(compile_module, "O1_FROM", 50)
    monkeypatch.setattr(c_engine, "_generator_digest", lambda: "split for the test")
    from multibody.codegen import program_c

    monkeypatch.setattr(program_c, "LOCALS_LIMIT", 10)
    monkeypatch.setattr(program_c, "CHUNK", 25)
    sys = n_link_pendulum_on_cart(3, joint_torques=True)
    engine = CEngine(sys.equations, {})
    folder = engine.library_path.parent
    assert len(list(folder.glob("model_part*.c"))) >= 2
    rng = np.random.default_rng(5)
    numpy = NumpyEngine(sys.equations, {})
    for _ in range(3):
        x = rng.uniform(-1, 1, len(sys.states))
        p = rng.uniform(0.5, 2, len(sys.constants_symbols))
        r = rng.normal(size=len(sys.specifieds_symbols))
        np.testing.assert_allclose(engine.rhs(0.0, x, p, r), numpy.rhs(0.0, x, p, r),
                                   rtol=1e-10, atol=1e-12)


def test_trajectory_matches_the_classic_path():
    formed = n_link_pendulum_on_cart(2)
    formed_classic = System(derive_n_link(2, formed=True).kane, constants=formed.constants,
                            specifieds=formed.specifieds,
                            initial_conditions=formed.initial_conditions, times=formed.times)
    np.testing.assert_allclose(formed.integrate(), formed_classic.integrate(), atol=1e-7)


def test_small_models_are_silent(capfd, monkeypatch):
    monkeypatch.delenv("MULTIBODY_PROGRESS", raising=False)
    n_link_pendulum_on_cart(2).rhs(np.zeros(6))
    assert capfd.readouterr().err == ""


def test_progress_is_shown_when_asked(capfd, monkeypatch):
    monkeypatch.setenv("MULTIBODY_PROGRESS", "1")
    n_link_pendulum_on_cart(2)
    assert "multibody: forming" in capfd.readouterr().err


# -- bad input: named, before any code --------------------------------------------------------

def _pendulum():
    q, u = me.dynamicsymbols("q u")
    m, l = sm.symbols("m l")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (q, N.z))
    A.set_ang_vel(N, u * N.z)
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", -l * A.y)
    P.v2pt_theory(O, N, A)
    kane = me.KanesMethod(N, [q], [u], kd_eqs=[q.diff() - u])
    return N, A, O, P, m, kane


def test_a_body_without_velocity_is_named():
    N, A, O, P, m, kane = _pendulum()
    lost = me.Point("Lost")
    with pytest.raises(ModelError, match="body ghost: its mass centre Lost has no velocity"):
        System(kane, bodies=[me.Particle("bob", P, m), me.Particle("ghost", lost, m)])


def test_a_load_on_a_point_without_velocity_is_named():
    N, A, O, P, m, kane = _pendulum()
    lost = me.Point("Nowhere")
    with pytest.raises(ModelError, match=r"load 1 \(force on the point Nowhere\).*no velocity"):
        System(kane, bodies=[me.Particle("bob", P, m)],
               loads=[(P, -m * N.y), (lost, m * N.x)])


def test_a_frame_not_oriented_is_named():
    N, A, O, P, m, kane = _pendulum()
    loose = me.ReferenceFrame("Loose")
    loose.set_ang_vel(N, 0)
    with pytest.raises(ModelError, match="frame Loose is not oriented"):
        System(kane, bodies=[me.Particle("bob", P, m)], loads=[(P, m * loose.x)])


def test_a_kanes_method_without_kinematic_equations():
    N, A, O, P, m, _ = _pendulum()
    q, u = me.dynamicsymbols("q u")
    with pytest.raises(ModelError, match="without kd_eqs"):
        System(me.KanesMethod(N, [q], [u]), bodies=[me.Particle("bob", P, m)])


def test_bodies_for_a_formed_model_are_refused(seed_model):
    with pytest.raises(ValueError, match="not formed yet"):
        System(seed_model.kane, bodies=seed_model.bodies)


def test_a_load_that_is_not_a_pair():
    N, A, O, P, m, kane = _pendulum()
    with pytest.raises(ModelError, match="load 0"):
        System(kane, bodies=[me.Particle("bob", P, m)], loads=[P])
