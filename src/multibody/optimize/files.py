"""A solved problem's files: its figure (PNG), its states and controls (CSV), its page (HTML).

Every file is written atomically (:mod:`multibody.atomic`): under its final
name it is always whole. ``multibody optimize`` and ``multibody demo
optimize`` write with :func:`save_outputs`.

Examples
--------
>>> import tempfile, pathlib
>>> from multibody.optimize.results import OptimalControlResult
>>> from multibody.results import Trajectory
>>> import sympy as sm
>>> x, F = sm.symbols('x F')
>>> r = OptimalControlResult(objective=1.0, times=np.array([0.0, 1.0]),
...     states=np.array([[0.0], [1.0]]), controls={F: np.array([2.0, -2.0])}, constants={},
...     success=True, message='solved', iterations=3,
...     trajectory=Trajectory(np.array([0.0, 1.0]), np.array([[0.0], [1.0]]), (x,)))
>>> path = save_csv(r, pathlib.Path(tempfile.mkdtemp()) / 'optimal.csv')
>>> print(path.read_text().strip())
time,x,F
0,0,2
1,1,-2
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import atomic_path
from ..equations import symbol_name
from .results import OptimalControlResult

__all__ = ["save_csv", "save_figure", "save_outputs"]


def save_csv(result: OptimalControlResult, path: str | Path) -> Path:
    """Write ``time``, the states and the controls at the nodes, full precision."""
    assert result.trajectory is not None
    frame = result.trajectory.to_dataframe()
    for symbol, values in result.controls.items():
        frame[symbol_name(symbol)] = np.asarray(values, dtype=float)
    with atomic_path(path) as temporary:
        frame.to_csv(temporary, float_format="%.17g")
    return Path(path)


def save_figure(fig: Any, path: str | Path) -> Path:
    """Write a matplotlib figure as a PNG and close it."""
    import matplotlib.pyplot as plt

    try:
        with atomic_path(path) as temporary:
            fig.savefig(temporary, dpi=120, bbox_inches="tight")
    finally:
        plt.close(fig)
    return Path(path)


def save_outputs(result: OptimalControlResult, out: str | Path, scene: Any = None
                 ) -> list[Path]:
    """Write ``optimal.csv``, ``optimization.png``, ``resimulated.png`` and, with a scene,
    ``motion.html`` into ``out``; the paths written.

    The numbers first (a figure that fails costs no data). ``resimulated.png``
    draws the found states at the nodes over the found controls re-integrated
    (:meth:`~multibody.optimize.results.OptimalControlResult.simulate`): how far
    the discretization is from the true motion. ``scene`` is anything with
    ``save_html(path)`` (a :class:`multibody.viz.Scene` of the motion); a
    scene with a ``system`` (one of :meth:`OptimalControlResult.played_system`)
    is written as a live page.
    """
    import matplotlib.pyplot as plt

    out = Path(out)
    written = [save_csv(result, out / "optimal.csv"),
               save_figure(result.plot(), out / "optimization.png")]
    simulated = result.simulate(samples=max(200, 4 * len(result.times)))
    fig, ax = plt.subplots(figsize=(8, 4.5), constrained_layout=True)
    for i, symbol in enumerate(result.problem.states):
        line, = ax.plot(simulated.times, simulated.states[:, i], label=symbol_name(symbol))
        ax.plot(result.times, result.states[:, i], ".", color=line.get_color(), markersize=3)
    ax.set(xlabel="time", title="found states (dots) and the found controls re-integrated "
                                "(lines)")
    ax.legend(fontsize="small")
    written.append(save_figure(fig, out / "resimulated.png"))
    if scene is not None:
        # Live where the scene plays a system (the found controls a table of time):
        # a slider re-simulates the motion in the browser.
        live = getattr(scene, "system", None) is not None
        written.append(Path(scene.save_html(out / "motion.html", live=live)))
    return written
