"""Progress bars for long work: forming, generating and compiling a big model, a sweep.

One bar per step of work, never one per small piece (a run of a sweep). A bar
appears only when its step has taken longer than :data:`DELAY` seconds, so
small models and quick sweeps stay silent. ``MULTIBODY_PROGRESS=0`` turns bars
off, ``MULTIBODY_PROGRESS=1`` shows them at once (as tests do); a caller's
``show=True`` / ``False`` decides for its own bar.

Examples
--------
>>> with progress_bar(3, "forming") as bar:
...     for _ in range(3):
...         bar.update()
"""

from __future__ import annotations

import contextlib
import os
import sys

__all__ = ["DELAY", "progress_bar"]

#: Seconds a step must run before its bar is shown.
DELAY = 1.0


class _Silent:
    def update(self, n: int = 1) -> None:
        pass

    def set_postfix_str(self, text: str) -> None:
        pass


@contextlib.contextmanager
def progress_bar(total: int, what: str, unit: str = "it", show: bool | None = None):
    """A tqdm bar on stderr for ``total`` steps of ``what`` (see the module doc).

    ``show``: True shows it at once, False never; None follows
    ``MULTIBODY_PROGRESS``, else shows it after :data:`DELAY` seconds.
    """
    setting = os.environ.get("MULTIBODY_PROGRESS", "").strip()
    if show is False or (show is None and setting == "0"):
        yield _Silent()
        return
    try:
        from tqdm.auto import tqdm
    except ImportError:  # tqdm is a dependency; a broken install only loses the bar
        yield _Silent()
        return
    delay = 0.0 if show or setting == "1" else DELAY
    bar = tqdm(total=total, desc=f"multibody: {what}", unit=unit, delay=delay,
               file=sys.stderr, leave=False, dynamic_ncols=True)
    try:
        yield bar
    finally:
        bar.close()
