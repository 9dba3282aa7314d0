"""Debian's Chromium driven by Playwright: how the viz tests (and the docs' screenshots) open pages.

The launcher is the package's own (:mod:`multibody.viz.browser`, which
``Scene.save_video`` uses); ``playwright install`` (its own browser download)
is not used: the browser is the system's ``/usr/bin/chromium`` (``apt-get
install chromium``; ``scripts/install-system-deps.sh`` does it), or
``$MULTIBODY_CHROMIUM``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from multibody.viz.browser import CHROMIUM, FLAGS, chromium_path, launched  # noqa: F401


def available() -> bool:
    """Whether the browser is installed."""
    return chromium_path() is not None


@dataclass
class Watched:
    """A page with what it logged and requested."""

    page: object
    console: list = field(default_factory=list)     # (type, text)
    errors: list = field(default_factory=list)      # uncaught exceptions
    requests: list = field(default_factory=list)    # URLs
    failed: list = field(default_factory=list)      # URLs that failed
    frame: object = None                             # where the viewer is

    @property
    def console_errors(self) -> list:
        return [text for kind, text in self.console if kind == "error"] + self.errors


def open_page(browser, url: str, width: int = 1000, height: int = 700,
              wait_for: str | None = "window.multibodyViewer !== undefined",
              in_iframe: bool = False, worker: bool = True) -> Watched:
    """Open ``url`` in a new page, recording console messages and requests.

    Waits until ``wait_for`` is true in the page, or with ``in_iframe`` in its
    first ``<iframe>``, which is then ``watched.frame``. ``worker=False``: the
    live page runs its simulations without a Web Worker (its fallback).
    """
    page = browser.new_page(viewport={"width": width, "height": height})
    if not worker:
        page.add_init_script("window.multibodyNoWorker = true;")
    watched = Watched(page)
    page.on("console", lambda message: watched.console.append((message.type, message.text)))
    page.on("pageerror", lambda error: watched.errors.append(str(error)))
    page.on("request", lambda request: watched.requests.append(request.url))
    page.on("requestfailed", lambda request: watched.failed.append(request.url))
    page.goto(url)
    watched.frame = page.main_frame
    if in_iframe:
        watched.frame = page.wait_for_selector("iframe").content_frame()
    if wait_for:
        watched.frame.wait_for_function(wait_for, timeout=20000)
    return watched
