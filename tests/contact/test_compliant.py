"""Compliant contact (multibody.contact.compliant) against closed forms and hand-written loads.

Resting penetration (m g / k)^(1/n), Coulomb's stopping distance and time,
Newton's elastic collision of two spheres, the energy the damping and
friction take, continuity at first touch, contacts with a moving body's
plane against the same loads written by hand, and the errors of bad input.
"""

import pickle
import warnings

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me
from scipy.integrate import simpson

from multibody import System
from multibody.contact import Contact, generalized_forces, with_contacts
from multibody.errors import InputError, ModelError
from multibody.formulation import equations_of_motion
from multibody.integrators.notices import StiffnessWarning
from multibody.models.resting_ball import resting_ball, resting_penetration
from multibody.models.sliding_block import (
    coulomb_distance,
    regularized_distance,
    sliding_block,
)


def _ball(lagrange=False, unformed=False):
    """A point mass in the plane (x, y) under gravity, above the floor y = 0."""
    x, y = me.dynamicsymbols("x y")
    m, g = sm.symbols("m g")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", x * N.x + y * N.y)
    ball = me.Particle("ball", P, m)
    gravity = [(P, -m * g * N.y)]
    if lagrange:
        P.set_vel(N, x.diff() * N.x + y.diff() * N.y)
        ball.potential_energy = m * g * y
        method = me.LagrangesMethod(me.Lagrangian(N, ball), [x, y], frame=N)
        method.form_lagranges_equations()
        speeds = [x.diff(), y.diff()]
        return method, dict(x=x, y=y, vx=speeds[0], vy=speeds[1], m=m, g=g, N=N, O=O, P=P)
    vx, vy = me.dynamicsymbols("vx vy")
    P.set_vel(N, vx * N.x + vy * N.y)
    kane = me.KanesMethod(N, [x, y], [vx, vy], kd_eqs=[x.diff() - vx, y.diff() - vy])
    names = dict(x=x, y=y, vx=vx, vy=vy, m=m, g=g, N=N, O=O, P=P)
    if unformed:
        return (kane, [ball], gravity), names
    kane.kanes_equations([ball], gravity)
    return kane, names


# -- closed forms ---------------------------------------------------------------------------

@pytest.mark.parametrize("exponent", [1, 1.5])
def test_a_ball_rests_at_the_penetration_where_the_floor_carries_its_weight(exponent):
    sys = resting_ball(exponent=exponent, c=2e5 if exponent == 1.5 else 2e6)
    sys.integrate()
    delta = sys.results["floor_penetration"]
    assert delta[-1] == pytest.approx(resting_penetration(0.1, 9.81, 1e5, exponent), rel=1e-6)
    assert sys.results["floor_normal_force"][-1] == pytest.approx(0.1 * 9.81, rel=1e-6)
    # The ball fell from 0.1 m: it did touch down and come back up on the way.
    assert delta[0] == pytest.approx(-0.1) and delta.max() > 2 * delta[-1]


@pytest.mark.parametrize(("formulation", "method"),
                         [("kane", "auto"), ("unformed", "Radau"), ("lagrange", "Radau"),
                          ("numpy", "Radau")])
def test_resting_penetration_in_every_formulation(formulation, method):
    # The NumPy engine evaluates every branch of the Piecewise: none may warn (NaN).
    model, s = _ball(lagrange=formulation == "lagrange", unformed=formulation == "unformed")
    k, c = sm.symbols("k c")
    if formulation == "unformed":
        kane, bodies, loads = model
        sys = System(kane, bodies=bodies, loads=loads)
    else:
        sys = System(model)
    sys.contacts = [Contact(s["P"], plane=(s["O"], s["N"].y), stiffness=k, damping=c,
                            exponent=1.5)]
    sys.constants = {s["m"]: 2.0, s["g"]: 9.81, k: 1e5, c: 1e5}
    delta = (2.0 * 9.81 / 1e5) ** (1 / 1.5)
    sys.initial_conditions = {s["y"]: -delta, s["vx"]: 0.0}
    sys.times = np.linspace(0, 1, 11)
    if formulation == "numpy":
        sys.backend = "numpy"
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        x = sys.integrate(method=method)
    assert np.allclose(x[:, 1], -delta, rtol=1e-9, atol=0)       # at rest: it stays
    assert np.allclose(sys.results["P_penetration"], delta, rtol=1e-9)


def test_a_block_stops_after_coulombs_distance_at_coulombs_time_and_stays():
    v0, mu, g = 2.0, 0.5, 9.81
    stop = v0 / (mu * g)
    distance = {}
    for v_s in (1e-2, 1e-3):
        sys = sliding_block(v0=v0, mu=mu, g=g, slip_speed=v_s, duration=3 * stop)
        sys.times = np.linspace(0, 3 * stop, 301)         # stop is times[100]
        x = sys.integrate(method="Radau")
        t = sys.times
        # The regularized law's own closed form, to the integration's accuracy:
        assert x[-1, 0] == pytest.approx(regularized_distance(v0, mu, g, v_s), rel=1e-7)
        # at Coulomb's stopping time the speed is below the slip speed (0.74 v_s), and
        # it slides no further once stopped:
        assert t[100] == pytest.approx(stop, rel=1e-14) and abs(x[100, 2]) < v_s
        assert np.all(np.abs(x[t >= 2 * stop, 2]) < 1e-6 * v0)
        assert np.ptp(x[t >= 2 * stop, 0]) < 1e-7
        # the friction was mu m g while it slid fast, the floor carried the weight:
        sliding = np.abs(x[:, 2]) > 100 * v_s
        friction = sys.results["floor_friction_force"][sliding]
        assert np.allclose(friction, mu * g, rtol=1e-4)
        assert np.allclose(sys.results["floor_normal_force"], g, rtol=1e-9)
        distance[v_s] = x[-1, 0]
    coulomb = coulomb_distance(v0, mu, g)
    errors = [abs(distance[v_s] - coulomb) for v_s in (1e-2, 1e-3)]
    assert errors[1] < errors[0] / 50          # shrinks with v_s² (and a log)
    assert errors[1] < 1e-5 * coulomb


def test_two_spheres_collide_as_newtons_law_says():
    x1, x2, v1, v2 = me.dynamicsymbols("x1 x2 v1 v2")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P1 = O.locatenew("P1", x1 * N.x)
    P1.set_vel(N, v1 * N.x)
    P2 = O.locatenew("P2", x2 * N.x)
    P2.set_vel(N, v2 * N.x)
    m1, m2 = 1.0, 3.0
    kane = me.KanesMethod(N, [x1, x2], [v1, v2], kd_eqs=[x1.diff() - v1, x2.diff() - v2])
    kane.kanes_equations([me.Particle("a", P1, m1), me.Particle("b", P2, m2)], [])
    d = sm.Symbol("d")
    sys = System(kane, initial_conditions={x1: 0.0, x2: 1.0, v1: 2.0, v2: -1.0},
                 times=np.linspace(0, 1, 201))
    sys.contacts = [Contact((P1, P2), distance=d, stiffness=1e6, exponent=1.5)]
    sys.constants = {d: 0.2}
    x = sys.integrate()
    u1, u2 = 2.0, -1.0
    after1 = ((m1 - m2) * u1 + 2 * m2 * u2) / (m1 + m2)     # elastic: e = 1
    after2 = ((m2 - m1) * u2 + 2 * m1 * u1) / (m1 + m2)
    assert x[-1, 2] == pytest.approx(after1, rel=1e-7)
    assert x[-1, 3] == pytest.approx(after2, rel=1e-7)
    assert sys.results["P1_P2_penetration"].max() > 0         # they did touch


def test_energy_lost_is_the_work_of_damping_and_friction():
    model, s = _ball()
    k, c, mu = sm.symbols("k c mu")
    sys = System(model)
    floor = Contact(s["P"], plane=(s["O"], s["N"].y), stiffness=k, damping=c, friction=mu,
                    exponent=1.5, slip_speed=0.05, name="floor")
    sys.contacts = [floor]
    m, g = s["m"], s["g"]
    sys.outputs["energy"] = (m * (s["vx"] ** 2 + s["vy"] ** 2) / 2 + m * g * s["y"])
    sys.constants = {m: 1.0, g: 9.81, k: 1e5, c: 5e3, mu: 0.3}
    sys.initial_conditions = {s["y"]: 0.1, s["vx"]: 1.0}
    sys.times = np.linspace(0, 1.0, 40001)
    sys.integrate(method="Radau", rtol=1e-10, atol=1e-12)
    r = sys.results
    energy = r["energy"] + r["floor_elastic_energy"]
    power = r["floor_dissipated_power"]
    assert power.min() >= 0
    lost = energy[0] - energy[-1]
    assert lost > 0.1                          # several bounces, and sliding
    assert simpson(power, x=sys.times) == pytest.approx(lost, rel=1e-5)


def test_no_force_at_zero_penetration_and_none_pulling():
    model, s = _ball()
    k, c, mu = sm.symbols("k c mu", positive=True)
    eom = equations_of_motion(model)
    for n in (1, 1.5, 0.5):
        floor = Contact(s["P"], plane=(s["O"], s["N"].y), stiffness=k, damping=c,
                        friction=mu, exponent=n)
        forces = generalized_forces(model, eom, [floor])
        values = {k: 1e4, c: 1e3, mu: 0.5, s["vx"]: 0.3, s["x"]: 0.0}
        for y, vy, expected in [(0.0, -2.0, 0.0), (1e-3, -2.0, 0.0), (-1e-16, -2.0, None),
                                (-1e-3, 20.0, 0.0)]:   # touching; above; just in; leaving fast
            vertical = float(forces[1].subs({**values, s["y"]: y, s["vy"]: vy}))
            if expected is None:
                assert 0 < vertical < 1e-3       # tiny just inside: no jump at first touch
            else:
                assert vertical == expected      # never a pull (vy > k/c: lifting off)


def test_the_compiled_forces_and_their_jacobian_are_finite_and_exact():
    # The stiff solver's Jacobian is taken in forward mode through the generated code's
    # Piecewise: compared with central differences of the compiled rhs, in and out of contact.
    model, s = _ball()
    sys = System(model, constants={s["m"]: 1.0, s["g"]: 9.81})
    sys.contacts = [Contact(s["P"], plane=(s["O"], s["N"].y), stiffness=1e4, damping=50.0,
                            friction=0.4, exponent=1.5, slip_speed=0.1)]
    sys.times = [0.0, 1.0]
    _, p, _, plan, engine = sys._prepare()
    r = plan.values(np.zeros(4), 0.0)
    for state in ([0.0, -0.01, 0.3, -1.0], [0.0, 0.02, 0.3, -1.0], [0.1, -0.003, -0.05, 0.5]):
        state = np.array(state)
        jac = engine.jacobian(0.0, state, p, r)
        h = 1e-7
        numeric = np.column_stack([(engine.rhs(0.0, state + h * e, p, r)
                                    - engine.rhs(0.0, state - h * e, p, r)) / (2 * h)
                                   for e in np.eye(4)])
        assert np.all(np.isfinite(jac))
        assert np.allclose(jac, numeric, rtol=1e-5, atol=1e-4)


# -- contacts with moving bodies ---------------------------------------------------------------

def _platform(with_contact):
    """A particle on a plane that turns (angle th) and slides (s) in N: the plane is B's."""
    x, y, th, s_ = me.dynamicsymbols("x y th s")
    vx, vy, w, vs = me.dynamicsymbols("vx vy w vs")
    k, c, mu, v_s = sm.symbols("k c mu v_s")
    N = me.ReferenceFrame("N")
    B = N.orientnew("B", "Axis", (th, N.z))
    B.set_ang_vel(N, w * N.z)
    O = me.Point("O")
    O.set_vel(N, 0)
    C = O.locatenew("C", s_ * N.x)
    C.set_vel(N, vs * N.x)
    P = O.locatenew("P", x * N.x + y * N.y)
    P.set_vel(N, vx * N.x + vy * N.y)
    kane = me.KanesMethod(N, [x, y, th, s_], [vx, vy, w, vs],
                          kd_eqs=[x.diff() - vx, y.diff() - vy, th.diff() - w, s_.diff() - vs])
    plate = me.RigidBody("plate", C, B, 2.0, (me.inertia(B, 0, 0, 0.5), C))
    bodies = [me.Particle("p", P, 1.0), plate]
    loads = [(P, -9.81 * N.y)]
    contact = Contact(P, plane=(C, B.y), stiffness=k, damping=c, friction=mu, slip_speed=v_s)
    if not with_contact:
        # The same loads by hand: on P, and on B at the point of B under P.
        r = P.pos_from(C)
        v_rel = P.vel(N) - C.vel(N) - B.ang_vel_in(N).cross(r)
        delta = -r.dot(B.y)
        rate = -v_rel.dot(B.y)
        fn = sm.Piecewise((delta ** 1 * (k + c * rate), (delta > 0) & (k + c * rate > 0)),
                          (0, True))
        slip = v_rel - v_rel.dot(B.y) * B.y
        force = fn * B.y - mu * fn * slip / sm.sqrt(slip.dot(slip) + v_s**2)
        Q = C.locatenew("Q", r)
        Q.v2pt_theory(C, N, B)
        loads += [(P, force), (Q, -force)]
    kane.kanes_equations(bodies, loads)
    sys = System(kane, constants={k: 1e4, c: 30.0, mu: 0.4, v_s: 0.05})
    if with_contact:
        sys.contacts = [contact]
    return sys


def test_a_plane_fixed_in_a_moving_body_gives_the_loads_written_by_hand():
    contact, by_hand = _platform(True), _platform(False)
    rng = np.random.default_rng(1)
    for _ in range(5):
        state = rng.normal(size=8)
        state[1] = np.sin(state[2]) * state[0] - 0.01      # a little inside the turned plane
        assert np.allclose(contact.rhs(state), by_hand.rhs(state), rtol=1e-10, atol=1e-10)
    contact.initial_conditions = {"y": 0.05, "vx": 0.5}
    contact.times = np.linspace(0, 1, 5)
    by_hand.initial_conditions = contact.initial_conditions
    by_hand.times = contact.times
    assert np.allclose(contact.integrate(method="Radau"), by_hand.integrate(method="Radau"),
                       rtol=1e-7, atol=1e-9)


def test_a_block_on_a_free_cart_slides_the_distance_momentum_allows():
    # Relative deceleration mu g (1 + m/M): it slides v0² / (2 mu g (1 + m/M)) on the cart,
    # and both end at the common speed m v0 / (m + M).
    x, y, X, vx, vy, V = me.dynamicsymbols("x y X vx vy V")
    N = me.ReferenceFrame("N")
    B = N.orientnew("B", "Axis", (0, N.z))
    B.set_ang_vel(N, 0)
    O = me.Point("O")
    O.set_vel(N, 0)
    C = O.locatenew("C", X * N.x)
    C.set_vel(N, V * N.x)
    P = C.locatenew("P", x * N.x + y * N.y)
    P.set_vel(N, (V + vx) * N.x + vy * N.y)
    m, M, g, mu, v0 = 1.0, 3.0, 9.81, 0.4, 1.5
    kane = me.KanesMethod(N, [x, y, X], [vx, vy, V],
                          kd_eqs=[x.diff() - vx, y.diff() - vy, X.diff() - V])
    kane.kanes_equations([me.Particle("block", P, m), me.Particle("cart", C, M)],
                         [(P, -m * g * N.y)])
    sys = System(kane)
    sys.contacts = [Contact(P, plane=(C, B.y), stiffness=1e5, damping=1e4, friction=mu,
                            slip_speed=1e-4)]
    sys.initial_conditions = {y: -m * g / 1e5, vx: v0, V: 0.0}
    sys.times = np.linspace(0, 1.5, 151)
    state = sys.integrate(method="Radau")
    assert state[-1, 0] == pytest.approx(v0**2 / (2 * mu * g * (1 + m / M)), rel=1e-5)
    assert state[-1, 5] == pytest.approx(m * v0 / (m + M), rel=1e-6)
    assert abs(state[-1, 3]) < 1e-8


def test_constrained_kane_gets_the_contact_through_its_independent_speeds():
    # The particle's x speed made dependent (vx = vy): the contact's force along N.x
    # reaches the independent speed's row as Aᵀ F_d, as Kane's loads do.
    model, s = _ball()
    x, y, vx, vy, N, O, P = (s[n] for n in ("x", "y", "vx", "vy", "N", "O", "P"))
    k, mu = sm.symbols("k mu")
    built = []
    for by_hand in (False, True):
        kane = me.KanesMethod(N, [x, y], [vy], u_dependent=[vx],
                              kd_eqs=[x.diff() - vx, y.diff() - vy],
                              velocity_constraints=[vx - vy])
        loads = [(P, -s["m"] * s["g"] * N.y)]
        floor = Contact(P, plane=(O, N.y), stiffness=k, friction=mu)
        if by_hand:
            parts = floor.forces(N, kane.kindiffdict())
            loads.append((P, parts["normal_force"] * N.y + parts["friction"]))
        kane.kanes_equations([me.Particle("ball", P, s["m"])], loads)
        eom = equations_of_motion(kane)
        built.append(eom if by_hand else with_contacts(kane, eom, [floor]))
    point = {x: 0.1, y: -0.01, vx: 0.2, vy: 0.2, k: 1e3, mu: 0.3, s["m"]: 1.0, s["g"]: 9.8}
    ours, theirs = ([float(e.subs(point)) for e in eom.forcing] for eom in built)
    assert ours == pytest.approx(theirs, rel=1e-12)


# -- integrators, sweeps, outputs --------------------------------------------------------------

def test_a_stiff_contact_switches_auto_to_radau_and_warns_an_explicit_method():
    sys = sliding_block(slip_speed=1e-4)
    with warnings.catch_warnings():
        warnings.simplefilter("error", StiffnessWarning)
        auto = sys.integrate()
    assert "Radau" in str(sys.results.stats)
    with pytest.warns(StiffnessWarning, match="Radau"):
        explicit = sys.integrate(method="RK45", rtol=1e-6, atol=1e-9, max_steps=2_000_000)
    assert np.allclose(auto[:, 0], explicit[:, 0], atol=1e-4)


def test_contact_constants_are_swept():
    sys = sliding_block(duration=1.0)
    ds = sys.sweep({"mu": [0.25, 0.5]}, progress=False, method="Radau")
    assert list(ds["status"].values) == ["ok", "ok"]
    distance = ds["x"].values[:, -1]
    # Half the friction, twice the distance (both stopped by 1 s).
    assert distance == pytest.approx([regularized_distance(2.0, mu, 9.81, 1e-3)
                                      for mu in (0.25, 0.5)], rel=1e-6)


def test_a_sympy_system_pressed_by_an_input_rests_at_its_penetration():
    # A sympy System (formed by multibody), pushed down by a specified force F: k δ = m g + F.
    y, v, F = me.dynamicsymbols("y v F")
    m, g = sm.symbols("m g")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", y * N.y)
    P.set_vel(N, v * N.y)
    model = me.System(N, O)
    model.add_coordinates(y)
    model.add_speeds(v)
    model.add_kdes(y.diff() - v)
    model.add_bodies(me.Particle("ball", P, m))
    model.add_loads((P, -(m * g + F) * N.y))
    sys = System(model, constants={m: 1.0, g: 9.81}, specifieds={F: 10.19})
    sys.contacts = [Contact(P, plane=(O, N.y), stiffness=1e4, damping=1e5)]
    sys.times = np.linspace(0, 2, 5)
    x = sys.integrate()
    assert x[-1, 0] == pytest.approx(-20.0 / 1e4, rel=1e-6)


def test_setting_contacts_again_replaces_them():
    sys = sliding_block()
    first = sys.integrate(method="Radau")[-1, 0]
    copy = pickle.loads(pickle.dumps(sys))     # Dask's sweeps pickle the system
    assert copy.integrate(method="Radau")[-1, 0] == first
    sys.contacts = sys.contacts            # the same again: not added twice
    assert sys.integrate(method="Radau")[-1, 0] == pytest.approx(first, rel=1e-9)
    sys.contacts = []
    assert not [n for n in sys.outputs if n.startswith("floor_")]
    sys.constants = {n: v for n, v in sys.constants.items() if str(n) in ("m", "g")}
    free = sys.integrate()                  # falls freely, no floor
    y0 = sys.initial_conditions["y"]
    assert free[-1, 1] == pytest.approx(y0 - 9.81 * sys.times[-1] ** 2 / 2, rel=1e-9)


# -- bad input -------------------------------------------------------------------------------

@pytest.fixture
def ball():
    return _ball()


@pytest.mark.parametrize(("changes", "message"), [
    ({"stiffness": -1.0}, "stiffness must be zero or positive, not -1.0"),
    ({"damping": -0.5}, "damping must be zero or positive, not -0.5"),
    ({"friction": -0.1}, "friction must be zero or positive, not -0.1"),
    ({"exponent": 0}, "exponent must be positive, not 0"),
    ({"exponent": -1.5}, "exponent must be positive, not -1.5"),
    ({"slip_speed": 0.0}, "slip_speed must be positive, not 0.0"),
    ({"stiffness": float("nan")}, "stiffness must be a finite real number, not nan"),
    ({"stiffness": "k + "}, "stiffness is 'k + ': not a number"),
    ({"damping": None}, "damping must be a number or a constant symbol, not None"),
])
def test_bad_constants_are_named(ball, changes, message):
    _, s = ball
    given = {"stiffness": 1e4, **changes}
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace("+", r"\+")):
        Contact(s["P"], plane=(s["O"], s["N"].y), **given)


@pytest.mark.parametrize(("normal", "message"), [
    (0, "must be a sympy.physics.vector Vector"),
    ("zero", "the zero vector"),
    ("two", "has length 2, not 1"),
    ("tilted", r"has length 1.41421, not 1"),
    ("mixed", "written in several frames"),
    ("moving", "changes with time"),
])
def test_bad_normals_are_named(ball, normal, message):
    _, s = ball
    N = s["N"]
    B = N.orientnew("B", "Axis", (s["x"], N.z))
    value = {0: 0, "zero": 0 * N.y, "two": 2 * N.y, "tilted": N.x + N.y,
             "mixed": (N.y + B.y) / 2, "moving": s["y"] * N.y}[normal]
    with pytest.raises(InputError, match=message):
        Contact(s["P"], plane=(s["O"], value), stiffness=1.0)


def test_a_symbolic_unit_normal_is_taken():
    _, s = _ball()
    gamma = sm.Symbol("gamma")
    N = s["N"]
    slope = Contact(s["P"], plane=(s["O"], sm.sin(gamma) * N.x + sm.cos(gamma) * N.y),
                    stiffness=1.0)
    assert slope.frame is N


def test_a_point_not_in_the_model_is_named(ball):
    model, s = ball
    N, O = s["N"], s["O"]
    stray = O.locatenew("Q", me.dynamicsymbols("z") * N.y)
    stray.set_vel(N, me.dynamicsymbols("z").diff() * N.y)
    sys = System(model)
    with pytest.raises(ModelError, match=r"contact Q moves with .*z.*no state or input"):
        sys.contacts = [Contact(stray, plane=(O, N.y), stiffness=1.0)]
    fixed = O.locatenew("F", N.x)
    fixed.set_vel(N, 0)
    with pytest.raises(ModelError, match="no generalized speed of the system moves F"):
        sys.contacts = [Contact(fixed, plane=(O, N.y), stiffness=1.0)]
    lost = me.Point("L")
    with pytest.raises(ModelError, match=r"contact L: .*are its points in the model"):
        sys.contacts = [Contact(lost, plane=(O, N.y), stiffness=1.0)]
    assert sys.contacts == []            # a refused list leaves the system as it was


def test_other_bad_shapes_are_named(ball):
    _, s = ball
    P, O, N = s["P"], s["O"], s["N"]
    with pytest.raises(InputError, match="needs plane="):
        Contact(P, stiffness=1.0)
    with pytest.raises(InputError, match="needs distance="):
        Contact((P, O), stiffness=1.0)
    with pytest.raises(InputError, match=r"distance must be positive, not -0\.1"):
        Contact((P, O), distance=-0.1, stiffness=1.0)
    with pytest.raises(InputError, match="Point, not 'P'"):
        Contact("P", plane=(O, N.y), stiffness=1.0)
    with pytest.raises(InputError, match="radius= is for a plane contact"):
        Contact((P, O), distance=1.0, radius=0.5, stiffness=1.0)
    moving = O.locatenew("M", s["x"] * N.x)
    moving.set_vel(N, s["vx"] * N.x)
    with pytest.raises(ModelError, match="the plane's point M moves in N"):
        System(ball[0]).contacts = [Contact(P, plane=(moving, N.y), stiffness=1.0)]
    with pytest.raises(InputError, match="two different points"):
        Contact((P, P), distance=1.0, stiffness=1.0)
    with pytest.raises(InputError, match="two contacts are named 'P'"):
        sys = System(ball[0])
        sys.contacts = [Contact(P, plane=(O, N.y), stiffness=1.0)] * 2


def test_a_symbolic_exponent_takes_its_value_from_the_constants():
    model, s = _ball()
    n = sm.Symbol("n")
    sys = System(model)
    sys.contacts = [Contact(s["P"], plane=(s["O"], s["N"].y), stiffness=1e4, damping=1e4,
                            exponent=n)]
    sys.initial_conditions = {s["y"]: 0.0}
    sys.times = np.linspace(0, 3, 4)
    for value in (1.0, 1.5, 2.0):
        sys.constants = {s["m"]: 1.0, s["g"]: 9.81, n: value}
        sys.integrate()
        assert sys.results["P_penetration"][-1] == pytest.approx(
            (9.81 / 1e4) ** (1 / value), rel=1e-6)
