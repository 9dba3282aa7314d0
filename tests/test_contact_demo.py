"""``multibody demo contact``: the bouncing ball's figure and pages, and its page's frames."""

import base64
import html
import itertools
import json
import re

import numpy as np
import pytest

from multibody.cli import main
from multibody.demos import ball_impact_times


def _page_data(path):
    found = re.search(r'<script type="application/json" id="mb-data">(.*?)</script>',
                      path.read_text(), re.S)
    assert found, path
    return json.loads(html.unescape(found.group(1)))


def _frames(data):
    times = np.frombuffer(base64.b64decode(data["times"]), dtype="<f8")
    states = np.frombuffer(base64.b64decode(data["states"]), dtype="<f8")
    return times, states.reshape(len(times), data["nStates"])


def test_demo_contact_writes_the_figure_and_pages(tmp_path, capsys):
    assert main(["demo", "contact", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert "bouncing ball" in printed and "Newton's cradle" in printed
    for name in ("contact.png", "bouncing_ball.html", "newtons_cradle.html"):
        assert (tmp_path / name).stat().st_size > 0, name
    data = _page_data(tmp_path / "bouncing_ball.html")
    times, states = _frames(data)
    z = states[:, data["stateNames"].index("z")]
    assert z.min() >= -1e-9                     # the ball never below the floor
    assert len(times) > 301                     # the impacts' times among the frames


def test_ball_impact_times_closed_form():
    # h = g/2: t1 = 1, v1 = g, then flights of 2 e^n
    assert ball_impact_times(9.81 / 2, 0.5, 9.81, 4) == pytest.approx([1.0, 2.0, 2.5, 2.75])


def _page_spline(times, values):
    """The page's interpolation (codegen/dopri.js SplineTrajectory): scipy's not-a-knot
    spline through each run of frames, a new one where a time repeats (a jump)."""
    from scipy.interpolate import CubicSpline, make_interp_spline

    starts = np.concatenate([[0], np.flatnonzero(np.diff(times) == 0) + 1, [len(times)]])
    pieces = []
    for a, b in itertools.pairwise(starts):
        t, x = times[a:b], values[a:b]
        if len(t) == 1:
            continue
        spline = (make_interp_spline(t, x, k=min(len(t) - 1, 2)) if len(t) < 4
                  else CubicSpline(t, x))
        pieces.append((t[0], t[-1], spline))
    return pieces


def test_ball_page_frames_take_the_impacts_between_outputs():
    # Outputs every 0.07 s straddle every impact: without the jumps' frames the page's
    # spline would cut through the floor (and the frames would miss the impacts).
    from multibody.demos import _ball_scene
    from multibody.models.contact_models import bouncing_ball

    ball = bouncing_ball(height=1.0, restitution=0.7, duration=4.0)
    ball.times = np.arange(0.0, 4.0, 0.07)
    scene = _ball_scene(ball)
    data = scene.page_data()
    times, states = _frames(data)
    z = states[:, data["stateNames"].index("z")]
    impacts = ball.results.events
    impacts = impacts[impacts["event"] == "impact"]["t"].to_numpy()
    assert len(impacts) > 10
    assert not np.isin(impacts, ball.times).any()          # no output at an impact
    assert z.min() >= -1e-9
    for t in impacts:                                       # before and after, on the floor
        (at,) = np.flatnonzero(times == t)[:1]
        assert np.sum(times == t) == 2 and abs(z[at]) < 1e-9
        assert states[at, 3] < 0 < states[at + 1, 3]        # falling, then rising
    # Between the frames: each flight is a parabola, which the page's spline draws exactly.
    for t0, t1, spline in _page_spline(times, z):
        fine = np.linspace(t0, t1, 50)
        assert spline(fine).min() >= -1e-9, (t0, t1)
    # Without the jumps, the same outputs' spline goes through the floor.
    plain = _page_spline(ball.times, ball.results["z"])
    assert min(s(np.linspace(a, b, 2000)).min() for a, b, s in plain) < -1e-4
    # The same motion given as trajectories has no jumps: its frames are its times.
    given = type(scene)(scene.reference_frame, scene.origin, *scene.visualization_frames,
                        times=ball.times, states_symbols=ball.states,
                        states_trajectories=ball.results.states, constants=ball.constants)
    assert np.array_equal(_frames(given.page_data())[0], ball.times)
