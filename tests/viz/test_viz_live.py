"""The live page: sliders re-simulate the seed in Chromium, checked against the C engine."""

from __future__ import annotations

import math
import warnings

import chromium
import numpy as np
import pytest
import sympy as sm
from helpers import viewer_data

from multibody.viz import VisualizationError, apply_values

API = "multibodyViewer"


def _seed(**changes):
    """A fresh seed model, system and scene, with constants or initial conditions changed."""
    from multibody.models.multidof_holonomic import derive, multidof_holonomic
    from multibody.viz.seed_scene import scene

    model = derive()
    system = multidof_holonomic(model)
    apply_values(system, changes)
    return model, system, scene(model, system)


@pytest.fixture(scope="module")
def live_page(seed, tmp_path_factory):
    path = tmp_path_factory.mktemp("live") / "seed-live.html"
    m = seed.model
    seed.scene.save_html(path, live=True, autoplay=False, trails=["bob"],
                         controls={m.k: (20, 120), "q1": (0, 5)})
    return path


@pytest.fixture()
def live(browser, live_page):
    watched = chromium.open_page(browser, live_page.as_uri(), width=1200, height=800)
    yield watched
    assert watched.console_errors == []
    watched.page.close()


def _bob_path(page, times) -> np.ndarray:
    return np.array([page.evaluate(f"{API}.setTime({t}), {API}.matrix('bob')")[12:15]
                     for t in times])


def test_parameters_with_default_and_given_ranges(live, seed):
    parameters = {p["name"]: p for p in live.page.evaluate(f"{API}.parameters")}
    assert list(parameters) == ["I_{B_bo}", "c", "g", "k", "k_T", "l", "m_a", "m_b", "m_c",
                                "q1", "q2", "q3", "u1", "u2", "u3"]
    assert parameters["k"] | {} == {"name": "k", "value": 60.0, "min": 20.0, "max": 120.0,
                                    "default": 60.0, "kind": "constant", "angle": False}
    assert (parameters["q1"]["min"], parameters["q1"]["max"]) == (0.0, 5.0)     # given
    assert (parameters["g"]["min"], parameters["g"]["max"]) == pytest.approx((0.981, 29.43))
    assert parameters["q2"]["angle"] and (parameters["q2"]["min"],
                                          parameters["q2"]["max"]) == (-math.pi, math.pi)
    assert not parameters["q1"]["angle"] and parameters["q1"]["value"] == 1.0
    # on screen: one slider and one number box each, angles in degrees
    labels = live.page.eval_on_selector_all(".mb-param label", "ls => ls.map(l => l.textContent)")
    assert labels[9:12] == ["q1", "q2 (deg)", "q3 (deg)"]
    assert live.page.eval_on_selector("input[aria-label='q2']", "s => [s.min, s.max]") \
        == ["-180", "180"]
    assert live.page.inner_text("#mb-badge") == "Python result"
    assert live.page.evaluate(f"{API}.source()") == "python"


def test_a_slider_change_agrees_with_the_c_result(live):
    """The browser's motion for k = 80 N/m, q1 = 0.5 m, q2 = 10 degrees, against multibody's C."""
    page = live.page
    # the k slider, as a user drags it; the q1 and q2 boxes, as a user types
    page.eval_on_selector("input[aria-label='k']",
                          "s => { s.value = 80; s.dispatchEvent(new Event('input')); }")
    page.fill("input[aria-label='q1 value']", "0.5")
    page.press("input[aria-label='q1 value']", "Enter")
    page.fill("input[aria-label='q2 value']", "10")
    page.press("input[aria-label='q2 value']", "Enter")
    page.wait_for_function(f"() => {API}.source() === 'browser' && "
                           f"{API}.parameters.find(p => p.name === 'q2').value > 0.17")
    page.wait_for_timeout(100)
    values = {p["name"]: p["value"] for p in page.evaluate(f"{API}.parameters")}
    assert values["k"] == 80.0 and values["q1"] == 0.5
    assert values["q2"] == pytest.approx(math.radians(10), rel=1e-12)
    assert "browser result" in page.inner_text("#mb-badge")

    _, system, scene = _seed(k=80.0, q1=0.5, q2=values["q2"])
    times = np.linspace(0.0, 5.0, 41)
    system.times = np.r_[times, 20.0]
    expected = scene.matrices()["bob"][:-1, :3, 3]
    got = _bob_path(page, times)
    assert np.abs(got - expected).max() < 1e-4
    # the plot shows the new motion
    assert page.evaluate(f"{API}.stateAt(0)")[:2] == [0.5, values["q2"]]
    # the last simulation was timed by the page
    last = page.evaluate(f"{API}.lastSimulation")
    assert last["ms"] > 0 and last["steps"] > 100 and last["evaluations"] >= 6 * last["steps"]
    assert page.evaluate(f"{API}.lastSimulationMs") == last["ms"]


def test_set_parameter_resolves_after_the_simulation_and_resets(live):
    page = live.page
    result = page.evaluate(f"{API}.setParameter('k', 100)")
    assert result["source"] == "browser" and result["ok"]
    k100 = page.evaluate(f"{API}.stateAt(3.0)")
    assert page.evaluate(f"{API}.setParameter('c', 5)")["ok"]
    assert page.evaluate(f"{API}.stateAt(3.0)") != k100
    label = "label.mb-modified"
    assert page.eval_on_selector_all(label, "ls => ls.map(l => l.textContent)") == ["c", "k"]
    # reset c (its button): the motion of k = 100 again, exactly
    page.click(".mb-param[data-name='c'] button")
    page.wait_for_function(f"() => {API}.parameters.find(p => p.name === 'c').value === 10")
    page.wait_for_function(f"() => {API}.source() === 'browser'")
    page.wait_for_timeout(100)
    assert page.evaluate(f"{API}.stateAt(3.0)") == k100
    # reset all: the Python result, not a browser one
    page.click("#mb-reset-all")
    page.wait_for_function(f"() => {API}.source() === 'python'")
    assert page.inner_text("#mb-badge") == "Python result"
    assert page.eval_on_selector_all(label, "ls => ls.length") == 0
    with pytest.raises(Exception, match="no parameter named nope"):
        page.evaluate(f"{API}.setParameter('nope', 1)")
    with pytest.raises(Exception, match="must be a finite number"):
        page.evaluate(f"{API}.setParameter('k', NaN)")


def test_number_boxes_show_whole_values_and_keep_what_was_typed(live):
    """A box shows 6 significant digits that fit it (they were cut: 57.29577, 1000000 for 1e7);
    a value typed in stays as typed, and is the value used, to the last digit."""
    page = live.page
    box = "input[aria-label='{} value']"
    page.evaluate(f"Promise.all([{API}.setParameter('m_a', 1e7), {API}.setParameter('q2', 1.0),"
                  f" {API}.setParameter('k', 123456.789), {API}.setParameter('c', 2.5e-7)])")
    shown = {name: page.eval_on_selector(box.format(name),
                                         "b => [b.value, b.scrollWidth <= b.clientWidth]")
             for name in ("m_a", "q2", "k", "c")}
    assert shown == {"m_a": ["1e+7", True], "q2": ["57.2958", True], "k": ["123457", True],
                     "c": ["2.5e-7", True]}
    assert float(shown["q2"][0]) == float(f"{math.degrees(1.0):.6g}")
    for name, text in (("q3", "12.3456789"), ("m_b", "10000000")):
        page.fill(box.format(name), text)
        page.press(box.format(name), "Enter")
        page.wait_for_function(f"() => {API}.source() === 'browser'")
    page.click("#mb-badge")                                      # the boxes lose focus
    page.wait_for_timeout(100)
    values = {p["name"]: p["value"] for p in page.evaluate(f"{API}.parameters")}
    assert values["q3"] == 12.3456789 / (180 / math.pi) and values["m_b"] == 1e7
    for name, text in (("q3", "12.3456789"), ("m_b", "10000000")):
        assert page.eval_on_selector(box.format(name),
                                     "b => [b.value, b.scrollWidth <= b.clientWidth]") == \
            [text, True]
    page.click("#mb-reset-all")
    page.wait_for_function(f"() => {API}.source() === 'python'")
    assert page.eval_on_selector(box.format("q3"), "b => b.value") == "0"


def test_stale_computations_are_dropped(live):
    """Ten changes at once (a drag): one simulation, of the last values, answers all ten."""
    page = live.page
    before = page.evaluate(f"{API}.simulations")
    results = page.evaluate(f"""Promise.all([...Array(10).keys()].map(
        i => {API}.setParameter('k', 70 + i)))""")
    assert len(results) == 10 and all(r["source"] == "browser" for r in results)
    assert page.evaluate(f"{API}.simulations") == before + 1
    _, system, scene = _seed(k=79.0)
    system.times = np.linspace(0, 20, 11)
    expected = scene.matrices()["bob"][:6, :3, 3]
    np.testing.assert_allclose(_bob_path(page, system.times[:6]), expected, atol=1e-4)


def test_a_blow_up_stops_with_a_message_and_keeps_the_last_motion(live):
    page = live.page
    assert page.evaluate(f"{API}.setParameter('k', 90)")["ok"]
    shown = page.evaluate(f"{API}.stateAt(2.0)")
    # all masses and the inertia zero, at once: a singular mass matrix from the start
    results = page.evaluate(f"""Promise.all(['m_a', 'm_b', 'm_c', 'I_{{B_bo}}'].map(
        name => {API}.setParameter(name, 0)))""")
    result = results[-1]
    assert all(r == result for r in results)
    assert not result["ok"] and "failed at t = 0" in result["message"]
    assert "mass matrix is singular" in page.inner_text("#mb-error")
    assert page.inner_text("#mb-badge") == "simulation failed"
    assert page.evaluate(f"{API}.stateAt(2.0)") == shown          # the last good motion


def test_a_long_simulation_leaves_the_page_responsive_and_stops(live):
    """A very stiff spring: the integration runs in slices; past the time limit it stops."""
    page = live.page
    page.evaluate(f"{API}.simulationTimeLimit = 1.5")
    # Steps enough that the time limit comes first (integrate()'s 200000 take about 1.4 s
    # on a quiet machine).
    page.evaluate(f"{API}.maxSteps = 100000000")
    page.evaluate(f"() => {{ window.done = null; "
                  f"{API}.setParameter('k', 1e12).then(r => {{ window.done = r; }}); }}")
    page.wait_for_timeout(300)
    assert page.evaluate("done") is None                   # still running ...
    assert page.inner_text("#mb-badge") == "re-simulating ..."
    page.evaluate(f"{API}.setTime(4.0)")                   # ... and the page answers
    page.wait_for_function("() => window.done !== null", timeout=10000)
    assert "took more than 1.5 s" in page.evaluate("done.message")


def test_copied_values_go_back_to_python(live):
    page = live.page
    page.evaluate(f"{API}.setParameter('k', 75.5)")
    page.evaluate(f"{API}.setParameter('q3', 0.25)")
    page.click("#mb-copy")
    text = page.input_value("#mb-copy-text")
    assert "'k': 75.5," in text and "'q3': 0.25," in text and "'I_{B_bo}': 2.0," in text
    namespace: dict = {}
    exec(text, namespace)
    model, system, scene = _seed()
    apply_values(system, namespace["values"])
    assert system.constants[model.k] == 75.5
    system.times = np.linspace(0, 4, 5)
    np.testing.assert_allclose(_bob_path(page, system.times), scene.matrices()["bob"][:, :3, 3],
                               atol=1e-4)
    with pytest.raises(VisualizationError, match="'kk' is neither"):
        apply_values(system, {"kk": 1.0})


def test_shapes_sized_by_a_constant_follow_its_slider(live):
    page = live.page
    plate = "multibodyViewer.world.children.find(c => c.name === 'cpendulum')"
    height = f"{plate}.geometry.parameters.height"
    assert page.evaluate(height) == 2.0                  # Plane(l, l/4): length l along y
    page.evaluate(f"{API}.setParameter('l', 3)")
    assert page.evaluate(height) == 3.0 and page.evaluate(f"{plate}.geometry.parameters.width") \
        == 0.75


def test_a_tube_and_a_mesh_sized_by_a_constant_follow_its_slider(browser, tmp_path):
    """A rod drawn as a Tube from the pivot to the bob and a Mesh scaled by L grow with L."""
    import sympy.physics.mechanics as me

    from multibody import System
    from multibody.viz import Scene
    from multibody.viz.shapes import Mesh, Sphere, Tube
    from multibody.viz.visualization_frame import VisualizationFrame

    q, u = me.dynamicsymbols("q u")
    m, L, g = sm.symbols("m L g")
    N = me.ReferenceFrame("N")
    B = N.orientnew("B", "Axis", (q, N.z))
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", -L * B.y)
    B.set_ang_vel(N, u * N.z)
    P.v2pt_theory(O, N, B)
    kane = me.KanesMethod(N, [q], [u], kd_eqs=[q.diff() - u])
    kane.kanes_equations([me.Particle("bob", P, m)], [(P, -m * g * N.y)])
    system = System(kane, constants={m: 1.0, L: 1.0, g: 9.81}, initial_conditions={q: 0.3},
                    times=np.linspace(0, 2, 51))
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    scene = Scene(N, O, VisualizationFrame("rod", B, O, Tube(0.02, [(0, 0, 0), (0, -L, 0)])),
                  VisualizationFrame("plate", B, O, Mesh(tmp_path / "tri.obj", scale=L)),
                  VisualizationFrame("bob", B, P, Sphere(0.05)), system=system)
    path = tmp_path / "rod.html"
    scene.save_html(path, live=True, autoplay=False)
    extent = """name => { const g = multibodyViewer.world.children.find(c => c.name === name)
      .geometry; g.computeBoundingBox(); return [g.boundingBox.min.y, g.boundingBox.max.y]; }"""
    watched = chromium.open_page(browser, path.as_uri())
    try:
        page = watched.page
        assert page.evaluate(extent, "rod")[0] == pytest.approx(-1.0, abs=1e-6)
        assert page.evaluate(extent, "plate")[1] == pytest.approx(1.0, abs=1e-6)
        assert page.evaluate(f"{API}.setParameter('L', 2.5)")["source"] == "browser"
        assert page.evaluate(extent, "rod")[0] == pytest.approx(-2.5, abs=1e-6)   # to the bob
        assert page.evaluate(extent, "plate")[1] == pytest.approx(2.5, abs=1e-6)
        assert watched.console_errors == []
    finally:
        watched.page.close()


def test_live_in_an_iframe_srcdoc_offline(browser, seed, tmp_path):
    """As in a notebook output: the live page in <iframe srcdoc>, under an inline-only policy."""
    path = tmp_path / "host.html"
    policy = "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'"
    path.write_text("<!DOCTYPE html><html><head><meta charset='utf-8'>"
                    f'<meta http-equiv="Content-Security-Policy" content="{policy}"></head><body>'
                    + seed.scene.to_iframe(live=True, autoplay=False) + "</body></html>")
    watched = chromium.open_page(browser, path.as_uri(), in_iframe=True)
    try:
        result = watched.frame.evaluate(f"{API}.setParameter('k', 80)")
        assert result["source"] == "browser"
        # The host's policy forbids Workers (the srcdoc frame inherits it): Chromium says so
        # once, and the page re-simulates on its main thread instead.
        assert watched.frame.evaluate(f"{API}.engine") == "main thread"
        assert [e for e in watched.console_errors
                if not ("Creating a worker from 'blob:" in e and "Content Security" in e)] == []
        assert [u for u in watched.requests if not u.startswith(("data:", "blob:"))] \
            == [path.as_uri()]
    finally:
        watched.page.close()


def _callback_system():
    from multibody.models.multidof_holonomic import derive, multidof_holonomic
    from multibody.viz.seed_scene import scene

    model = derive()
    system = multidof_holonomic(model)

    def steps(x, t):                  # a branch: tracing gives up, it stays a callback
        return np.array([5.0 if t > 1 else 0.0, 0.0])

    system.specifieds = {(model.F, model.T): steps}
    return scene(model, system)


def test_an_untraceable_input_function_means_the_python_result_only(browser, tmp_path):
    scene = _callback_system()
    with pytest.warns(RuntimeWarning, match="cannot re-simulate"):
        page = scene.to_html(live=True, autoplay=False)
    data = viewer_data(page)
    assert data["live"]["available"] is False
    assert "F, T is a Python function" in data["live"]["reason"]
    path = tmp_path / "callback.html"
    path.write_text(page)
    watched = chromium.open_page(browser, path.as_uri())
    try:
        assert "cannot re-simulate" in watched.page.inner_text("#mb-live-message")
        assert watched.page.inner_text("#mb-badge") == "Python result"
        assert watched.page.eval_on_selector_all(".mb-param", "rows => rows.length") == 0
        with pytest.raises(Exception, match="cannot re-simulate"):
            watched.page.evaluate(f"{API}.setParameter('k', 80)")
        assert watched.console_errors == []
    finally:
        watched.page.close()


def test_traced_and_expression_inputs_are_in_the_page(seed):
    """The seed's inputs are NumPy functions that trace: they become JavaScript."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        data = seed.scene.page_data(live=True)
    assert data["live"]["available"] is True
    evaluate = data["code"][data["code"].index("function evaluate("):]
    assert "Math.sin" in evaluate and "Math.cos" in evaluate
    assert "r[0]" not in evaluate and "r[1]" not in evaluate     # not the input vector


def test_live_options_are_checked(seed):
    m = seed.model
    with pytest.raises(VisualizationError, match="'nope' is neither a constant nor a state"):
        seed.scene.to_html(live=True, controls={"nope": (0, 1)})
    with pytest.raises(VisualizationError, match="two finite numbers, min < max"):
        seed.scene.to_html(live=True, controls={m.k: (5, 1)})
    for bounds in ((True, 5), ("1", "5"), "15"):
        with pytest.raises(VisualizationError, match="must be \\(min, max\\), two numbers"):
            seed.scene.to_html(live=True, controls={m.k: bounds})
    # k is 60: a slider over (100, 200) would show 100 while the motion used 60
    with pytest.raises(VisualizationError, match=r"\(100, 200\) does not hold its value, 60"):
        seed.scene.to_html(live=True, controls={m.k: (100, 200)})
    with pytest.raises(VisualizationError, match="add live=True"):
        seed.scene.to_html(controls={m.k: (0, 1)})
    from multibody.viz import Scene

    direct = Scene(m.N, m.O, *seed.scene.visualization_frames, times=[0, 1],
                   states_symbols=seed.system.states, states_trajectories=np.zeros((2, 6)),
                   constants={m.l: 2.0})
    with pytest.raises(VisualizationError, match="live=True needs a Scene made with system="):
        direct.to_html(live=True)
    assert sm.Symbol("k") in set(seed.system.constants_symbols)


def test_a_constrained_system_re_simulates_its_dependent_states_solved():
    """The page solves the constraints (test_viz_live_engine runs it): no slider for the
    dependent states, whose values the page starts Newton from."""
    import sympy.physics.mechanics as me

    from multibody.models import four_bar
    from multibody.viz import Scene, VisualizationFrame
    from multibody.viz.shapes import Sphere

    sys = four_bar(duration=1.0)
    N, O = sys.eom_method._inertial, me.Point("O")
    O.set_vel(N, 0)
    scene = Scene(N, O, VisualizationFrame("joint", N, O, Sphere(0.1)), system=sys)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        data = scene.page_data(live=True)
    assert data["live"]["available"] is True
    assert [p["name"] for p in data["live"]["parameters"] if p["kind"] == "state"] == ["q1", "u1"]
    assert len(data["live"]["x0"]) == 6 and "model.constraints = {L: 2, M: 2" in data["code"]
    assert data["times"]                          # the Python result, shown
