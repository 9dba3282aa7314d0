"""Progress bars for long runs, quiet for short ones.

A :class:`Progress` is told the time reached every so often (by the
compiled loop's progress callback, or by the SciPy loop); it shows a tqdm
bar over the integration interval only once the run has taken longer than
:data:`SHOW_AFTER` seconds, so the short runs that are most runs print
nothing.
"""

from __future__ import annotations

import time
from typing import Any

__all__ = ["Progress", "SHOW_AFTER", "CALL_INTERVAL"]

#: Wall-clock seconds after which a run shows its progress bar.
SHOW_AFTER = 1.0
#: Seconds between the compiled loop's calls back (also how soon Ctrl-C is seen).
CALL_INTERVAL = 0.1


class Progress:
    """A bar from ``t0`` to ``t_end`` that appears once the run is long.

    Examples
    --------
    >>> bar = Progress(0.0, 10.0, enabled=True)
    >>> bar.update(5.0)       # a short run: nothing shown
    >>> bar.close()
    >>> bar.shown
    False
    """

    def __init__(self, t0: float, t_end: float, enabled: bool = True, method: str = ""):
        self.t0, self.t_end = float(t0), float(t_end)
        self.enabled = enabled
        self.method = method
        self.start = time.perf_counter()
        self._bar: Any = None  # a tqdm bar, made once the run is slow enough to show it
        self.shown = False

    def update(self, t: float) -> None:
        """The run has reached time ``t``."""
        if not self.enabled:
            return
        if self._bar is None:
            if time.perf_counter() - self.start < SHOW_AFTER:
                return
            from tqdm.auto import tqdm

            span = self.t_end - self.t0
            self._bar = tqdm(total=span, leave=False,
                             desc=f"integrate ({self.method})" if self.method else "integrate",
                             bar_format="{l_bar}{bar}| {n:.4g}/{total:.4g} s of model time "
                                        "[{elapsed}<{remaining}]")
            self.shown = True
        done = min(max(t - self.t0, 0.0), self.t_end - self.t0)
        self._bar.update(done - self._bar.n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
