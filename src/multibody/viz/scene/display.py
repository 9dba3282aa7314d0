"""Where a scene's page is shown: the web browser (a file opened), or a notebook cell (an
``<iframe srcdoc>``, :func:`multibody.viz.page.iframe`).

Examples
--------
>>> new_page_path('My scene!').endswith('.html')
True
>>> iframe_size(None, 400), iframe_size((640, 480), 400)
((None, 400), (640, 480))
"""

from __future__ import annotations

import os
import sys
import tempfile
import webbrowser
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..errors import VisualizationError

__all__ = ["new_page_path", "open_in_browser", "show_in_notebook", "iframe_size"]


def new_page_path(name: str) -> str:
    """A new, empty ``.html`` file in the temporary directory, named after the scene."""
    handle, path = tempfile.mkstemp(prefix=f"{_slug(name)}-", suffix=".html")
    os.close(handle)
    return path


def open_in_browser(path: Path) -> None:
    """Open the page ``path`` in the web browser, or print where it is when none opens."""
    opened = False
    try:
        opened = webbrowser.open(path.as_uri())
    except webbrowser.Error:
        opened = False
    if not opened:
        print(f"No web browser could be opened; the animation is in {path}",
              file=sys.stdout)


def show_in_notebook(html: Callable[[], str]) -> None:
    """Show what ``html()`` returns as the output of the notebook cell (IPython's display).

    Without IPython, an ImportError before ``html`` is called.
    """
    try:
        from IPython.display import HTML, display
    except ImportError as error:
        raise ImportError("display_jupyter needs IPython (it comes with Jupyter); "
                          "without it use scene.save_html(path) or scene.display()") \
            from error
    display(HTML(html()))


def iframe_size(window_size: Any, height: int) -> tuple[int | None, int]:
    """``(width, height)`` of the iframe: PyDy's ``window_size`` if given, else ``height``
    and the cell's width (None)."""
    width = None
    if window_size is not None:
        try:
            width, height = window_size
        except (TypeError, ValueError):
            raise VisualizationError(f"window_size must be (width, height) in pixels, "
                                     f"not {window_size!r}") from None
    return width, height


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() else "-" for c in text).strip("-") or "scene"
