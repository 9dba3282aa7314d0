"""Linearization against sympy's own symbolic linearizer and closed forms.

sympy's ``KanesMethod.linearize`` / ``Linearizer`` (Peterson, Gede & Hubbard
2015) is the truth for small models, including constrained ones; closed
forms (the non-minimal pendulum of sympy's tests, the rolling disc's critical
spin rate, a double integrator's LQR gain) for the rest.
"""

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System
from multibody.errors import (
    ConstraintError,
    ConvergenceError,
    InputError,
    MissingConstantError,
    UnknownSymbolError,
)
from multibody.models import mass_spring_damper, multidof_holonomic

t = me.dynamicsymbols._t


def sympy_linearization(kane, constants, point, udot):
    """``A, B`` from sympy's symbolic linearizer with every value numeric."""
    q, u = list(kane.q), list(kane.u)
    op = dict(point)
    op.update({ui.diff(t): value for ui, value in zip(u, udot)})
    qdot = kane.kindiffdict()
    op.update({qi.diff(t): float(sm.sympify(qdot[qi.diff(t)]).subs(constants).subs(point))
               for qi in q})
    A, B, _ = kane.linearize(op_point=[op, constants], A_and_B=True, linear_solver="CRAMER")
    return np.array(A.evalf(), dtype=float), np.array(B.evalf(), dtype=float)


SEED_POINT = {"q1": 0.3, "q2": 0.5, "q3": -0.2, "u1": 0.4, "u2": -0.7, "u3": 1.1,
              "F": 2.0, "T": -1.5}


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_seed_matches_sympy_away_from_equilibrium(seed_model, backend):
    """Not an equilibrium: the dM/dx x' term matters (A = M^-1 dF/dx would be wrong)."""
    sys = multidof_holonomic(seed_model)
    sys.backend = backend
    lin = sys.linearize(SEED_POINT)
    m = seed_model
    point = {s: SEED_POINT[str(s)[:-3]] for s in (*m.q, *m.u)}
    point.update({m.F: 2.0, m.T: -1.5})
    x = np.array([point[s] for s in sys.states])
    xdot = lin.xdot
    assert np.abs(xdot).max() > 1  # far from an equilibrium
    A, B = sympy_linearization(m.kane, dict(sys.constants), point, xdot[3:])
    np.testing.assert_allclose(lin.A, A, rtol=0, atol=1e-9 * np.abs(A).max())
    np.testing.assert_allclose(lin.B, B, rtol=0, atol=1e-9 * np.abs(B).max())
    assert lin.states == tuple(sys.states) and lin.inputs == (m.F, m.T)
    # xdot is the right-hand side there, with those inputs
    sys.specifieds = {m.F: 2.0, m.T: -1.5}
    np.testing.assert_allclose(xdot, sys.rhs(x), rtol=1e-13, atol=1e-13)


def test_seed_operating_point_defaults_to_initial_conditions_and_specifieds(seed_model):
    sys = multidof_holonomic(seed_model)      # q1 = 1, at rest; F = 0, T = 10 at t = 0
    lin = sys.linearize()
    assert lin.operating_point[seed_model.q[0]] == 1.0
    assert lin.operating_point[seed_model.T] == pytest.approx(10.0)
    assert lin.operating_point[seed_model.F] == pytest.approx(0.0, abs=1e-12)


def non_minimal_pendulum(method="kane"):
    """sympy's test_linearize: a pendulum in x, y with |P| = L; A = [[0, 1], [-g/L, 0]]."""
    q1, q2 = me.dynamicsymbols("q1:3")
    u1, u2 = me.dynamicsymbols("u1:3")
    L, m, g = sm.symbols("L m g")
    N = me.ReferenceFrame("N")
    pN = me.Point("N*")
    pN.set_vel(N, 0)
    theta1 = sm.atan(q2 / q1)
    A = N.orientnew("A", "axis", [theta1, N.z])
    P = pN.locatenew("P1", q1 * N.x + q2 * N.y)
    pP = me.Particle("pP", P, m)
    if method == "kane":
        P.set_vel(N, P.pos_from(pN).dt(N).subs({q1.diff(t): u1, q2.diff(t): u2}))
        kane = me.KanesMethod(N, q_ind=[q2], u_ind=[u2], q_dependent=[q1], u_dependent=[u1],
                              configuration_constraints=[P.pos_from(pN).magnitude() - L],
                              velocity_constraints=[P.vel(N).dot(A.x)],
                              kd_eqs=[q1.diff(t) - u1, q2.diff(t) - u2])
        kane.kanes_equations([pP], [(P, m * g * N.x)])
        return kane, (q1, q2, u1, u2), (L, m, g)
    P.set_vel(N, P.pos_from(pN).dt(N))
    pP.potential_energy = -m * g * q1
    lagrange = me.LagrangesMethod(me.Lagrangian(N, pP), [q1, q2],
                                  hol_coneqs=[q1 ** 2 + q2 ** 2 - L ** 2])
    lagrange.form_lagranges_equations()
    return lagrange, (q1, q2), (L, m, g)


def test_constrained_kane_pendulum_matches_closed_form_and_sympy():
    kane, (q1, q2, u1, u2), (L, m, g) = non_minimal_pendulum("kane")
    sys = System(kane, constants={L: 2.0, m: 1.0, g: 9.8})
    lin = sys.linearize({q2: 0.0, u2: 0.0, q1: 2.0})
    assert lin.states == (q2, u2)
    np.testing.assert_allclose(lin.A, [[0.0, 1.0], [-9.8 / 2.0, 0.0]], atol=1e-13)
    assert lin.B.shape == (2, 0)
    # states not in the operating point come from the initial conditions, where a
    # dependent one is checked against the constraints
    sys.initial_conditions = {q1: 2.0}
    assert sys.linearize({q2: 0.0, u2: 0.0}).operating_point[q1] == 2.0
    sys.initial_conditions = {q1: 1.9}
    with pytest.raises(ConstraintError, match=r"residual is -0.1 .* involves q1"):
        sys.linearize({q2: 0.0, u2: 0.0})
    # ... a guess for consistent_initial_conditions is solved from
    state = sys.consistent_initial_conditions(guess={q1: 1.9})
    assert state[q1] == pytest.approx(2.0, abs=1e-14) and state[u1] == 0.0
    # away from the bottom, against sympy's Linearizer (its C_0, C_1, C_2 projections)
    point = {q1: 2.0 * np.cos(0.4), q2: 2.0 * np.sin(0.4), u2: 0.3}
    lin = sys.linearize(point)
    full = lin.operating_point
    constants = {L: 2.0, m: 1.0, g: 9.8}
    x = np.array([full[s] for s in sys.states])
    sys_udot = sys.rhs(x)[2:]
    A, B = sympy_linearization(kane, constants, {s: full[s] for s in sys.states}, sys_udot)
    np.testing.assert_allclose(lin.A, A, rtol=1e-10, atol=1e-12)


def test_constrained_lagrange_pendulum_chooses_the_dependent_coordinate():
    lagrange, (q1, q2), (L, m, g) = non_minimal_pendulum("lagrange")
    sys = System(lagrange, constants={L: 2.0, m: 1.0, g: 9.8})
    lin = sys.linearize({q1: 2.0, q2: 0.0})
    # at (L, 0) only q1 can be solved from the constraint: the model is in q2, q2'
    assert lin.states == (q2, q2.diff(t))
    np.testing.assert_allclose(lin.A, [[0.0, 1.0], [-9.8 / 2.0, 0.0]], atol=1e-12)


def rolling_disc():
    """A uniform disc rolling without slip (as sympy's test_linearize_rolling_disc_kane).

    Coordinates yaw, lean, spin and the centre's x, y, z (z down, dependent:
    the disc touches the ground); speeds the angular velocity in the lean
    frame (independent) and the centre's velocity in the disc frame
    (dependent: the contact point does not slip).
    """
    q1, q2, q3, q4, q5, q6 = q = me.dynamicsymbols("q1:7")
    u1, u2, u3, u4, u5, u6 = u = me.dynamicsymbols("u1:7")
    m, r, g = sm.symbols("m r g")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    A = N.orientnew("A", "Axis", (q1, N.z))
    B = A.orientnew("B", "Axis", (q2, A.x))
    C = B.orientnew("C", "Axis", (q3, B.y))
    center = O.locatenew("CO", q4 * N.x + q5 * N.y + q6 * N.z)
    w_qd = C.ang_vel_in(N)
    v_qd = center.pos_from(O).dt(N)
    C.set_ang_vel(N, u1 * B.x + u2 * B.y + u3 * B.z)
    center.set_vel(N, u4 * C.x + u5 * C.y + u6 * C.z)
    contact = center.locatenew("P", r * B.z)
    contact.v2pt_theory(center, N, C)
    configuration = [q6 - center.pos_from(contact).dot(N.z)]
    velocity = [contact.vel(N).dot(e) for e in C]
    kd = ([(w_qd - C.ang_vel_in(N)).dot(e) for e in B]
          + [(v_qd - center.vel(N)).dot(e) for e in N])
    inertia = me.inertia(C, m * r ** 2 / 4, m * r ** 2 / 2, m * r ** 2 / 4)
    disc = me.RigidBody("disc", center, C, m, (inertia, center))
    kane = me.KanesMethod(N, [q1, q2, q3, q4, q5], [u1, u2, u3], kd_eqs=kd,
                          q_dependent=[q6], configuration_constraints=configuration,
                          u_dependent=[u4, u5, u6], velocity_constraints=velocity)
    kane.kanes_equations([disc], [(center, m * g * A.z)])
    return kane, q, u, (m, r, g)


def test_rolling_disc_steady_motion_matches_the_closed_form():
    """Upright rolling at spin rate w: lean eigenvalues +-sqrt((4 g/r - 12 w^2)/5).

    A steady motion, not an equilibrium (the disc rolls on). The closed form
    is that of sympy's test_linearize_rolling_disc_kane: all eigenvalues
    vanish at the critical spin rate sqrt(g / (3 r)).
    """
    kane, q, u, (m, r, g) = rolling_disc()
    sys = System(kane, constants={m: 1.0, r: 0.5, g: 9.81})
    critical = np.sqrt(9.81 / (3 * 0.5))
    for spin in (0.0, 2.0, critical, 6.0):
        lin = sys.linearize({"q2": 0.0, "u1": 0.0, "u2": spin, "u3": 0.0, "q6": -0.5})
        assert [str(s) for s in lin.states] == ["q1(t)", "q2(t)", "q3(t)", "q4(t)", "q5(t)",
                                                "u1(t)", "u2(t)", "u3(t)"]
        lean = np.sqrt(complex((4 * 9.81 / 0.5 - 12 * spin ** 2) / 5))
        values = lin.eigenvalues()
        order = np.argsort(-np.abs(values))
        # the repeated zeros (ignorable coordinates) are defective: good to ~sqrt(eps)
        # only, ~eps^(1/3) at the critical rate where the lean pair joins them
        np.testing.assert_allclose(values[order[2:]], 0.0, atol=1e-4 if spin == critical
                                   else 1e-7)
        if spin != critical:
            np.testing.assert_allclose(np.sort_complex(values[order[:2]]),
                                       np.sort_complex([lean, -lean]), rtol=1e-11)
        assert np.abs(lin.xdot[[1, 5, 6, 7]]).max() < 1e-12     # steady: lean, rates
        np.testing.assert_allclose(np.hypot(lin.xdot[3], lin.xdot[4]), 0.5 * spin,
                                   rtol=1e-12)                    # it rolls at r w
    # the dependent centre height was given consistently; a wrong one is refused
    with pytest.raises(ConstraintError, match="configuration constraint 0"):
        sys.linearize({"q2": 0.0, "u2": 1.0, "q6": -0.4})


def test_four_bar_matches_sympy(four_bar_model):
    from multibody.models import four_bar

    m = four_bar_model
    sys = four_bar(m, q1=0.8, u1=0.5)
    lin = sys.linearize()
    full = lin.operating_point
    x = np.array([full[s] for s in sys.states])
    udot = sys.rhs(x)[3:]
    A, B = sympy_linearization(m.kane, dict(sys.constants), {s: full[s] for s in sys.states},
                               udot)
    assert lin.states == (m.q[0], m.u[0])
    np.testing.assert_allclose(lin.A, A, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(lin.B, B, rtol=1e-10, atol=1e-10)


def test_linear_model_tools_against_closed_forms():
    lin = mass_spring_damper(m=2.0, c=0.8, k=8.0).linearize({"x": 0.0, "v": 0.0})
    wn = 2.0                                    # sqrt(k/m)
    zeta = 0.8 / (2 * 2.0 * wn)
    modes = lin.modes()
    np.testing.assert_allclose(modes["natural_frequency_hz"], wn / (2 * np.pi))
    np.testing.assert_allclose(modes["frequency_hz"], wn * np.sqrt(1 - zeta ** 2) / (2 * np.pi))
    np.testing.assert_allclose(modes["damping_ratio"], zeta)
    assert list(modes.columns[-2:]) == ["x", "v"]
    # mode shape: v = lambda x for each eigenvector
    for _, row in modes.iterrows():
        assert row["v"] == pytest.approx(row["eigenvalue"] * row["x"])
    ss = lin.to_statespace()
    np.testing.assert_array_equal(ss.A, lin.A)
    # double integrator: K = [1, sqrt(2)] for Q = diag(1, 0), R = 1
    free = mass_spring_damper(c=0.0, k=0.0).linearize()
    np.testing.assert_allclose(free.lqr([1.0, 0.0], [1.0]), [[1.0, np.sqrt(2)]], rtol=1e-12)


def test_lqr_stabilizes_the_seed(seed_model):
    sys = multidof_holonomic(seed_model)
    sys.specifieds = {seed_model.F: 0.0, seed_model.T: 0.0}
    lin = sys.linearize({"q1": 0.0})
    K = lin.lqr(np.eye(6), np.eye(2))
    assert K.shape == (2, 6)
    closed = np.linalg.eigvals(lin.A - lin.B @ K)
    assert np.all(closed.real < 0)
    with pytest.raises(InputError, match="R must be positive definite"):
        lin.lqr(np.eye(6), np.zeros((2, 2)))
    with pytest.raises(InputError, match=r"Q must have shape \(6, 6\)"):
        lin.lqr(np.eye(5), np.eye(2))


def test_to_control_statespace_with_labels():
    control = pytest.importorskip("control")
    ss = mass_spring_damper().linearize().to_statespace("control")
    assert isinstance(ss, control.StateSpace)
    assert ss.state_labels == ["x", "v"] and ss.input_labels == ["F"]


def spherical_pendulum():
    theta, phi = me.dynamicsymbols("theta phi")
    m, l, g = sm.symbols("m l g")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Body", (phi, theta, 0), "ZYX")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", -l * A.z)
    P.set_vel(N, P.pos_from(O).dt(N))
    bob = me.Particle("bob", P, m)
    bob.potential_energy = m * g * P.pos_from(O).dot(N.z)
    lagrange = me.LagrangesMethod(me.Lagrangian(N, bob), [theta, phi])
    lagrange.form_lagranges_equations()
    return System(lagrange, constants={m: 1.0, l: 1.0, g: 9.81}), theta, phi


def test_bad_operating_points_are_named():
    sys = mass_spring_damper()
    with pytest.raises(UnknownSymbolError, match="'y'"):
        sys.linearize({"y": 1.0})
    with pytest.raises(InputError, match=r"operating_point\[x\] is nan: not finite"):
        sys.linearize({"x": np.nan})
    with pytest.raises(InputError, match="not a number"):
        sys.linearize({"x": "one"})
    del sys.constants["k"]
    with pytest.raises(MissingConstantError, match="k"):
        sys.linearize()
    # The mass matrix of a spherical pendulum (theta, phi) is singular hanging straight down.
    pendulum, theta, phi = spherical_pendulum()
    assert pendulum.linearize({theta: 0.3}).A.shape == (4, 4)
    with pytest.raises(InputError, match="mass matrix is singular at the operating point"):
        pendulum.linearize({theta: 0.0})


def test_given_dependent_states_violating_constraints(four_bar_model):
    from multibody.models import four_bar

    sys = four_bar(four_bar_model)
    with pytest.raises(ConstraintError, match=r"configuration constraint [01] .* residual is"):
        sys.linearize({"q2": 0.2})
    sys.initial_conditions = {"q1": 1.0}
    with pytest.raises(ConstraintError, match="singular"):
        sys.linearize()                           # from q2 = q3 = 0 Newton cannot start
    sys.initial_conditions = {"q1": 1.0, "q2": 4.0, "q3": 1.0}
    with pytest.raises(ConstraintError):
        sys.linearize()
    del sys.initial_conditions["q2"]
    sys.initial_conditions["q3"] = 1.5
    assert sys.consistent_initial_conditions(guess={"q2": 0.5, "q3": 1.5})


def test_equilibria():
    # A mass on a spring pushed by F: x = F / k.
    sys = mass_spring_damper(k=4.0)
    assert sys.equilibrium(fixed={"F": 2.0}) == {sys.states[0]: 0.5, sys.states[1]: 0.0}
    # No spring, a force: no equilibrium, a clear error with the residual.
    sys = mass_spring_damper(k=0.0)
    with pytest.raises(ConvergenceError, match=r"v' = 2") as error:
        sys.equilibrium(fixed={"F": 2.0})
    assert error.value.residual[0] == pytest.approx(2.0)
    with pytest.raises(UnknownSymbolError):
        sys.equilibrium(guess={"z": 0.0})


def test_a_point_that_does_not_stay_is_no_equilibrium(seed_model):
    """u' = 0 for an instant is not enough: the answer must stay put, or move steadily."""
    from multibody.models import n_link_pendulum_on_cart

    seed = multidof_holonomic(seed_model)
    seed.specifieds = {"F": 0.0, "T": 0.0}
    # the block sliding at 1 m/s under the pendulum: the pendulum swings (q2' = -0.75)
    with pytest.raises(ConvergenceError, match=r"vanish only for an instant.*q2' = -0.75"):
        seed.equilibrium(fixed={"u1": 1.0})
    cart = n_link_pendulum_on_cart(1)
    cart.specifieds = {"F": 0.0}
    with pytest.raises(ConvergenceError, match="no steady motion"):
        cart.equilibrium(fixed={"u1": 1.0})           # the pendulum whirling: not steady
    moving = cart.equilibrium(fixed={"u0": 1.0})      # the cart rolling: steady
    assert moving[cart.states[2]] == 1.0 and moving[cart.states[1]] == pytest.approx(0.0)
    # kinematics u = q' + q: with u = 0 the coordinate still moves (q = 0.7 e^-t)
    q, u = me.dynamicsymbols("q u")
    N = me.ReferenceFrame("N")
    P = me.Point("O").locatenew("P", q * N.x)
    P.set_vel(N, (u - q) * N.x)
    kane = me.KanesMethod(N, [q], [u], kd_eqs=[q.diff() + q - u])
    kane.kanes_equations([me.Particle("p", P, 1)], [(P, -(u - q) * N.x)])
    sys = System(kane, initial_conditions={q: 0.7}, times=[0.0, 1.0])
    with pytest.raises(ConvergenceError, match=r"coordinates still move \(q' = -0.7\)"):
        sys.equilibrium()


def test_an_equilibrium_under_feedback_holds_with_the_feedback():
    """F = 2 - k_p x (an expression or a function of the state): k x = 2 - k_p x.

    The inputs are evaluated at each iterate, not once at the starting point
    (x = 1 there, where F = -2 would give x = -0.5).
    """
    sys = mass_spring_damper(k=4.0)
    x = sys.states[0]
    sys.initial_conditions = {x: 1.0}
    for law in (2.0 - 4.0 * x, lambda state, t: 2.0 - 4.0 * state[0]):
        sys.specifieds["F"] = law
        state = sys.equilibrium()
        assert state[x] == pytest.approx(2.0 / (4.0 + 4.0), abs=1e-10)
        assert sys.rhs(np.array([state[x], 0.0]))[1] == pytest.approx(0.0, abs=1e-10)
    # a fixed input is held: the feedback does not count then
    assert sys.equilibrium(fixed={"F": 2.0})[x] == pytest.approx(0.5, abs=1e-12)
    # linearize is open loop: A has the spring alone, B the input
    lin = sys.linearize()
    assert lin.A[1, 0] == pytest.approx(-4.0) and lin.B[1, 0] == pytest.approx(1.0)


def test_seed_equilibrium_is_one(seed_model):
    """The derivatives vanish there (checked with rhs, not the solver), and k q1 = F."""
    sys = multidof_holonomic(seed_model)
    m = seed_model
    sys.specifieds = {m.F: 3.0, m.T: 2.0}
    state = sys.equilibrium(guess={"q2": 0.1, "q3": -0.1})
    x = np.array([state[s] for s in sys.states])
    assert np.abs(sys.rhs(x)).max() < 1e-9
    assert state[m.q[0]] == pytest.approx(3.0 / 60.0, abs=1e-12)
    # q1 fixed elsewhere: then the block's force balance cannot hold
    with pytest.raises(ConvergenceError):
        sys.equilibrium(fixed={"q1": 1.0})


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_a_model_multibody_formed_linearizes_like_sympy(backend):
    """Equations multibody forms itself (a program of assignments) linearize too.

    Truth: sympy's linearizer on the same two-link pendulum on a cart, formed
    by kanes_equations(); away from equilibrium, so every term of A counts.
    """
    from multibody.models import n_link_pendulum_on_cart
    from multibody.models.n_link_pendulum_on_cart import derive

    sys = n_link_pendulum_on_cart(2)
    assert sys.equations.program           # formed by multibody, not by SymPy
    sys.backend = backend
    values = dict(zip(sys.states, (0.2, 0.4, -0.3, 0.5, -1.0, 0.8)))
    lin = sys.linearize({**values, sys.specifieds_symbols[0]: 1.5})
    kane = derive(2, formed=True).kane
    point = {s: values[s] for s in (*kane.q, *kane.u)}
    point[sys.specifieds_symbols[0]] = 1.5
    assert list(sys.states) == [*kane.q, *kane.u]
    A, B = sympy_linearization(kane, dict(sys.constants), point, lin.xdot[3:])
    np.testing.assert_allclose(lin.A, A, rtol=0, atol=1e-10 * np.abs(A).max())
    np.testing.assert_allclose(lin.B, B, rtol=0, atol=1e-10 * np.abs(B).max())
    # and the upright equilibrium is found from near it
    state = sys.equilibrium(guess=dict(zip(sys.states[:3], (0.0, 0.05, -0.05))),
                            fixed={"F": 0.0})
    assert [state[s] for s in sys.states] == pytest.approx([0.0] * 6, abs=1e-10)


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_a_constrained_model_multibody_formed_linearizes_like_the_closed_form(backend,
                                                                              rod_pendulum):
    """A bob on a rod (x independent, y dependent), passed unformed.

    Its mass matrix (with the constraint rows) is not symmetric, unlike the
    unconstrained models'. Truth: the closed form
    x'' = -g (x/l) c - (x/l) x'^2 / (l c^2), c = sqrt(1 - x^2/l^2),
    differentiated by SymPy.
    """
    sys, (x, y, ux, uy) = rod_pendulum(backend=backend)
    assert sys.equations.program            # formed by multibody
    g, l = (next(c for c in sys.constants_symbols if c.name == name) for name in "gl")
    X, V = sm.symbols("X V")
    c = sm.sqrt(1 - X ** 2 / l ** 2)
    closed = (-g * (X / l) * c - (X / l) * V ** 2 / (l * c ** 2)).subs(sys.constants)
    for theta, omega in [(0.5, 0.0), (0.5, 0.3), (0.0, 0.3)]:
        point = {x: 2.0 * np.sin(theta), y: -2.0 * np.cos(theta),
                 ux: 2.0 * omega * np.cos(theta), uy: 2.0 * omega * np.sin(theta)}
        lin = sys.linearize(point)
        assert lin.states == (x, ux)
        at = {X: point[x], V: point[ux]}
        row = [float(closed.diff(X).subs(at)), float(closed.diff(V).subs(at))]
        np.testing.assert_allclose(lin.A, [[0.0, 1.0], row], rtol=1e-10, atol=1e-12)
