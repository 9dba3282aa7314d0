"""A headless Chromium driven by Playwright: how :meth:`Scene.save_video` (and the tests) open
pages.

The browser is Debian's ``/usr/bin/chromium`` (``apt-get install chromium``),
or ``$MULTIBODY_CHROMIUM``; without either, Playwright's own Chromium if
``playwright install chromium`` was run. Software WebGL (SwiftShader) gives a
real WebGL canvas with no GPU and no display.

Examples
--------
>>> isinstance(chromium_path(), (str, type(None)))
True
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path

__all__ = ["BrowserUnavailable", "CHROMIUM", "FLAGS", "chromium_path", "launched"]

#: Where the system's Chromium is looked for.
CHROMIUM = os.environ.get("MULTIBODY_CHROMIUM", "/usr/bin/chromium")
#: Headless, offline, software WebGL.
FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
]

INSTALL_HINT = ("pip install 'multibody[video]' (Playwright and imageio-ffmpeg) and a Chromium: "
                "apt-get install chromium, or set MULTIBODY_CHROMIUM to one")


class BrowserUnavailable(RuntimeError):
    """No headless browser can be started; the message says what to install."""


def chromium_path() -> str | None:
    """The system Chromium if it is there (else None: Playwright's own is tried)."""
    path = Path(CHROMIUM)
    return str(path) if path.is_file() and os.access(path, os.X_OK) else None


@contextmanager
def launched():
    """A headless Chromium (a Playwright ``Browser``) for the duration of the block.

    Raises
    ------
    BrowserUnavailable
        Without Playwright, or when no Chromium starts.
    """
    try:
        from playwright.sync_api import Error, sync_playwright
    except ImportError:
        raise BrowserUnavailable(f"no headless browser: Playwright is not installed. "
                                 f"{INSTALL_HINT}") from None
    with sync_playwright() as playwright:
        try:
            browser = playwright.chromium.launch(executable_path=chromium_path(), args=FLAGS,
                                                 headless=True)
        except Error as error:
            first = str(error).strip().splitlines()[0] if str(error).strip() else repr(error)
            raise BrowserUnavailable(f"no headless browser could be started ({first}). "
                                     f"{INSTALL_HINT}") from None
        try:
            yield browser
        finally:
            browser.close()
