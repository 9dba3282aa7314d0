"""A bouncing ball's page in Chromium: between its frames the ball never goes through the floor."""

from __future__ import annotations

import chromium
import numpy as np

from multibody.demos import _ball_scene
from multibody.models.contact_models import bouncing_ball

_LOWEST = """() => {
  const v = window.multibodyViewer; v.pause();
  let low = Infinity;
  for (let i = 0; i <= 4000; i++) {
    v.setTime(v.start + v.duration * i / 4000);
    low = Math.min(low, v.matrix('ball')[14]);       // the centre's height
  }
  return low; }"""


def test_the_ball_touches_the_floor_and_never_goes_below(browser, tmp_path):
    # Outputs every 0.07 s straddle every impact; the page has frames on both sides of each.
    ball = bouncing_ball(height=1.0, restitution=0.7, duration=4.0)
    ball.times = np.arange(0.0, 4.0, 0.07)
    path = _ball_scene(ball).save_html(tmp_path / "ball.html")
    watched = chromium.open_page(browser, path.as_uri())
    low = watched.frame.evaluate(_LOWEST)
    radius = 0.05                                        # _ball_scene's
    assert abs(low - radius) < 1e-9                      # on the floor, not through it
    assert not watched.console_errors
