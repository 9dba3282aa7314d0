"""The optimal motion's page: the found controls played as a table of time, in Chromium.

Truths the code did not produce: the end state the problem asked for (the
swing-up reaches the top at rest; the block stops at 1 at rest), and the
Python class's values of every kind of table (the page's own arithmetic).
"""

from __future__ import annotations

import warnings

import chromium
import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me
from helpers import viewer_data

from multibody import System, Tabulated
from multibody.models.problems import pendulum_swing_up, scene
from multibody.viz import Scene
from multibody.viz.shapes import Sphere
from multibody.viz.visualization_frame import VisualizationFrame

API = "multibodyViewer"


@pytest.fixture(scope="module")
def swing_up():
    problem = pendulum_swing_up(nodes=101)
    result = problem.solve(np.random.default_rng(0).normal(size=problem.n_variables))
    assert result.success, result.message
    return result


def _open(browser, path):
    watched = chromium.open_page(browser, path.as_uri(), width=1000, height=700)
    return watched


def test_the_swing_up_page_replays_the_found_torque_to_the_top(browser, swing_up, tmp_path):
    page_scene = scene(swing_up)
    assert isinstance(page_scene.system.specifieds[swing_up.problem.controls[0]], Tabulated)
    path = tmp_path / "motion.html"
    with warnings.catch_warnings():
        warnings.simplefilter("error")           # the page can re-simulate: no warning
        page_scene.save_html(path, live=True, autoplay=False)
    data = viewer_data(path.read_text())
    assert data["live"]["available"] and data["live"]["tables"][0]["kind"] == "quadratic"
    watched = _open(browser, path)
    page = watched.page
    try:
        assert page.evaluate(f"{API}.live.available")
        # A start a nanoradian off: the page re-simulates, playing the found torque.
        result = page.evaluate(f"{API}.setParameter('theta', 1e-9)")
        assert result["source"] == "browser" and result["ok"], result
        theta, omega = page.evaluate(f"{API}.stateAt(10.0)")
        # What the problem asked for: upright (pi) at rest, as far as the
        # discretization's gap lets an unstable end be reached open loop.
        assert abs(theta - np.pi) < 1e-2 and abs(omega) < 1e-2
        # The same motion as Python's integrate() of the same table.
        system = swing_up.played_system()
        system.initial_conditions = {**system.initial_conditions,
                                     swing_up.problem.states[0]: 1e-9}
        times = np.linspace(0.0, 10.0, 21)
        system.times = times
        expected = system.integrate(rtol=1e-11, atol=1e-11, progress=False)
        got = np.array([page.evaluate(f"{API}.stateAt({t})") for t in times])
        # The page integrates to 1e-9 (RK45) through the table's kinks; near the
        # top, unstable, the difference grows (to about 1e-4 by the end).
        assert np.abs(got - expected)[times <= 5].max() < 1e-6
        assert np.abs(got - expected).max() < 1e-3
        # A heavier bob: the same torque no longer lifts it.
        assert page.evaluate(f"{API}.setParameter('m', 1.2)")["ok"]
        assert abs(page.evaluate(f"{API}.stateAt(10.0)")[0] - np.pi) > 0.1
        assert watched.console_errors == []
    finally:
        page.close()


def _block_result(method):
    x, v, F = me.dynamicsymbols("x v F")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    P = O.locatenew("P", x * N.x)
    P.set_vel(N, v * N.x)
    kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
    kane.kanes_equations([me.Particle("p", P, sm.Symbol("m"))], [(P, F * N.x)])
    system = System(kane, constants={sm.Symbol("m"): 1.0})
    problem = system.optimal_control([F], 2.0, 21, sm.Integral(F ** 2, me.dynamicsymbols._t),
                                     initial={x: 0, v: 0}, final={x: 1, v: 0}, method=method)
    result = problem.solve(tol=1e-12)
    assert result.success, result.message
    return result, Scene(N, O, VisualizationFrame("block", N, P, Sphere(0.1)),
                         system=result.played_system(81))


def test_the_midpoint_rules_held_force_stops_the_block_exactly(browser, tmp_path):
    # Held at the mean of its ends over each interval, the midpoint rule's force
    # moves the double integrator exactly as its equations say: to 1, at rest.
    result, block = _block_result("midpoint")
    path = block.save_html(tmp_path / "block.html", live=True, autoplay=False)
    assert viewer_data(path.read_text())["live"]["tables"][0]["kind"] == "hold"
    watched = _open(browser, path)
    page = watched.page
    try:
        assert page.evaluate(f"{API}.setParameter('m', 1.0 + 1e-12)")["ok"]
        assert page.evaluate(f"{API}.source()") == "browser"
        x, v = page.evaluate(f"{API}.stateAt(2.0)")
        assert abs(x - 1.0) < 1e-6 and abs(v) < 1e-6
        # Twice the mass: half the acceleration, half the way (the force is the same).
        assert page.evaluate(f"{API}.setParameter('m', 2.0)")["ok"]
        assert page.evaluate(f"{API}.stateAt(2.0)") == pytest.approx([0.5, 0.0], abs=1e-6)
        assert watched.console_errors == []
    finally:
        page.close()


_FILL = """([spec, times]) => {
    const fill = multibodyTables.makeTable(spec);
    const r = new Float64Array(spec.slots.length + 1);
    return times.map((t) => { fill(t, r); return Array.from(r); }); }"""


@pytest.mark.parametrize("kind", ["hold", "linear", "quadratic"])
def test_the_pages_tables_are_the_python_classs(browser, kind):
    from multibody.codegen.js_printer import tables_source

    rng = np.random.default_rng(1)
    times = np.cumsum(rng.uniform(0.1, 1.0, 7))
    rows = len(times) - 1 if kind == "hold" else len(times)
    table = Tabulated(times, rng.normal(size=(rows, 2)), kind=kind,
                      midpoints=rng.normal(size=(6, 2)) if kind == "quadratic" else None)
    # Inside, outside, and on the times themselves (the intervals' ends).
    at = np.r_[times[0] - 1, times, rng.uniform(times[0], times[-1], 40), times[-1] + 1]
    page = browser.new_page()
    try:
        page.add_script_tag(content=tables_source())
        got = np.array(page.evaluate(_FILL, [{**table.spec(), "slots": [2, 0]}, at.tolist()]))
    finally:
        page.close()
    expected = table.at(at)
    assert np.allclose(got[:, [2, 0]], expected, rtol=1e-14, atol=1e-14)
    assert np.all(got[:, 1] == 0.0)            # a slot the table does not fill
