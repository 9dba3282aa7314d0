"""The live page re-simulates motions that jump, in Chromium: impacts, resting contact and
the user's resets, against their closed forms."""

from __future__ import annotations

import math

import chromium
import numpy as np
import pytest

from multibody import Event, System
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
    with pytest.raises(VisualizationTypeError, match="events must be multibody.Event objects, "
                                                    "not 'bounce'"):
        scene.events = ["bounce"]
    ball, scene = _user_bounce_scene()
    scene.events = [Event(lambda x, t: x[1], direction=-1, reset={ball.vz: -ball.vz})]
    with pytest.raises(LiveUnavailable, match="is a Python function"):
        live_spec(scene.system, None, scene.events)
    with pytest.raises(VisualizationError):
        live_spec(scene.system, {"nothing": (0, 1)}, [])
