"""``multibody demo contact``: the bouncing ball's figure and pages, and its page's frames."""

import base64
import html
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
