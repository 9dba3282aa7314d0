"""Video of a scene: the viewer page itself, frame by frame, in headless Chromium.

:func:`save_video` (``Scene.save_video``) opens the scene's page in a headless
Chromium (:mod:`multibody.viz.browser`) at the video's size, with the
controls and the plot hidden, and for every frame calls the page's
deterministic ``multibodyViewer.renderAt(t)`` and takes a screenshot: the
video shows exactly what the page shows at those times, whatever the
machine's speed (a screen recording would drop frames). The frames go to
ffmpeg (the one inside the ``imageio-ffmpeg`` wheel) as H.264 for ``.mp4``,
or to Pillow for ``.gif``.

Needs the ``video`` extra (``pip install 'multibody[video]'``: Playwright,
imageio-ffmpeg) and a Chromium (``apt-get install chromium``); without them
:class:`VideoUnavailable` says what to install.
"""

from __future__ import annotations

import io
import itertools
import math
import tempfile
from concurrent.futures import ThreadPoolExecutor
from os import PathLike
from pathlib import Path

from ..atomic import atomic_path
from .browser import INSTALL_HINT, BrowserUnavailable, launched
from .checked import positive
from .errors import VisualizationError

__all__ = ["VideoUnavailable", "save_video", "frame_times", "gif_durations", "GIF_MAX_FPS"]


class VideoUnavailable(RuntimeError):
    """A video cannot be written here: a package or the browser is missing (the message says).

    Examples
    --------
    >>> try:                                   # scene as in multibody.viz.Scene
    ...     scene.save_video('motion.mp4')     # doctest: +SKIP
    ... except VideoUnavailable as missing:
    ...     print(missing)                     # what to install
    """


def frame_times(start: float, end: float, fps: float, speed: float) -> list[float]:
    """The simulation times of the frames: ``fps`` frames per second of video, ``speed``
    seconds of simulation per second of video, from ``start`` to ``end`` (included when it
    falls on a frame).

    Examples
    --------
    >>> frame_times(0.0, 1.0, 4, 1.0)
    [0.0, 0.25, 0.5, 0.75, 1.0]
    >>> len(frame_times(0.0, 20.0, 30, 1.0)), len(frame_times(0.0, 20.0, 30, 2.0))
    (601, 301)
    """
    step = speed / fps
    count = math.floor((end - start) / step + 1e-9) + 1
    return [start + i * step for i in range(count)]


def save_video(scene, path: str | PathLike, fps: float = 30, speed: float = 1.0,
               size: tuple[int, int] = (1280, 720), **page_options) -> Path:
    """Write the scene's animation to an MP4 (H.264) or GIF file.

    Parameters
    ----------
    scene : multibody.viz.Scene
    path : path-like
        Ending in ``.mp4`` or ``.gif``.
    fps : float, default 30
        Frames per second of video.
    speed : float, default 1.0
        Seconds of simulation per second of video (0.5 is slow motion).
    size : (int, int), default (1280, 720)
        Width and height in pixels (even numbers for MP4).
    **page_options
        As for :meth:`Scene.to_html` (``axes_arrow_length``, ``trails``,
        ``view``, ...).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    VisualizationError
        For a bad path, fps, speed or size.
    VideoUnavailable
        Without Playwright, a Chromium or (for MP4) imageio-ffmpeg.
    """
    path = Path(path)
    kind = path.suffix.lower()
    if kind not in (".mp4", ".gif"):
        raise VisualizationError(f"save_video writes .mp4 or .gif files, not {path.name!r}")
    fps = positive(fps, "fps")
    speed = positive(speed, "speed")
    try:
        width, height = (int(v) for v in size)
        if (width, height) != tuple(size) or width <= 0 or height <= 0:
            raise ValueError
    except (TypeError, ValueError):
        raise VisualizationError(f"size must be (width, height) in whole pixels, not "
                                 f"{size!r}") from None
    if kind == ".mp4" and (width % 2 or height % 2):
        raise VisualizationError(f"an H.264 video needs an even width and height, not {size!r}")
    if {"autoplay", "live"} & set(page_options):
        raise VisualizationError("save_video draws the page at each frame's time: autoplay "
                                 "and live do not apply")
    if kind == ".gif" and fps > GIF_MAX_FPS:
        raise VisualizationError(
            f"a GIF cannot play {fps:g} frames per second: its frame delays are whole "
            f"hundredths of a second and browsers slow down delays under 20 ms; use fps <= "
            f"{GIF_MAX_FPS} for .gif, or write an .mp4")
    html = scene.to_html(autoplay=False, **page_options)     # its errors before any file
    from PIL import Image

    gif_frames: list = []

    def capture(folder: str) -> None:
        page_path = Path(folder) / "scene.html"
        page_path.write_text(html, encoding="utf-8")
        try:
            with launched() as browser:
                page = browser.new_page(viewport={"width": width, "height": height})
                page.goto(page_path.as_uri())
                page.wait_for_function("window.multibodyViewer !== undefined", timeout=30000)
                failure = page.evaluate("document.getElementById('mb-error').textContent")
                if failure:
                    raise VisualizationError(f"the page failed: {failure}")
                page.evaluate("multibodyViewer.videoMode(true)")
                start = page.evaluate("multibodyViewer.start")
                end = start + page.evaluate("multibodyViewer.duration")
                for t in frame_times(start, end, fps, speed):
                    page.evaluate(f"multibodyViewer.renderAt({t!r})")
                    shot = page.screenshot(type="jpeg", quality=95) if writer else \
                        page.screenshot(type="png")
                    image = Image.open(io.BytesIO(shot)).convert("RGB")
                    if image.size != (width, height):
                        image = image.resize((width, height))
                    if writer is not None:
                        writer.send(image.tobytes())
                    else:
                        # Image.NONE: Pillow before 9.1 has no Image.Dither.NONE
                        gif_frames.append(image.quantize(
                            colors=256, dither=Image.NONE))  # type: ignore[attr-defined]
        except BrowserUnavailable as error:
            raise VideoUnavailable(f"save_video: {error}") from None

    # Written to a new file beside the target (mkstemp's random name, made exclusively: a
    # symlink planted at a name used before is never followed) and moved onto it when
    # complete: a failure leaves an existing video as it was, and removes the new file.
    with atomic_path(path) as partial:
        writer = _mp4_writer(partial, width, height, fps) if kind == ".mp4" else None
        try:
            # In a thread of its own: Playwright's synchronous API refuses to run where
            # an asyncio loop runs (a notebook's kernel, or another Playwright).
            with tempfile.TemporaryDirectory() as folder, \
                    ThreadPoolExecutor(max_workers=1) as pool:
                pool.submit(capture, folder).result()
            if writer is not None:
                writer.close()
                writer = None
            else:
                gif_frames[0].save(partial, format="GIF", save_all=True,
                                   append_images=gif_frames[1:],
                                   duration=gif_durations(len(gif_frames), fps), loop=0)
        finally:
            if writer is not None:
                writer.close()
    return path


#: GIF frame delays are whole hundredths of a second, and browsers play a delay
#: under 20 ms as 100 ms: 50 frames per second at most.
GIF_MAX_FPS = 50


def gif_durations(count: int, fps: float) -> list[int]:
    """Each GIF frame's delay in ms (multiples of 10) so that frame ``i`` shows at ``i / fps``
    seconds to within 10 ms, however long the video.

    Examples
    --------
    >>> gif_durations(7, 30)
    [30, 40, 30, 30, 40, 30, 30]
    >>> sum(gif_durations(61, 30)), sum(gif_durations(51, 25))
    (2030, 2040)
    """
    starts = [round(i * 100 / fps) * 10 for i in range(count + 1)]
    return [b - a for a, b in itertools.pairwise(starts)]


def _mp4_writer(path: Path, width: int, height: int, fps: float):
    try:
        import imageio_ffmpeg
    except ImportError:
        raise VideoUnavailable(f"save_video needs imageio-ffmpeg for MP4 (it carries ffmpeg): "
                               f"{INSTALL_HINT}; or write a .gif") from None
    writer = imageio_ffmpeg.write_frames(
        str(path), (width, height), fps=fps, codec="libx264", pix_fmt_in="rgb24",
        pix_fmt_out="yuv420p", quality=8, macro_block_size=2, ffmpeg_log_level="error")
    writer.send(None)               # start ffmpeg
    return writer
