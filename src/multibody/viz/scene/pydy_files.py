"""PyDy's outputs of a scene: the scene description and simulation data as PyDy's two JSON
files, and the ``pydy-resources/`` folder (the page as ``index.html``, with the JSON).

The functions take what they need of the scene; :class:`multibody.viz.Scene`
keeps PyDy's names for them (``_generate_simulation_dict``,
``_generate_scene_dict``, ``_generate_json``, ``create_static_html``,
``remove_static_html``), which PyDy's own tests call.

Examples
--------
>>> json_names('run')
('run_scene_desc.json', 'run_simulation_data.json')
"""

from __future__ import annotations

import datetime
import json
import shutil
import sys
import warnings
from collections.abc import Callable, Mapping, Sequence
from os import PathLike
from pathlib import Path

import numpy as np
import sympy.physics.mechanics as me

from ... import atomic
from ..errors import ShapeError, VisualizationError
from .description import Model
from .evaluation import check_finite_transforms, compiled
from .motion import Trajectory

__all__ = ["simulation_dict", "scene_dict", "json_names", "write_json", "static_directory",
           "write_index", "remove_directory"]


def simulation_dict(model: Model, items: Sequence, reference_frame: me.ReferenceFrame,
                    origin: me.Point, trajectory: Callable[[], Trajectory]) -> dict:
    """PyDy's simulation data: ``{id(item): [16 numbers per output time]}``.

    For every visualization frame, camera and light in ``items``, in PyDy's
    layout (:meth:`~multibody.viz.VisualizationFrame.generate_transformation_matrix`); each
    item keeps its numbers, for its ``generate_scene_dict()``.
    """
    times = trajectory()[0]
    exprs = []
    for item in items:
        exprs.extend(item.generate_transformation_matrix(reference_frame, origin))
    values = compiled(model, exprs, trajectory)().reshape(len(times), len(items), 16)
    check_finite_transforms(values, items, times)
    info: dict = {}
    for j, item in enumerate(items):
        item._visualization_matrix = values[:, j, :].tolist()
        info.update(item.generate_simulation_dict())
    return info


def scene_dict(name: str, reference_frame: me.ReferenceFrame, frames: Sequence,
               cameras: Sequence, lights: Sequence, constants: Mapping) -> dict:
    """PyDy's scene description.

    Call :func:`simulation_dict` first (as in PyDy): each item's
    ``init_orientation`` is its first matrix.
    """
    info: dict = {"source": "PyDy", "name": name,
                  "newtonian_frame": str(reference_frame), "workspaceSize": 0.2,
                  "objects": {}, "cameras": {}, "lights": {}}
    try:
        for frame in frames:
            info["objects"].update(frame.generate_scene_dict(constant_map=constants))
    except ShapeError as error:
        raise VisualizationError(str(error)) from error
    for camera in cameras:
        info["cameras"].update(camera.generate_scene_dict())
    for light in lights:
        info["lights"].update(light.generate_scene_dict())
    return info


def json_names(prefix: str | None = None) -> tuple[str, str]:
    """``PREFIX_scene_desc.json`` and ``PREFIX_simulation_data.json``; the prefix defaults to
    the time, as in PyDy."""
    if prefix is None:
        prefix = datetime.datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    return f"{prefix}_scene_desc.json", f"{prefix}_simulation_data.json"


def write_json(directory: str | PathLike | None, names: tuple[str, str], info: dict,
               simulation: dict, times: np.ndarray, constants: Mapping,
               frames_per_second: float, stacklevel: int = 2) -> tuple[Path, Path]:
    """Write PyDy's two JSON files, named ``names``, to ``directory`` (default the current
    one): ``info`` (the scene description, completed here with the times, frame rate and
    constants) and ``simulation``. Returns the two paths.

    A warning (at ``stacklevel``) if the output times are not evenly spaced:
    PyDy's JSON has one time step.
    """
    directory = Path.cwd() if directory is None else Path(directory)
    steps = len(times)
    delta = (float(times[-1] - times[0]) / (steps - 1) if steps > 1
             else 1.0 / frames_per_second)
    if steps > 2 and not np.allclose(np.diff(times), delta, rtol=1e-9, atol=0.0):
        warnings.warn("the output times are not evenly spaced, but PyDy's JSON has one "
                      f"time step (timeDelta = {delta:g}): use the HTML page for the exact "
                      "motion", RuntimeWarning, stacklevel=stacklevel)
    info.update(simulationData=names[1], timeDelta=delta,
                startTime=float(times[0]), fps=frames_per_second,
                speedup=frames_per_second * delta, timeSteps=steps,
                constant_map={str(k): float(v) for k, v in constants.items()})
    paths = (directory / names[0], directory / names[1])
    for path, data in zip(paths, (info, simulation)):
        atomic.write_text(path, json.dumps(data, indent=4, separators=(",", ": "),
                                           allow_nan=False))
    return paths


def static_directory(name: str, overwrite: bool, silent: bool) -> Path | None:
    """The folder ``name`` in the current directory, where ``create_static_html`` may write.

    An existing folder without ``overwrite`` is a ``FileExistsError``, or, in
    an interactive session, PyDy's question; None if it was answered no.
    """
    directory = Path.cwd() / name
    if directory.exists() and not overwrite:
        if not _interactive():
            raise FileExistsError(f"{directory} exists: pass overwrite=True to write the "
                                  "page and the JSON files into it")
        if not _yes(f"The '{name}' directory already exists. Would you like to overwrite "
                    "the contents? [y|n]\n"):
            if not silent:
                print("Aborted!")
            return None
    return directory


def write_index(directory: Path, html: str) -> Path:
    """``directory/index.html`` with the page ``html`` (the folder made if need be)."""
    directory.mkdir(exist_ok=True)
    index = directory / "index.html"
    atomic.write_text(index, html)
    return index


def remove_directory(name: str, force: bool) -> None:
    """Delete the folder ``name`` of the current directory, as ``remove_static_html`` does.

    Without ``force``, an interactive session is asked (PyDy's question), and
    elsewhere nothing is deleted: a ``RuntimeError`` says to pass ``force=True``.
    """
    directory = Path.cwd() / name
    if not directory.exists():
        return
    if not force:
        if not _interactive():
            raise RuntimeError(f"remove_static_html() would delete {directory}: pass "
                               "force=True (it can ask only in an interactive session)")
        if not _yes(f"Are you sure you would like to delete the '{name}' directory? "
                    "[y|n]\n"):
            print("Aborted!")
            return
    shutil.rmtree(directory)


def _interactive() -> bool:
    """Whether a question can be asked: a person at a terminal (not a script, test or pipe)."""
    stdin = sys.stdin
    return stdin is not None and hasattr(stdin, "isatty") and stdin.isatty()


def _yes(question: str) -> bool:
    """Whether PyDy's ``question``, asked at the terminal, is answered yes."""
    return input(question).strip().lower() in ("y", "yes")
