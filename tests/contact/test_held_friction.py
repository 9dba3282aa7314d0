"""Coulomb friction while an Impact contact rests: sliding to a stop, sticking, slipping.

Closed forms of a particle on a fixed plane with gravity: sliding on a floor it
stops after ``v0² / (2 mu g)``; on an incline of angle ``a`` it sticks if
``tan a <= mu`` and else slides down with ``g (sin a - mu cos a)``; pushed up
it decelerates with ``g (sin a + mu cos a)`` and then slides down.
"""

import math

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System
from multibody.contact import Impact
from multibody.models import bouncing_ball
from multibody.models.contact_models import derive_ball

G = 9.81
#: The slip a sliding contact sticks at (100 atol at the default atol of 1e-9): the
#: stick event comes that slip's deceleration time before the exact stop.
STICK = 100 * 1e-9 + 1e-12


def test_a_ball_sliding_on_the_floor_stops_where_coulomb_says():
    v0, mu = 2.0, 0.3
    stop = v0 / (mu * G)
    sys = bouncing_ball(height=0.0, friction=mu, vx0=v0, duration=1.0)
    sys.times = np.linspace(0.0, 1.0, 101)
    x = sys.integrate()
    t = sys.times
    sliding = t < stop
    # x = v0 t - mu g t² / 2 while it slides, then stopped where it stopped.
    expected = np.where(sliding, v0 * t - 0.5 * mu * G * t**2, v0**2 / (2 * mu * G))
    np.testing.assert_allclose(x[:, 0], expected, atol=1e-8)
    np.testing.assert_allclose(x[:, 2], np.where(sliding, v0 - mu * G * t, 0.0), atol=1e-8)
    assert abs(x[-1, 2]) < 1e-12                   # stopped, not creeping at the stick speed
    events = sys.results.events
    assert list(events["event"]) == ["rest", "stick"]
    assert events["t"].iloc[1] == pytest.approx(stop - STICK / (mu * G), abs=1e-9)


def _incline(angle: float, mu: float, speed: float, duration: float) -> System:
    """The catalog's point mass (``derive_ball``) on a plane through O with normal
    (-sin a, 0, cos a), ``speed`` up it."""
    b = derive_ball()
    sys = System(b.kane, constants={b.m: 1.0, b.g: G},
                 initial_conditions={b.vx: speed * math.cos(angle),
                                     b.vz: speed * math.sin(angle)},
                 times=np.linspace(0.0, duration, 81))
    sys.contacts = [Impact(b.P, plane=(b.O, (-math.sin(angle), 0.0, math.cos(angle))),
                           restitution=0.0, friction=mu, name="slope")]
    return sys


def _along(sys: System, x: np.ndarray, angle: float) -> np.ndarray:
    return x[:, 0] * math.cos(angle) + x[:, 1] * math.sin(angle)


def test_a_particle_sticks_on_a_slope_its_friction_holds():
    angle, mu = 0.3, 0.5                                  # tan 0.3 = 0.309 < 0.5
    sys = _incline(angle, mu, 0.0, 2.0)
    x = sys.integrate()
    np.testing.assert_allclose(x, 0.0, atol=1e-12)
    assert list(sys.results.events["event"]) == ["rest"]


def test_a_particle_slides_down_a_slope_too_steep_for_its_friction():
    angle, mu = 0.3, 0.2                                  # tan 0.3 = 0.309 > 0.2
    sys = _incline(angle, mu, 0.0, 2.0)
    x = sys.integrate()
    a = G * (math.sin(angle) - mu * math.cos(angle))
    np.testing.assert_allclose(_along(sys, x, angle), -0.5 * a * sys.times**2, atol=1e-8)
    # On the plane all the way (the gap held at 0).
    gap = -x[:, 0] * math.sin(angle) + x[:, 1] * math.cos(angle)
    np.testing.assert_allclose(gap, 0.0, atol=1e-9)
    assert list(sys.results.events["event"]) == ["rest", "slip"]


def test_pushed_up_a_steep_slope_it_stops_then_slides_back_down():
    angle, mu, v0 = 0.3, 0.2, 3.0
    sys = _incline(angle, mu, v0, 2.0)
    x = sys.integrate()
    up = G * (math.sin(angle) + mu * math.cos(angle))
    down = G * (math.sin(angle) - mu * math.cos(angle))
    t1 = v0 / up
    s1 = v0**2 / (2 * up)
    t = sys.times
    expected = np.where(t < t1, v0 * t - 0.5 * up * t**2, s1 - 0.5 * down * (t - t1)**2)
    np.testing.assert_allclose(_along(sys, x, angle), expected, atol=1e-7)
    assert "stick" not in list(sys.results.events["event"])


def test_pushed_up_a_gentle_slope_it_stops_and_stays():
    angle, mu, v0 = 0.3, 0.5, 3.0
    sys = _incline(angle, mu, v0, 2.0)
    x = sys.integrate()
    up = G * (math.sin(angle) + mu * math.cos(angle))
    s1 = v0**2 / (2 * up)
    s = _along(sys, x, angle)
    assert s[-1] == pytest.approx(s1, abs=1e-8)
    events = sys.results.events
    assert list(events["event"]) == ["rest", "stick"]
    assert events["t"].iloc[-1] == pytest.approx(v0 / up - STICK / up, abs=1e-9)


def test_a_bouncing_ball_that_rests_still_sliding_slides_to_a_stop():
    # Each impact's friction takes mu (1 + e) v_n from the sliding speed; resting with
    # the rest of it, the ball slides to a stop with friction mu m g.
    h, e, mu, vx0 = 0.5, 0.5, 0.02, 1.5
    sys = bouncing_ball(height=h, restitution=e, friction=mu, vx0=vx0, duration=8.0)
    x = sys.integrate()
    v1, t1 = math.sqrt(2 * G * h), math.sqrt(2 * h / G)
    rest_speed = vx0 - mu * (1 + e) * v1 / (1 - e)
    at_rest = vx0 * t1 + sum((vx0 - mu * (1 + e) * v1 * (1 - e**k) / (1 - e))
                             * 2 * v1 * e**k / G for k in range(1, 200))
    events = sys.results.events
    assert list(events["event"])[-2:] == ["rest", "stick"]
    rest = events.iloc[-2]
    # The bounces the rest leaves out (rising less than rest_height) would take
    # mu (1 + e) of their ~4e-4 m/s more (5e-5 in all) and ~2e-4 s (x: 2.4e-4).
    assert rest["v_x"] == pytest.approx(rest_speed, abs=1e-4)
    assert rest["x"] == pytest.approx(at_rest, abs=5e-4)
    assert rest["t"] == pytest.approx(t1 * (1 + e) / (1 - e), abs=1e-3)
    # From the rest on, Coulomb's sliding with the normal force m g, exactly: from an
    # output time t_a while it slides, it stops after v²/(mu g) at x + v²/(2 mu g).
    t = sys.times
    a = int(np.searchsorted(t, rest["t"] + 0.1))
    v_a = x[a, 2]
    sliding = (t >= t[a]) & (t < events["t"].iloc[-1])
    np.testing.assert_allclose(x[sliding, 2], v_a - mu * G * (t[sliding] - t[a]), atol=1e-8)
    assert events["t"].iloc[-1] == pytest.approx(t[a] + (v_a - STICK) / (mu * G), abs=1e-9)
    assert x[-1, 0] == pytest.approx(x[a, 0] + v_a**2 / (2 * mu * G), abs=1e-8)
    assert np.all(x[:, 1] >= -1e-9)


def test_a_ball_bouncing_across_the_floor_does_not_step_over_a_small_bounce():
    # Moving sideways, the state's size lets the first step after an impact be longer
    # than a small bounce: it was stepped over, and the ball fell through the floor.
    sys = bouncing_ball(height=0.5, restitution=0.5, vx0=1.5, duration=3.0)
    x = sys.integrate()
    events = sys.results.events
    impacts = events[events["event"] == "impact"]["t"].to_numpy()
    v1, t1 = math.sqrt(2 * G * 0.5), math.sqrt(2 * 0.5 / G)
    expected = t1 + np.concatenate(([0.0], np.cumsum(2 * v1 * 0.5 ** np.arange(1, 40) / G)))
    np.testing.assert_allclose(impacts, expected[:len(impacts)], atol=1e-9)
    assert len(impacts) >= 10 and list(events["event"])[-1] == "rest"
    assert np.all(x[:, 1] >= -1e-9)
    np.testing.assert_allclose(x[:, 0], 1.5 * sys.times, atol=1e-9)


def test_sliding_in_the_plane_in_3d_it_stops_along_its_first_direction():
    # Two tangent directions: the friction against the slip keeps the direction, and
    # the slip is stopped (not left at the speed it sticks at).
    x, y, z, vx, vy, vz = me.dynamicsymbols("x y z v_x v_y v_z")
    m, g = sm.symbols("m g", positive=True)
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", x * N.x + y * N.y + z * N.z)
    P.set_vel(N, vx * N.x + vy * N.y + vz * N.z)
    kane = me.KanesMethod(N, [x, y, z], [vx, vy, vz],
                          kd_eqs=[x.diff() - vx, y.diff() - vy, z.diff() - vz])
    kane.kanes_equations([me.Particle("p", P, m)], [(P, -m * g * N.z)])
    mu, v0 = 0.25, np.array([1.2, 0.9])
    sys = System(kane, constants={m: 1.0, g: G},
                 initial_conditions={vx: v0[0], vy: v0[1]}, times=np.linspace(0, 1.0, 51))
    sys.contacts = [Impact(P, plane=(O, N.z), restitution=0.0, friction=mu, name="floor")]
    states = sys.integrate()
    speed = float(np.hypot(*v0))
    stop = speed / (mu * G)
    t = sys.times
    s = np.where(t < stop, speed * t - 0.5 * mu * G * t**2, speed**2 / (2 * mu * G))
    np.testing.assert_allclose(states[:, 0], s * v0[0] / speed, atol=1e-8)
    np.testing.assert_allclose(states[:, 1], s * v0[1] / speed, atol=1e-8)
    assert np.abs(states[-1, 3:]).max() < 1e-12
    assert list(sys.results.events["event"]) == ["rest", "stick"]
