"""Progress bars for the long steps of a big model (forming, generating, compiling).

A bar appears only when its step has taken longer than :data:`DELAY` seconds,
so small models stay silent. ``MULTIBODY_PROGRESS=0`` turns bars off,
``MULTIBODY_PROGRESS=1`` shows them at once (as tests do).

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
def progress_bar(total: int, what: str, unit: str = "it"):
    """A tqdm bar on stderr for ``total`` steps of ``what`` (see the module doc)."""
    setting = os.environ.get("MULTIBODY_PROGRESS", "").strip()
    if setting == "0":
        yield _Silent()
        return
    try:
        from tqdm.auto import tqdm
    except ImportError:  # tqdm is a dependency; a broken install only loses the bar
        yield _Silent()
        return
    delay = 0.0 if setting == "1" else DELAY
    bar = tqdm(total=total, desc=f"multibody: {what}", unit=unit, delay=delay,
               file=sys.stderr, leave=False, dynamic_ncols=True)
    try:
        yield bar
    finally:
        bar.close()
