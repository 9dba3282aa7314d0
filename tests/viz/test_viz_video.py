"""Scene.save_video: MP4 (decoded back with ffmpeg) and GIF, from the page's renderAt(t)."""

from __future__ import annotations

import itertools
import sys

import numpy as np
import pytest
import sympy.physics.mechanics as me
from helpers import require

from multibody.viz import Scene, VideoUnavailable, VisualizationError
from multibody.viz.shapes import Cube, Sphere
from multibody.viz.video import frame_times
from multibody.viz.visualization_frame import VisualizationFrame


def _swing():
    q = me.dynamicsymbols("q")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (q, N.z))
    O = me.Point("O")
    times = np.linspace(0, 2, 41)
    return Scene(N, O, VisualizationFrame("bob", A, O.locatenew("P", -A.y), Sphere(0.15)),
                 VisualizationFrame("pivot", N, O, Cube(0.1)), times=times, states_symbols=[q],
                 states_trajectories=np.sin(3 * times)[:, None], name="swing")


def _frames(path):
    imageio_ffmpeg = require("imageio_ffmpeg")
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    width, height = meta["size"]
    return meta, [np.frombuffer(f, np.uint8).reshape(height, width, 3) for f in reader]


def test_mp4_has_every_frame_and_they_move(browser, tmp_path):
    require("imageio_ffmpeg")
    path = _swing().save_video(tmp_path / "swing.mp4", fps=10, size=(320, 240))
    meta, frames = _frames(path)
    assert meta["fps"] == 10 and tuple(meta["size"]) == (320, 240)
    assert meta["codec"] == "h264"
    assert len(frames) == len(frame_times(0.0, 2.0, 10, 1.0)) == 21
    changes = [np.abs(a.astype(int) - b).mean() for a, b in itertools.pairwise(frames)]
    assert min(changes) > 0.05, "a frame repeats the one before"       # the bob and the clock
    # the page drawn, not a blank canvas: the lit purple-free scene is not one colour
    assert frames[5].std() > 5
    # slow motion: twice the frames for the same span
    slow = _swing().save_video(tmp_path / "slow.mp4", fps=10, speed=0.5, size=(160, 120))
    assert len(_frames(slow)[1]) == 41


def test_gif(browser, tmp_path):
    from PIL import Image

    path = _swing().save_video(tmp_path / "swing.gif", fps=5, size=(200, 150))
    with Image.open(path) as image:
        assert image.n_frames == 11 and image.size == (200, 150)
        image.seek(0)
        first = np.array(image.convert("RGB"), dtype=int)
        image.seek(5)
        assert np.abs(np.array(image.convert("RGB"), dtype=int) - first).mean() > 0.05


def test_gif_plays_at_its_fps(browser, tmp_path):
    """Frame i shows at i / fps to within 10 ms (GIF delays are hundredths of a second)."""
    from PIL import Image

    path = _swing().save_video(tmp_path / "swing.gif", fps=30, size=(80, 60))
    with Image.open(path) as image:
        delays = []
        for i in range(image.n_frames):
            image.seek(i)
            delays.append(image.info["duration"])
    assert len(delays) == 61 and min(delays) >= 20
    starts = np.concatenate([[0], np.cumsum(delays)])
    assert np.abs(starts - 1000 * np.arange(62) / 30).max() <= 10


def test_a_failed_video_leaves_an_existing_file_as_it_was(tmp_path, monkeypatch):
    from contextlib import contextmanager

    from multibody.viz import video

    require("imageio_ffmpeg")
    scene = _swing()
    for name in ("old.mp4", "old.gif"):
        target = tmp_path / name
        target.write_bytes(b"the user's video")
        with pytest.raises(VisualizationError, match="view"):     # the page's own check
            scene.save_video(target, view="nosuchview")

        @contextmanager
        def broken():
            raise VisualizationError("the browser went away")
            yield
        monkeypatch.setattr(video, "launched", broken)            # fails part-way
        with pytest.raises(VisualizationError, match="went away"):
            scene.save_video(target, size=(80, 60))
        monkeypatch.undo()
        assert target.read_bytes() == b"the user's video"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.gif", "old.mp4"]


def test_bad_arguments_are_errors_before_any_work(tmp_path):
    scene = _swing()
    with pytest.raises(VisualizationError, match=r"\.mp4 or \.gif"):
        scene.save_video(tmp_path / "a.avi")
    with pytest.raises(VisualizationError, match="even width and height"):
        scene.save_video(tmp_path / "a.mp4", size=(321, 240))
    for bad in (0, -1, float("nan"), "30"):
        with pytest.raises(VisualizationError, match="fps must be a positive number"):
            scene.save_video(tmp_path / "a.mp4", fps=bad)
    with pytest.raises(VisualizationError, match="size must be"):
        scene.save_video(tmp_path / "a.mp4", size=(320.5, 240))
    with pytest.raises(VisualizationError, match="a GIF cannot play 60 frames per second"):
        scene.save_video(tmp_path / "a.gif", fps=60)
    assert not list(tmp_path.iterdir())


def test_without_playwright_or_ffmpeg_the_error_says_what_to_install(tmp_path, monkeypatch):
    scene = _swing()
    monkeypatch.setitem(sys.modules, "playwright.sync_api", None)     # import fails
    with pytest.raises(VideoUnavailable, match=r"pip install 'multibody\[video\]'.*chromium"):
        scene.save_video(tmp_path / "a.gif")
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    with pytest.raises(VideoUnavailable, match="imageio-ffmpeg"):
        scene.save_video(tmp_path / "a.mp4")
    assert not (tmp_path / "a.mp4").exists()


def test_demo_writes_the_video_or_says_how_to_get_it(tmp_path, monkeypatch, capsys, browser):
    from multibody import cli
    from multibody.viz import video

    # without a browser: one line, and everything else is written
    def unavailable(*args, **kwargs):
        raise VideoUnavailable("save_video: no headless browser: Playwright is not installed. "
                               "pip install 'multibody[video]' ...")

    monkeypatch.setattr(video, "save_video", unavailable)
    assert cli.main(["demo", "--out", str(tmp_path / "a")]) == 0
    out = capsys.readouterr().out
    lines = [line for line in out.splitlines() if "animation.mp4" in line]
    assert lines == [("  no animation.mp4: save_video: no headless browser: Playwright is not "
                     "installed. pip install 'multibody[video]' ...")]
    assert (tmp_path / "a" / "animation.html").is_file()
    monkeypatch.undo()

    # with one (every 25th frame only, to keep the test short): animation.mp4
    require("imageio_ffmpeg")
    monkeypatch.setattr(video, "frame_times",
                        lambda *args: frame_times(*args)[::25])
    assert cli.main(["demo", "--out", str(tmp_path / "b")]) == 0
    assert f"wrote {tmp_path / 'b' / 'animation.mp4'}" in capsys.readouterr().out
    meta, frames = _frames(tmp_path / "b" / "animation.mp4")
    assert tuple(meta["size"]) == (1280, 720) and len(frames) == 25
    assert cli.main(["demo", "--no-video", "--out", str(tmp_path / "c")]) == 0
    assert not (tmp_path / "c" / "animation.mp4").exists()


@pytest.mark.parametrize("kind", [".mp4", ".gif"])
def test_a_symlink_planted_at_a_partial_name_is_not_followed(browser, tmp_path, monkeypatch,
                                                             kind):
    """In a shared folder another user links the names a video is written under to our file."""
    import itertools
    import tempfile

    if kind == ".mp4":
        require("imageio_ffmpeg")
    victim = tmp_path / "home" / "thesis.txt"
    victim.parent.mkdir()
    victim.write_text("the victim's file")
    shared = tmp_path / "shared"
    shared.mkdir()
    # The name used before, and the names mkstemp would try first (made known here).
    guesses = [f"guess{i}" for i in range(4)]
    monkeypatch.setattr(tempfile, "_get_candidate_names",
                        lambda: itertools.chain(guesses, tempfile._RandomNameSequence()))
    planted = [shared / f".swing.partial{kind}"] + [shared / f".swing.{g}{kind}"
                                                    for g in guesses[:3]]
    for link in planted:
        link.symlink_to(victim)
    path = _swing().save_video(shared / f"swing{kind}", fps=5, size=(80, 60))
    assert victim.read_bytes() == b"the victim's file"
    assert all(link.is_symlink() for link in planted)
    assert sorted(p.name for p in shared.iterdir()) == sorted([path.name] +
                                                              [p.name for p in planted])
    assert path.stat().st_size > 1000 and not path.is_symlink()
