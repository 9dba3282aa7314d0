"""Impacts and events with resets, against closed forms (multibody.contact, integrators.hybrid)."""
import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System
from multibody.contact import Impact
from multibody.errors import InputError
from multibody.events import Event
from multibody.models.contact_models import bouncing_ball, derive_ball, newtons_cradle

G = 9.81


def _flights(h, e, n):
    """Closed form: the first n impact times of a ball dropped from h."""
    t1 = np.sqrt(2 * h / G)
    v1 = G * t1
    return t1 + np.concatenate(([0.0], np.cumsum(2 * e ** np.arange(1, n) * v1 / G)))


@pytest.mark.parametrize("method", ["auto", "RK45", "Radau", "LSODA"])
def test_ball_impact_times_and_the_accumulation_point(method):
    h, e = 1.0, 0.5
    sys = bouncing_ball(height=h, restitution=e, duration=2.0)
    x = sys.integrate(method=method)
    events = sys.results.events
    impacts = events[events["event"] == "impact"]
    # LSODA's error control is the loosest of them (1.4e-8 off at the 8th impact).
    np.testing.assert_allclose(impacts["t"].to_numpy()[:8], _flights(h, e, 8), rtol=0,
                               atol=1e-7 if method == "LSODA" else 1e-8)
    t_inf = np.sqrt(2 * h / G) * (1 + e) / (1 - e)
    rest = events[events["event"] == "rest"]
    assert len(rest) == 1 and list(events["contact"].unique()) == ["floor"]
    t_rest = float(rest["t"].iloc[0])
    assert t_rest <= t_inf + 1e-9 and t_inf - t_rest < 1e-3
    # Resting on the floor from there, never below it, to the end.
    z = x[:, 1]
    assert len(x) == len(sys.times)
    assert z.min() >= -1e-9
    after = sys.times > t_inf + 1e-6
    np.testing.assert_allclose(z[after], 0.0, atol=1e-9)
    np.testing.assert_allclose(x[after, 3], 0.0, atol=1e-9)


def test_outputs_between_impacts_come_from_their_own_flight():
    h, e = 1.0, 0.8
    sys = bouncing_ball(height=h, restitution=e, duration=2.5)
    sys.times = np.linspace(0.0, 2.5, 2001)
    x = sys.integrate()
    t_hit = _flights(h, e, 6)
    v = G * t_hit[0] * e ** np.arange(1, 6)          # rebound speeds
    t = sys.times
    exact = np.where(t < t_hit[0], h - G * t**2 / 2, np.nan)
    for n in range(5):
        flight = (t >= t_hit[n]) & (t < t_hit[n + 1])
        s = t[flight] - t_hit[n]
        exact[flight] = v[n] * s - G * s**2 / 2
    known = ~np.isnan(exact)
    np.testing.assert_allclose(x[known, 1], exact[known], atol=1e-8)


def test_impulse_and_energy_lost_at_each_impact():
    sys = bouncing_ball(height=2.0, restitution=0.6, duration=1.3)   # one impact
    sys.constants[sm.Symbol("m", nonnegative=True)] = 3.0
    sys.integrate()
    first = sys.results.events.iloc[0]
    v = np.sqrt(2 * G * 2.0)
    assert first["v_z"] == pytest.approx(-v, rel=1e-9)
    assert first["impulse"] == pytest.approx(3.0 * (1 + 0.6) * v, rel=1e-9)
    # Energy lost = 1/2 (1 - e²) m_eff v_n²: in the flight after it, e² m g h is left.
    r = sys.results
    flight = sys.times > first["t"] + 1e-6
    energy = 0.5 * 3.0 * (r["v_z"][flight]**2 + r["v_x"][flight]**2) + 3.0 * G * r["z"][flight]
    lost = 3.0 * G * 2.0 - energy
    np.testing.assert_allclose(lost, 0.5 * (1 - 0.6**2) * 3.0 * v**2, rtol=1e-9)


def _two_bodies(m1, m2, v1, v2, e, d=0.2):
    x1, x2, u1, u2 = me.dynamicsymbols("x1 x2 u1 u2")
    a, b, r = sm.symbols("m1 m2 e")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P1 = O.locatenew("P1", x1 * N.x)
    P1.set_vel(N, u1 * N.x)
    P2 = O.locatenew("P2", x2 * N.x)
    P2.set_vel(N, u2 * N.x)
    kane = me.KanesMethod(N, [x1, x2], [u1, u2], kd_eqs=[x1.diff() - u1, x2.diff() - u2])
    kane.kanes_equations([me.Particle("b1", P1, a), me.Particle("b2", P2, b)], [])
    sys = System(kane, constants={a: m1, b: m2, r: e},
                 initial_conditions={x1: 0.0, x2: 1.0, u1: v1, u2: v2},
                 times=np.linspace(0.0, 2.0, 21))
    sys.contacts = [Impact((P1, P2), distance=d, restitution=r)]
    return sys


@pytest.mark.parametrize("m1, m2, v1, v2, e", [(1.0, 3.0, 2.0, -0.5, 0.7),
                                                (2.0, 0.5, 1.0, 0.2, 0.0),
                                                (1.0, 1.0, 1.5, -1.5, 1.0)])
def test_two_body_collision_keeps_momentum_and_follows_newton(m1, m2, v1, v2, e):
    sys = _two_bodies(m1, m2, v1, v2, e)
    x = sys.integrate()
    event = sys.results.events.iloc[0]
    assert event["t"] == pytest.approx((1.0 - 0.2) / (v1 - v2), rel=1e-12)
    p = m1 * v1 + m2 * v2
    after1 = (p - m2 * e * (v1 - v2)) / (m1 + m2)
    after2 = (p + m1 * e * (v1 - v2)) / (m1 + m2)
    np.testing.assert_allclose(x[-1, 2:], [after1, after2], rtol=1e-12, atol=1e-12)
    assert m1 * x[-1, 2] + m2 * x[-1, 3] == pytest.approx(p, rel=1e-12)
    mu = m1 * m2 / (m1 + m2)                          # m_eff of the pair
    lost = 0.5 * (m1 * v1**2 + m2 * v2**2) - 0.5 * (m1 * x[-1, 2]**2 + m2 * x[-1, 3]**2)
    assert lost == pytest.approx(0.5 * (1 - e**2) * mu * (v1 - v2)**2, abs=1e-12)
    assert event["impulse"] == pytest.approx(mu * (1 + e) * (v1 - v2), rel=1e-12)


@pytest.mark.parametrize("n", [3, 5])
def test_newtons_cradle_passes_the_speed_to_the_last_ball(n):
    sys = newtons_cradle(n=n, angle=0.4, duration=1.0)
    x = sys.integrate()
    events = sys.results.events
    first = events[events["t"] == events["t"].iloc[0]]
    assert list(first["contact"]) == [f"P{i}-P{i + 1}" for i in range(1, n)]
    speed_in = abs(first["omega1"].iloc[0])
    assert speed_in == pytest.approx(np.sqrt(2 * G * (1 - np.cos(0.4))), rel=1e-8)
    just_after = np.flatnonzero(sys.times > first["t"].iloc[0])[0]
    omegas = x[just_after, n:]
    np.testing.assert_allclose(omegas[:-1], 0.0, atol=1e-12)
    # The last ball leaves with the first's speed (a little slowed since, by gravity).
    dt = sys.times[just_after] - first["t"].iloc[0]
    assert abs(omegas[-1]) == pytest.approx(speed_in, abs=G * dt + 1e-9)


def test_coulomb_friction_on_the_impulse_slides_or_sticks():
    v = np.sqrt(2 * G * 1.0)
    # Sliding: the tangential impulse is mu times the normal one.
    sys = bouncing_ball(height=1.0, restitution=0.5, friction=0.1, vx0=2.0, duration=0.6)
    x = sys.integrate()
    after = np.flatnonzero(sys.times > sys.results.events["t"].iloc[0])[0]
    assert x[after, 2] == pytest.approx(2.0 - 0.1 * 1.5 * v, rel=1e-9)
    # Sticking: with mu large enough the slip stops.
    sys = bouncing_ball(height=1.0, restitution=0.5, friction=1.0, vx0=2.0, duration=0.6)
    x = sys.integrate()
    assert x[after, 2] == pytest.approx(0.0, abs=1e-12)
    dt = sys.times[after] - sys.results.events["t"].iloc[0]
    assert x[after, 3] == pytest.approx(0.5 * v - G * dt, rel=1e-9)


def _particle():
    x, v = me.dynamicsymbols("x v")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", x * N.x)
    P.set_vel(N, v * N.x)
    kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
    kane.kanes_equations([me.Particle("p", P, sm.Symbol("m"))], [])
    sys = System(kane, constants={sm.Symbol("m"): 1.0}, initial_conditions={v: 1.0},
                 times=np.linspace(0.0, 2.0, 41))
    return sys, x, v


@pytest.mark.parametrize("method", ["DOP853", "RK23"])
def test_a_reset_in_a_step_comes_first_and_the_later_crossing_is_not_reported(method):
    sys, x, v = _particle()
    # x = t: both thresholds lie in the first step; the reset at 0.5 turns it back.
    events = [Event(x - 0.6, direction=1, name="far"),
              Event(x - 0.5, direction=1, reset={v: -v}, name="wall")]
    states = sys.integrate(method=method, events=events)
    found = sys.results.events
    assert list(found["event"]) == ["wall"]
    assert found["t"].iloc[0] == pytest.approx(0.5, abs=1e-12)
    np.testing.assert_allclose(states[:, 0], np.where(sys.times <= 0.5, sys.times,
                                                       1.0 - sys.times), atol=1e-12)


def test_user_resets_bounce_a_ball_at_the_closed_form_times():
    model = derive_ball()
    sys = System(model.kane, constants={model.m: 1.0, model.g: G},
                 initial_conditions={model.z: 1.0}, times=np.linspace(0.0, 1.3, 50))
    sys.integrate(events=[Event(model.z, direction=-1, reset={model.vz: -0.5 * model.vz},
                                name="bounce")])
    np.testing.assert_allclose(sys.results.events["t"].to_numpy()[:5], _flights(1.0, 0.5, 5),
                               atol=1e-9)


# -- bad input -----------------------------------------------------------------------

def test_a_reset_that_names_a_non_state_is_refused():
    sys, x, v = _particle()
    with pytest.raises(InputError, match="names w, which is not a state"):
        sys.integrate(events=[Event(x - 0.5, reset={sm.Symbol("w"): 0.0})])
    with pytest.raises(InputError, match="uses y"):
        sys.integrate(events=[Event(x - 0.5, reset={v: sm.Symbol("y")})])


def test_bad_impacts_are_refused_naming_the_problem():
    model = derive_ball()
    N, O, P = model.N, model.O, model.P
    with pytest.raises(InputError, match="zero normal"):
        Impact(P, plane=(O, (0, 0, 0)), restitution=0.5)
    with pytest.raises(InputError, match="length 2"):
        Impact(P, plane=(O, (0, 0, 2)), restitution=0.5)
    with pytest.raises(InputError, match="length 2"):     # a Vector: checked when set
        System(model.kane, constants={model.m: 1, model.g: 1}).contacts = \
            [Impact(P, plane=(O, 2 * N.z), restitution=0.5)]
    with pytest.raises(InputError, match="e must be in"):
        Impact(P, plane=(O, N.z), restitution=1.5)
    with pytest.raises(InputError, match="mu must be"):
        Impact(P, plane=(O, N.z), restitution=0.5, friction=-1)
    elsewhere = me.Point("Q")
    with pytest.raises(InputError, match="not in the model"):
        System(model.kane, constants={model.m: 1, model.g: 1}).contacts = \
            [Impact(elsewhere, plane=(O, N.z), restitution=0.5)]
    q = me.dynamicsymbols("q")
    other = O.locatenew("R", q * N.z)
    with pytest.raises(InputError, match=r"q.* not a state"):
        System(model.kane, constants={model.m: 1, model.g: 1}).contacts = \
            [Impact(other, plane=(O, N.z), restitution=0.5)]
    with pytest.raises(InputError, match=r"sys\.contacts must be"):
        System(model.kane, constants={model.m: 1, model.g: 1}).contacts = ["floor"]


def test_a_symbolic_restitution_is_checked_at_the_run():
    sys = bouncing_ball()
    sys.constants[sm.Symbol("e", nonnegative=True)] = 1.2
    with pytest.raises(InputError, match=r"restitution 1\.2: e must be in"):
        sys.integrate()


def test_a_start_inside_the_floor_is_refused():
    sys = bouncing_ball(height=-0.1)
    with pytest.raises(InputError, match=r"floor.*inside"):
        sys.integrate()


def test_solvers_that_cannot_take_impacts_say_which_can():
    sys = bouncing_ball()
    with pytest.raises(InputError, match=r"'auto', 'RK45', 'DOP853', 'Radau'"):
        sys.integrate(full_output=True)


def test_the_rimless_wheel_walks_at_mcgeers_steady_speed():
    from multibody.models.contact_models import rimless_wheel, rimless_wheel_steady_speed

    sys = rimless_wheel(spokes=8, slope=0.1, speed=1.5, duration=10.0, inertia=0.01)
    x = sys.integrate()
    events = sys.results.events
    # Each step: the new foot lands (rest) and the old one lifts (release), then the
    # angular speed is the one just after the impact.
    after = events[events["event"] == "release"]["omega"].to_numpy()
    assert len(after) >= 12
    steady = rimless_wheel_steady_speed(8, 0.1, inertia=0.01)
    assert after[-1] == pytest.approx(steady, rel=1e-4)
    assert abs(after[0] - steady) > 100 * abs(after[-1] - steady)     # it got there
    # The feet never go through the slope: the hub stays a spoke's cos(alpha) above it.
    assert x[:, 1].min() >= np.cos(np.pi / 8) - 1e-8


def test_a_contact_appended_to_the_list_is_checked_and_taken():
    model = derive_ball()
    sys = System(model.kane, constants={model.m: 1.0, model.g: G},
                 initial_conditions={model.z: 1.0}, times=np.linspace(0.0, 0.6, 61))
    sys.contacts.append(model.impact)
    sys.constants[model.e] = 0.5          # its constants are the system's now
    sys.constants[model.mu] = 0.0
    sys.integrate()
    assert sys.results.events["t"].iloc[0] == pytest.approx(np.sqrt(2 / G), abs=1e-9)
    sys.contacts.append("wall")
    with pytest.raises(InputError, match=r"sys\.contacts must be"):
        sys.integrate()


def test_an_impact_keeps_the_constraints_dependent_speeds_follow():
    # Two masses held a length L apart (x2 = x1 + L, u2 = u1: dependent): the second
    # hits a wall, and the pair rebounds as one mass m1 + m2.
    x1, x2, u1, u2 = me.dynamicsymbols("x1 x2 u1 u2")
    m1, m2, L, e = sm.symbols("m1 m2 L e")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P1 = O.locatenew("P1", x1 * N.x)
    P1.set_vel(N, u1 * N.x)
    P2 = O.locatenew("P2", x2 * N.x)
    P2.set_vel(N, u2 * N.x)
    kane = me.KanesMethod(N, [x1], [u1], kd_eqs=[x1.diff() - u1, x2.diff() - u2],
                          q_dependent=[x2], configuration_constraints=[x2 - x1 - L],
                          u_dependent=[u2], velocity_constraints=[u2 - u1])
    kane.kanes_equations([me.Particle("a", P1, m1), me.Particle("b", P2, m2)], [])
    wall = O.locatenew("W", 2.0 * N.x)
    wall.set_vel(N, 0)
    sys = System(kane, constants={m1: 1.0, m2: 3.0, L: 0.5, e: 0.6},
                 initial_conditions={x1: 0.0, x2: 0.5, u1: 1.0, u2: 1.0},
                 times=np.linspace(0.0, 3.0, 31))
    sys.contacts = [Impact(P2, plane=(wall, -N.x), restitution=e, name="wall")]
    x = sys.integrate()
    event = sys.results.events.iloc[0]
    assert event["t"] == pytest.approx(1.5, rel=1e-12)
    assert event["impulse"] == pytest.approx((1.0 + 3.0) * (1 + 0.6) * 1.0, rel=1e-12)
    np.testing.assert_allclose(x[-1, 2:], [-0.6, -0.6], rtol=1e-12)
    assert np.abs(sys.results.constraint_residuals.to_numpy()).max() < 1e-9
