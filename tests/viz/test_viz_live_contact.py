"""The live page re-simulates motions that jump, in Chromium: impacts, resting contact and
the user's resets, against their closed forms."""

from __future__ import annotations

import math

import chromium
import numpy as np
import pytest
import sympy.physics.mechanics as me

from multibody import Event, System
from multibody.contact.impact import inertial_frame
from multibody.demos import _ball_scene, _cradle_scene
from multibody.models.contact_models import bouncing_ball, derive_ball, newtons_cradle
from multibody.viz import Scene, Sphere, VisualizationError, VisualizationFrame
from multibody.viz.errors import VisualizationTypeError
from multibody.viz.live import LiveUnavailable, live_spec

API = "multibodyViewer"
G = 9.81


def _impact_times(h: float, e: float, until: float) -> list[float]:
    """A ball dropped from h: t1 = sqrt(2h/g), then flights of 2 e^k v1 / g."""
    v1 = math.sqrt(2 * G * h)
    times = [math.sqrt(2 * h / G)]
    k = 1
    while k < 60:                     # the times accumulate at t1 (1 + e) / (1 - e)
        t = times[-1] + 2 * e**k * v1 / G
        if t > until:
            return times
        times.append(t)
        k += 1
    return times


def _open(browser, path):
    watched = chromium.open_page(browser, path.as_uri(), width=1000, height=700)
    return watched


def _set(page, values: dict) -> dict:
    for name, value in list(values.items())[:-1]:
        page.evaluate(f"{API}.setParameter({name!r}, {value})")
    name, value = list(values.items())[-1]
    return page.evaluate(f"{API}.setParameter({name!r}, {value})")


_LOWEST = """(n) => {
  const v = window.multibodyViewer;
  let low = Infinity;
  for (let i = 0; i <= n; i++) low = Math.min(low, v.stateAt(v.start + v.duration * i / n)[1]);
  return low; }"""


@pytest.fixture(scope="module")
def ball_page(tmp_path_factory):
    path = tmp_path_factory.mktemp("live-contact") / "ball.html"
    _ball_scene(bouncing_ball(duration=4.0)).save_html(path, live=True, autoplay=False)
    return path


def test_the_restitution_and_friction_sliders_keep_to_their_laws():
    _, spec = live_spec(bouncing_ball(), None)
    ranges = {p["name"]: (p["min"], p["max"]) for p in spec["parameters"]}
    assert ranges["e"] == (0.05, 1.0) and ranges["mu"] == (0.0, 1.0)
    assert spec["hybrid"]["contacts"] == [{"name": "floor", "tangents": True,
                                           "restitution": 0, "friction": 3}]


@pytest.mark.parametrize("values", [{"e": 0.7}, {"e": 0.6, "z": 1.5}])
def test_the_live_ball_bounces_at_the_closed_form_times(browser, ball_page, values):
    watched = _open(browser, ball_page)
    page = watched.page
    result = _set(page, values)
    assert result["source"] == "browser", result
    e, h = values["e"], values.get("z", 1.0)
    found = page.evaluate(f"{API}.lastSimulation.events")
    impacts = [row["t"] for row in found if row["event"] == "impact"]
    t_rest = math.sqrt(2 * h / G) * (1 + e) / (1 - e)       # where the impacts accumulate
    expected = _impact_times(h, e, until=t_rest)
    n = len(impacts)
    assert n >= 10
    np.testing.assert_allclose(impacts, expected[:n], rtol=0, atol=1e-8)
    # resting from just before the accumulation point, on the floor from there on
    assert found[-1]["event"] == "rest" and t_rest - 1e-3 < found[-1]["t"] <= t_rest
    assert abs(page.evaluate(f"{API}.stateAt(3.99)")[1]) < 1e-9
    # the motion played never goes below the floor, between jumps or at them
    assert page.evaluate(_LOWEST, 20000) > -1e-9
    t1 = expected[0]
    before, after = page.evaluate(f"[{API}.stateAt({t1} - 1e-7), {API}.stateAt({t1})]")
    assert before[3] < 0 and after[3] == pytest.approx(-e * before[3], rel=1e-6)
    assert watched.console_errors == []


def test_a_restitution_outside_its_range_fails_naming_it(browser, ball_page):
    watched = _open(browser, ball_page)
    result = _set(watched.page, {"e": 1.5})
    assert not result["ok"]
    assert "the Impact 'floor' has restitution 1.5: e must be in [0, 1]" in result["message"]
    assert watched.page.evaluate(f"{API}.source()") == "python"      # the last that worked
    start = _set(watched.page, {"e": 0.5, "z": -0.1})
    assert "the contact 'floor' starts with its gap at -0.1" in start["message"]


def test_the_live_cradle_passes_the_speed_along(browser, tmp_path):
    cradle = newtons_cradle(duration=1.5)
    path = _cradle_scene(cradle).save_html(tmp_path / "cradle.html", live=True,
                                           autoplay=False)
    watched = _open(browser, path)
    page = watched.page
    angle = 0.3
    assert _set(page, {"theta1": angle})["source"] == "browser"
    found = page.evaluate(f"{API}.lastSimulation.events")
    first = [row for row in found if row["event"] == "impact"][:4]
    assert [row["contact"] for row in first] == ["P1-P2", "P2-P3", "P3-P4", "P4-P5"]
    t = first[0]["t"]
    assert all(row["t"] == t for row in first)
    # energy: ball 1 arrives at sqrt(2 g (1 - cos a) / l) rad/s; ball 5 leaves with it
    speed = math.sqrt(2 * G * (1 - math.cos(angle)) / 1.0)
    before, after = page.evaluate(f"[{API}.stateAt({t} - 1e-9), {API}.stateAt({t})]")
    assert abs(before[5]) == pytest.approx(speed, rel=1e-7)
    np.testing.assert_allclose(after[5:], [0, 0, 0, 0, before[5]], atol=1e-9)
    assert watched.console_errors == []


def _user_bounce_scene(e: float = 0.5):
    ball = derive_ball()
    sys = System(ball.kane, constants={ball.m: 1.0, ball.g: G},
                 initial_conditions={ball.z: 1.0}, times=np.linspace(0, 1.3, 131))
    scene = Scene(ball.N, ball.O, VisualizationFrame("ball", ball.N, ball.P, Sphere(0.05)),
                  system=sys)
    scene.events = [Event(ball.z, direction=-1, reset={ball.vz: -e * ball.vz},
                          name="bounce")]
    return ball, scene


def test_a_user_event_with_a_reset_runs_in_the_page(browser, tmp_path):
    ball, scene = _user_bounce_scene()
    # the scene's motion is the system's with its events: it bounces in Python too
    assert scene.states_trajectories[:, 1].min() > -1e-9
    path = scene.save_html(tmp_path / "bounce.html", live=True, autoplay=False)
    watched = _open(browser, path)
    assert _set(watched.page, {"z": 2.0})["source"] == "browser"
    found = watched.page.evaluate(f"{API}.lastSimulation.events")
    times = [row["t"] for row in found if row["event"] == "bounce"]
    expected = _impact_times(2.0, 0.5, until=1.3)
    np.testing.assert_allclose(times, expected, rtol=0, atol=1e-8)
    assert watched.page.evaluate(_LOWEST, 5000) > -1e-9
    assert watched.console_errors == []


def test_a_terminal_user_event_ends_the_page_run(browser, tmp_path):
    ball, scene = _user_bounce_scene()
    scene.events = [Event(ball.z - 0.5, direction=-1, terminal=True, name="half way")]
    # Python's run ends there, and the page's span with it
    assert scene.trajectory()[0][-1] == pytest.approx(math.sqrt(2 * 0.5 / G), abs=0.01)
    path = scene.save_html(tmp_path / "stop.html", live=True, autoplay=False)
    watched = _open(browser, path)
    assert _set(watched.page, {"z": 0.8})["source"] == "browser"
    found = watched.page.evaluate(f"{API}.lastSimulation.events")
    assert [row["event"] for row in found] == ["half way"]
    assert found[0]["t"] == pytest.approx(math.sqrt(2 * 0.3 / G), abs=1e-9)
    z_end = watched.page.evaluate(f"{API}.stateAt(0.3)[1]")
    assert z_end == pytest.approx(0.5, abs=1e-9)              # held where it stopped


def test_scene_events_are_checked():
    _, scene = _user_bounce_scene()
    with pytest.raises(VisualizationTypeError, match=r"events must be multibody\.Event objects, "
                                                    r"not 'bounce'"):
        scene.events = ["bounce"]
    ball, scene = _user_bounce_scene()
    scene.events = [Event(lambda x, t: x[1], direction=-1, reset={ball.vz: -ball.vz})]
    with pytest.raises(LiveUnavailable, match="is a Python function"):
        live_spec(scene.system, None, scene.events)
    with pytest.raises(VisualizationError):
        live_spec(scene.system, {"nothing": (0, 1)}, [])


# -- contact forces drawn -------------------------------------------------------------------

_ARROW_AT = f"(t) => {{ {API}.setTime(t); return {API}.arrows(); }}"


def _arrow(page, t):
    (arrow,) = page.evaluate(_ARROW_AT, t)
    return arrow


def test_impact_arrows_show_each_impulse_then_the_rest_force(browser, tmp_path):
    ball = bouncing_ball(restitution=0.5, duration=2.0)
    scene = _ball_scene(ball)
    scene.contact_forces = True
    path = scene.save_html(tmp_path / "arrows.html", autoplay=False)
    watched = _open(browser, path)
    page = watched.page
    times = _impact_times(1.0, 0.5, until=1.3)
    assert not _arrow(page, times[0] - 0.01)["visible"]               # before the first
    first, second = _arrow(page, times[0] + 1e-3), _arrow(page, times[1] + 1e-3)
    assert first["visible"] and first["kind"] == "impact"
    assert first["vector"][0] == 0 and first["vector"][1] == 0 and first["vector"][2] > 0
    z = page.evaluate(f"{API}.stateAt({times[0] + 1e-3})[1]")
    assert first["origin"][2] == pytest.approx(z, abs=1e-12)           # at the ball's point
    # Newton: each impulse (1 + e) m v_k, the next speed e v_k: their ratio is e
    assert second["vector"][2] / first["vector"][2] == pytest.approx(0.5, rel=1e-9)
    assert not _arrow(page, times[0] + 0.2)["visible"]                 # in flight: none
    rest = _arrow(page, 1.9)                                            # resting: m g, up
    assert rest["visible"] and rest["vector"][2] > 0
    # automatic scale: the largest of each is a quarter of the scene's size
    assert first["vector"][2] == pytest.approx(rest["vector"][2], rel=1e-9)
    assert watched.console_errors == []


def test_the_live_ball_draws_its_own_impulses(browser, tmp_path):
    scene = _ball_scene(bouncing_ball(duration=2.0))
    scene.contact_forces = 0.01                  # 1 cm per N s, and per N
    path = scene.save_html(tmp_path / "live-arrows.html", live=True, autoplay=False)
    watched = _open(browser, path)
    page = watched.page
    assert _set(page, {"e": 0.8, "m": 2.0})["source"] == "browser"
    t1 = math.sqrt(2 / G)
    impulse = (1 + 0.8) * 2.0 * math.sqrt(2 * G * 1.0)                 # (1 + e) m v1
    assert _arrow(page, t1 + 1e-3)["vector"][2] == pytest.approx(0.01 * impulse, rel=1e-7)
    assert watched.console_errors == []


def _block_scene(block):
    from multibody.viz import Box

    contact = block.contacts[0]
    N, O, P = inertial_frame(block.eom_method), contact.plane[0], contact.points[0]
    scene = Scene(N, O, VisualizationFrame("block", N, P.locatenew("C", 0.05 * N.y),
                                           Box(0.1, 0.1, 0.1)), system=block, up=N.y)
    scene.contact_forces = 0.01
    return scene


def test_the_sliding_block_plays_between_outputs_and_draws_coulomb(browser, tmp_path):
    from multibody.models.sliding_block import sliding_block

    block = sliding_block(mu=0.5, v0=2.0)
    scene = _block_scene(block)
    path = scene.save_html(tmp_path / "block.html", autoplay=False)
    watched = _open(browser, path)
    page = watched.page
    # Between the outputs the page's state is the motion's: checked against a run at
    # 2000 other times, the height within a tenth of the resting penetration mg/k
    dense = sliding_block(mu=0.5, v0=2.0)
    dense.times = np.linspace(0.0, float(block.times[-1]), 2001)
    truth = dense.integrate(method="Radau")
    shown = np.array(page.evaluate(
        f"(ts) => ts.map((t) => {API}.stateAt(t))", dense.times.tolist()))
    assert np.max(np.abs(shown[:, 1] - truth[:, 1])) < 0.1 * 9.81 / 1e5
    assert np.max(np.abs(shown[:, 0] - truth[:, 0])) < 1e-5
    # the arrow: Coulomb's mu F_n against the slip, at the contact point (on the floor)
    t = 0.2
    arrow = _arrow(page, t)
    v = float(np.interp(t, dense.times, truth[:, 2]))
    fx, fy = arrow["vector"][0] / 0.01, arrow["vector"][1] / 0.01
    assert fy == pytest.approx(9.81, rel=1e-3)
    assert -fx / fy == pytest.approx(0.5 * v / math.hypot(v, 1e-3), rel=1e-4)
    assert abs(arrow["origin"][1]) < 2e-4
    assert watched.console_errors == []


def test_contact_forces_are_checked(tmp_path):
    _, scene = _user_bounce_scene()
    for bad in (-1.0, "big", math.nan):
        with pytest.raises(VisualizationError, match="contact_forces must be True"):
            scene.contact_forces = bad
    scene.contact_forces = True
    with pytest.raises(VisualizationError, match="the scene's system has no contacts"):
        scene.to_html()
    ball = bouncing_ball(duration=1.0)
    M, Q = me.ReferenceFrame("M"), me.Point("Q")
    away = Scene(M, Q, VisualizationFrame("dot", M, Q, Sphere(0.1)), system=ball)
    away.contact_forces = True
    with pytest.raises(VisualizationError, match=r"the contact 'floor'.*relative to the "
                                                 r"scene's origin Q"):
        away.to_html()


def test_the_live_rimless_wheel_walks_as_python_and_mcgeer(browser, tmp_path):
    from multibody.models.contact_models import rimless_wheel, rimless_wheel_steady_speed

    wheel = rimless_wheel()
    x, y, _ = wheel.coordinates
    N, O = me.ReferenceFrame("N"), me.Point("O")
    scene = Scene(N, O, VisualizationFrame("hub", N, O.locatenew("H", x * N.x + y * N.y),
                                           Sphere(0.1)), system=wheel)
    path = scene.save_html(tmp_path / "wheel.html", live=True, autoplay=False)
    watched = _open(browser, path)
    page = watched.page
    assert _set(page, {"I": 0.05})["source"] == "browser"
    found = page.evaluate(f"{API}.lastSimulation.events")
    rests = [row["t"] for row in found if row["event"] == "rest" and row["t"] > 0]
    # the C engine's run with the same inertia: the same foot strikes
    wheel.constants["I"] = 0.05
    wheel.integrate()
    events = wheel.results.events
    expected = events[(events.event == "rest") & (events.t > 0)].t.to_numpy()
    assert len(rests) == len(expected) >= 10
    np.testing.assert_allclose(rests, expected, rtol=0, atol=1e-7)
    after = page.evaluate(f"{API}.stateAt({rests[-1]})[5]")
    assert after == pytest.approx(rimless_wheel_steady_speed(8, 0.1, inertia=0.05), abs=1e-3)
    assert watched.console_errors == []


def test_the_live_sliding_block_stops_at_the_closed_form_distance(browser, tmp_path):
    from multibody.models.sliding_block import regularized_distance, sliding_block

    scene = _block_scene(sliding_block(mu=0.5, v0=2.0))
    path = scene.save_html(tmp_path / "block-live.html", live=True, autoplay=False)
    watched = _open(browser, path)
    page = watched.page
    assert _set(page, {"mu": 0.4})["source"] == "browser"
    end = page.evaluate(f"{API}.stateAt({API}.start + {API}.duration)")
    assert end[0] == pytest.approx(regularized_distance(2.0, 0.4, 9.81, 1e-3), abs=1e-6)
    # on the floor all along: within twice the resting penetration mg/k, never through it
    heights = page.evaluate(f"(n) => Array.from({{length: n + 1}}, (_, i) => "
                            f"{API}.stateAt({API}.start + {API}.duration * i / n)[1])", 4000)
    assert min(heights) > -2 * 9.81 / 1e5 and max(heights) < 1e-9
    arrow = _arrow(page, 0.1)                                  # sliding: Coulomb, 0.4 m g
    assert -arrow["vector"][0] / arrow["vector"][1] == pytest.approx(0.4, rel=1e-5)
    assert watched.console_errors == []


@pytest.fixture(scope="module")
def sideways_page(tmp_path_factory):
    path = tmp_path_factory.mktemp("live-sideways") / "ball.html"
    system = bouncing_ball(height=0.5, restitution=0.5, vx0=1.0, duration=3.0)
    _ball_scene(system).save_html(path, live=True, autoplay=False)
    return path


@pytest.mark.parametrize("worker", [True, False])
def test_the_live_ball_moving_sideways_bounces_on_the_floor_at_the_closed_form_times(
        browser, sideways_page, worker):
    # Moving sideways, a step after an impact could be longer than a small bounce: the
    # page keeps its steps below a quarter of the flight, as integrate() does.
    watched = chromium.open_page(browser, sideways_page.as_uri(), 900, 600, worker=worker)
    page = watched.page
    result = _set(page, {"v_x": 1.5})
    assert result["source"] == "browser", result
    info = page.evaluate(f"{API}.lastSimulation")
    assert info["engine"] == ("worker" if worker else "main thread")
    assert info["method"] == "DOP853"
    found = info["events"]
    impacts = [row["t"] for row in found if row["event"] == "impact"]
    v1, t1 = math.sqrt(2 * G * 0.5), math.sqrt(2 * 0.5 / G)
    expected = t1 + np.concatenate(([0.0], np.cumsum(2 * v1 * 0.5 ** np.arange(1, 40) / G)))
    assert len(impacts) >= 10 and found[-1]["event"] == "rest"
    np.testing.assert_allclose(impacts, expected[:len(impacts)], rtol=0, atol=1e-8)
    assert page.evaluate(_LOWEST, 20000) > -1e-9               # never below the floor
    xs = page.evaluate("(n) => Array.from({length: n + 1}, (_, i) => "
                       f"{API}.stateAt(3 * i / n)[0])", 300)
    np.testing.assert_allclose(xs, 1.5 * np.linspace(0, 3, 301), atol=1e-8)
    assert watched.console_errors == []


def test_a_live_ball_sliding_on_the_floor_stops_where_coulomb_says(browser, tmp_path):
    # x = v0 t - mu g t²/2 until it stops at v0²/(2 mu g), at t = v0/(mu g); it sticks at
    # the stick speed's deceleration time before (tests/contact/test_held_friction.py).
    v0, mu = 2.0, 0.3
    system = bouncing_ball(height=0.0, friction=0.5, vx0=v0, duration=1.0)
    path = tmp_path / "slide.html"
    _ball_scene(system).save_html(path, live=True, autoplay=False)
    watched = chromium.open_page(browser, path.as_uri(), 900, 600)
    page = watched.page
    result = _set(page, {"mu": mu})
    assert result["source"] == "browser", result
    found = page.evaluate(f"{API}.lastSimulation.events")
    stop = v0 / (mu * G)
    assert [row["event"] for row in found] == ["rest", "stick"]
    assert found[1]["t"] == pytest.approx(stop - (100 * 1e-9 + 1e-12) / (mu * G), abs=1e-9)
    t = np.linspace(0.0, 1.0, 101)
    states = np.array(page.evaluate("(ts) => ts.map((t) => "
                                    f"{API}.stateAt(t))", t.tolist()))
    sliding = t < stop
    np.testing.assert_allclose(states[:, 0], np.where(sliding, v0 * t - 0.5 * mu * G * t**2,
                                                      v0**2 / (2 * mu * G)), atol=1e-8)
    np.testing.assert_allclose(states[:, 2], np.where(sliding, v0 - mu * G * t, 0.0), atol=1e-8)
    assert abs(states[-1, 2]) < 1e-12 and np.all(np.abs(states[:, 1]) < 1e-9)
    assert watched.console_errors == []


def test_a_constrained_system_with_a_reset_stays_on_the_python_result():
    # The page solves the constraints at a run's start only, not after each jump.
    from multibody.models import four_bar

    sys = four_bar(duration=1.0)
    q = sys.coordinates[0]
    u = sys.speeds[0]
    with pytest.raises(LiveUnavailable, match="constraints at the start only"):
        live_spec(sys, None, [Event(q - 1.0, reset={u: -u}, name="stop")])
    live_spec(sys, None)                                  # without the event it is live
