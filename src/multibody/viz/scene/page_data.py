"""What the viewer page needs: the poses' expressions, the shapes, the trails, the plot, the
output times kept (thinning to ``max_frames``, adding both sides of each jump), the live part,
and the JavaScript of it all.

:func:`page_data` gathers it as the JSON that :func:`multibody.viz.page.render`
writes into the page; :mod:`multibody.viz.live` prints the JavaScript.

Examples
--------
>>> _plain_name(sm.Function('q')(sm.Symbol('t'))), _state_index('q', [sm.Symbol('q')])
('q', 0)
"""

from __future__ import annotations

import numbers
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me
from sympy.core.function import AppliedUndef

from ...errors import outside_multibody
from .. import live as live_code
from .. import page
from ..checked import positive
from ..contact_arrows import arrow_expressions, arrow_rows, arrows_source
from ..errors import ShapeError, VisualizationError
from ..visualization_frame import position_from
from .description import Model, _up_rotation, check_symbols
from .evaluation import Evaluator
from .motion import Trajectory

__all__ = ["page_data", "thinned", "with_jumps"]

_T = me.dynamicsymbols._t
_PLOT_COLORS = ["#4e9af1", "#f28e2b", "#59c36a", "#e15759", "#b07aa1", "#edc948",
                "#76b7b2", "#ff9da7"]
_TRAIL_COLORS = ["#ffd166", "#06d6a0", "#ef476f", "#118ab2", "#f78c6b", "#83d483"]


def page_data(*, scene_model: Callable[[], Model], trajectory: Callable[[], Trajectory],
              frames: list, cameras: list, lights: list,
              reference_frame: me.ReferenceFrame, origin: me.Point, up_vector: Any, system: Any,
              drawing_constants: Callable[[], dict], evaluator: Evaluator, title: str,
              axes_arrow_length: float | None = None, trails: Iterable = (),
              plot: Iterable | None = None, autoplay: bool = True, live: bool = False,
              controls: Mapping | None = None, max_frames: int = 3000,
              view: str | None = None, jumps: Callable[[], tuple] = tuple,
              events: Sequence = (), contact_forces: bool | float | None = None) -> dict:
    """The JSON the viewer page reads, and its JavaScript (``'code'``; see
    :func:`multibody.viz.page.render`).

    What it is made from: the scene's ``scene_model`` and ``trajectory``
    (called after the options are checked), its visualization ``frames``, the
    ``cameras`` and ``lights`` the page draws (not PyDy's defaults, which are
    the page's own views and lamp), ``up_vector``, the ``system`` (or None), the
    constants only the drawing uses, the ``evaluator`` that checks the poses
    are finite, the page's ``title``, and ``jumps()``: where the motion jumps
    (an impact; :meth:`multibody.viz.scene.motion.Motion.jumps`), stored on
    both sides (:func:`with_jumps`), and the ``events`` the system is
    integrated with (a live page re-runs its resets), and ``contact_forces``
    (:attr:`multibody.viz.Scene.contact_forces`). The options are
    :meth:`multibody.viz.Scene.to_html`'s.
    """
    max_frames = _frame_limit(max_frames)
    if axes_arrow_length is not None:
        axes_arrow_length = positive(axes_arrow_length, "axes_arrow_length")
    model = scene_model()
    up = _up_rotation(reference_frame, up_vector)
    times, states, symbols, constants = trajectory()
    try:
        objects = [{**item.shape.spec(constants), "name": item.name}
                   for item in frames]
        radii = [item.shape.bounding_radius(constants) for item in frames]
    except ShapeError as error:
        raise VisualizationError(str(error)) from error
    names = [item.name for item in frames]

    # What the page computes the poses from: every object's [R | p] (12 numbers,
    # column-major), every camera's, every light's position, every trail point's.
    exprs: list = []
    owners: list = []              # what each block of exprs draws, for messages
    for item in frames:
        m = model.expressions[item.name]
        owners.append((len(exprs), f"the pose of {item.name!r}"))
        exprs.extend(m[r, c] for c in range(4) for r in range(3))
    camera_specs = []
    for camera in cameras:
        camera_specs.append({**camera.spec(), "offset": len(exprs)})
        owners.append((len(exprs), f"the pose of the camera {camera.name!r}"))
        m = camera.transform(reference_frame, origin)
        exprs.extend(m[r, c] for c in range(4) for r in range(3))
    light_specs = []
    for light in lights:
        light_specs.append({**light.spec(), "offset": len(exprs)})
        owners.append((len(exprs), f"the position of the light {light.name!r}"))
        exprs.extend(position_from(light.origin, reference_frame, origin,
                                   f"PointLight {light.name!r}"))
    trail_data = []
    if isinstance(trails, (str, me.Point)):     # one, not the letters of a name
        trails = [trails]
    for i, which in enumerate(trails):
        trail: dict[str, Any] = {"color": _TRAIL_COLORS[i % len(_TRAIL_COLORS)]}
        if isinstance(which, me.Point):
            expr = position_from(which, reference_frame, origin,
                                 f"point {which}")
            check_symbols(model, expr, f"point {which}")
            trail.update(name=which.name, offset=len(exprs))
            owners.append((len(exprs), f"the position of point {which.name}"))
            exprs.extend(expr)
        elif which in names:
            trail.update(name=which, offset=12 * names.index(which) + 9)
        else:
            raise VisualizationError(f"trails: {which!r} is neither a Point nor one of the "
                                     f"scene's objects ({', '.join(names)})")
        trail_data.append(trail)
    arrows = None
    if contact_forces:
        if system is None:
            raise VisualizationError("contact_forces needs a Scene made with system=: it "
                                     "draws the system's contacts")
        specs, more = arrow_expressions(system, reference_frame, origin, len(exprs))
        owners.append((len(exprs), "the contact forces"))
        exprs.extend(more)
        arrows = {"specs": specs, "rows": arrow_rows(system),
                  "scale": None if contact_forces is True else float(contact_forces)}
    if plot is None:
        coordinates = list(getattr(system, "coordinates", [])) or list(symbols)
        plot = coordinates[:6]
    if isinstance(plot, (str, sm.Basic)):
        plot = [plot]
    series = []
    units = _plot_units(system, symbols, exprs) if plot else {}
    for i, which in enumerate(plot):
        column = _state_index(which, symbols)
        unit = units.get(symbols[column], "")
        series.append({"name": _plain_name(symbols[column]), "column": column,
                       "color": _PLOT_COLORS[i % len(_PLOT_COLORS)], "unit": unit,
                       "scale": 180 / np.pi if unit.startswith("deg") else 1.0})

    rule, names_js, p_values = _plain_rule(model, system, drawing_constants())
    try:
        poses = live_code.poses_source([sm.sympify(e).xreplace(rule) for e in exprs],
                                       names_js)
    except live_code.JSPrintError as error:
        raise VisualizationError(f"the page cannot compute the poses: {error}") from None

    live_data, dynamics, shape_args = None, "", ""
    if live:
        live_data, dynamics = _live(system, controls, events)
        if live_data.get("available"):
            shape_args = _shape_args(objects, frames, system, rule, names_js)
    elif controls:
        raise VisualizationError("controls= gives slider ranges for a live page: "
                                 "add live=True")

    total = len(times)
    keep = thinned(total, max_frames)
    evaluator.check_finite(model, exprs, owners, keep, trajectory)
    # The tables' code only in the pages that play tables (every page carries the rest).
    tables = live_code.tables_source() if live_data and live_data.get("tables") else ""
    hybrid = live_code.hybrid_source() if live_data and live_data.get("hybrid") else ""
    available = bool(live_data and live_data.get("available"))
    code = "\n".join([
        live_code.runtime_source(available), live_code.live_source() if available else "",
        tables, hybrid, arrows_source() if arrows else "",
        "var multibodyModel = (function () {\n'use strict';",
        poses, shape_args or "function shapeArgs(p, out) {}\n",
        dynamics or "const model = null;\n",
        f"return {{poses, shapeArgs, dynamics: model, nPoses: {len(exprs)}"
        + (", hybrid" if hybrid else "") + "};",
        "})();"])
    frame_times, frame_states = with_jumps(times[keep], states[keep], jumps())
    return {
        "title": title,
        "times": page.b64(np.ascontiguousarray(frame_times).astype("<f8")),
        "states": page.b64(np.ascontiguousarray(frame_states).astype("<f8")),
        "nStates": len(symbols),
        "stateNames": [_plain_name(s) for s in symbols],
        "thinned": None if len(keep) == total else {"shown": len(keep),
                                                   "total": int(total)},
        "p": p_values,
        "objects": objects,
        "radii": radii,
        "axes": axes_arrow_length,
        "trails": trail_data,
        "plot": series,
        "cameras": camera_specs,
        "lights": light_specs,
        "up": up,
        "view": _checked_view(view, names, [c.name for c in cameras]),
        "autoplay": bool(autoplay),
        "live": live_data,
        "arrows": arrows,
        "code": code,
    }


def thinned(total: int, max_frames: int) -> np.ndarray:
    """The indices of the output times that go into the page: all, or ``max_frames`` evenly
    spaced ones (the first and the last among them).

    The page interpolates between them (a cubic spline), so that is what it stores.

    Examples
    --------
    >>> thinned(5, 3000).tolist(), thinned(11, 3).tolist()
    ([0, 1, 2, 3, 4], [0, 5, 10])
    """
    keep = np.arange(total)
    if total > max_frames:
        keep = np.unique(np.round(np.linspace(0, total - 1, max_frames)).astype(int))
    return keep


def with_jumps(times: np.ndarray, states: np.ndarray,
               jumps: Iterable[tuple[float, Any, Any]]) -> tuple[np.ndarray, np.ndarray]:
    """The frames with the state just before and just after each jump, at its time.

    The page interpolates between frames (a cubic spline), so a pair of
    frames that straddles an impact would draw a ball through the floor; at
    the jump's time there are two frames (the same time twice), where the
    page starts a new spline (``SplineTrajectory`` in ``codegen/dopri.js``).
    An output time at the jump already holds the state after it.

    Examples
    --------
    >>> times, states = np.array([0.0, 1.0]), np.array([[1.0, 0.0], [1.0, 0.0]])
    >>> t, x = with_jumps(times, states, [(0.5, [0.0, -1.0], [0.0, 1.0])])
    >>> t.tolist(), x[:, 1].tolist()
    ([0.0, 0.5, 0.5, 1.0], [0.0, -1.0, 1.0, 0.0])
    """
    jumps = [(float(t), np.asarray(before, dtype=float), np.asarray(after, dtype=float))
             for t, before, after in jumps if times[0] < t <= times[-1]]
    if not jumps:
        return times, states
    # before (rank 0), then an output at the same time (which holds the after), then after
    at = [t for t, _, _ in jumps]
    all_times = np.concatenate([times, at, at])
    ranks = np.concatenate([np.ones(len(times)), np.zeros(len(at)), np.full(len(at), 2)])
    all_states = np.vstack([states, [b for _, b, _ in jumps], [a for _, _, a in jumps]])
    order = np.lexsort((ranks, all_times))
    all_times, all_states = all_times[order], all_states[order]
    # one frame where an output and the after (or two jumps at one time) are the same state
    same = (all_times[1:] == all_times[:-1]) & np.all(all_states[1:] == all_states[:-1], axis=1)
    keep = np.concatenate([[True], ~same])
    return all_times[keep], all_states[keep]


def _plain_rule(model: Model, system: Any, drawing: dict) -> tuple[dict, dict, list]:
    """How the page's expressions name things: an ``xreplace`` rule to plain symbols, the
    JavaScript of each plain symbol, and the values of the parameter vector ``p``.

    With a system, ``p`` is the parameter vector of its generated code
    (what a live page's sliders change; the numbers taken out of input
    expressions included); the constants only the drawing uses are
    numbers in the code.
    """
    rule = {s: sm.Float(v) for s, v in drawing.items()}
    if system is not None:
        # The equations with every constant the generated code takes (also the
        # numbers of the input expressions), and their values.
        _, eom, p, _ = system._start_plan()
        plain = eom.plain_symbols
        rule.update(zip(eom.states, plain["x"]))
        rule.update(zip(eom.constants, plain["p"]))
        rule[eom.time] = plain["t"]
        return rule, live_code.plain_names(eom), [float(v) for v in p]
    states = model.states or []
    xs = sm.symbols(f"x_0:{len(states)}", real=True)
    t = sm.Symbol("t", real=True)
    rule.update(zip(states, xs))
    rule[_T] = t
    names = {x: f"x[{i}]" for i, x in enumerate(xs)}
    names[t] = "t"
    return rule, names, []


def _live(system: Any, controls: Mapping | None, events: Sequence = ()) -> tuple[dict, str]:
    """The live part of the page: ``({available, ...}, JavaScript of the equations)``."""
    if system is None:
        raise VisualizationError("live=True needs a Scene made with system=: the page "
                                 "re-simulates the system's equations")
    try:
        source, spec = live_code.live_spec(system, controls, list(events))
    except live_code.LiveUnavailable as error:
        warnings.warn(f"multibody: the live page cannot re-simulate: {error}",
                      RuntimeWarning, stacklevel=outside_multibody())
        return {"available": False, "reason": str(error)}, ""
    return {"available": True, **spec}, source


def _shape_args(objects: list, frames: list, system: Any, rule: dict, names: dict) -> str:
    """``shapeArgs(p, out)``: the geometry arguments of shapes sized by system constants."""
    own = set(system.constants_symbols)
    targets: list[str] = []
    exprs: list = []
    for spec, item in zip(objects, frames):
        shape = item.shape
        if not shape.free_symbols & own:
            continue
        args = shape._live_args({key: sm.sympify(getattr(shape, key))
                                 for key in shape.dimensions})
        spec["liveArgs"] = [len(exprs), len(args)]
        for value in args:
            targets.append(f"out[{len(exprs)}]")
            exprs.append(sm.sympify(value).xreplace(rule))
    if not exprs:
        return ""
    return live_code.js_function("shapeArgs", "p, out", targets, exprs, names, "s")


def _plot_units(system: Any, symbols: Sequence, exprs: Sequence) -> dict:
    """``{state: unit}`` of the page's plot, one axis per unit: ``'deg'`` for an angle
    (drawn in degrees, as the angle boxes show it), ``'m'`` for another coordinate, and
    ``'deg/s'`` or ``'m/s'`` for a speed that is one coordinate's rate (``q' = u``).

    A coordinate is an angle when it appears in a sine, cosine or tangent
    (:attr:`~multibody.equations.EquationsOfMotion.angle_coordinates`; without a
    system, of the poses drawn, and the states in the poses are the coordinates).
    Other states have no unit known.
    """
    equations = getattr(system, "equations", None)
    if equations is not None:
        coordinates, angles = list(equations.coordinates), set(equations.angle_coordinates)
        rates = {}
        for q, qdot in zip(equations.coordinates, equations.kinematics):
            for u in equations.speeds:
                if qdot in (u, -u):
                    rates[u] = q
    else:
        drawn = set().union(*(sm.sympify(e).free_symbols | sm.sympify(e).atoms(AppliedUndef)
                              for e in exprs)) if exprs else set()
        coordinates = [x for x in symbols if x in drawn]
        angles = set()
        for e in exprs:
            for trig in sm.sympify(e).atoms(sm.sin, sm.cos, sm.tan):
                angles |= {x for x in coordinates if trig.args[0].has(x)}
        rates = {}
    units = {q: "deg" if q in angles else "m" for q in coordinates}
    units.update({u: units[q] + "/s" for u, q in rates.items()})
    return units


def _state_index(which: Any, symbols: Sequence) -> int:
    for i, symbol in enumerate(symbols):
        if which == symbol or which == _plain_name(symbol):
            return i
    raise VisualizationError(f"plot: {which!r} is not a state (the states are: "
                             f"{', '.join(_plain_name(s) for s in symbols)})")


def _plain_name(symbol: Any) -> str:
    if isinstance(symbol, AppliedUndef):
        return symbol.func.__name__
    return str(symbol)


def _frame_limit(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 2:
        raise VisualizationError(f"max_frames must be a whole number of at least 2, "
                                 f"not {value!r}")
    return int(value)


def _checked_view(view: str | None, names: list, cameras: list) -> str | None:
    """``view`` if the page can show it (see :meth:`Scene.to_html`), else a VisualizationError."""
    if view is None:
        return cameras[0] if cameras else None
    choices = ["fit", "follow", *[f"follow:{n}" for n in names], *cameras]
    if view not in choices:
        raise VisualizationError(f"view {view!r} is not one of: {', '.join(choices)}")
    return view
