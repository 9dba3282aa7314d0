"""The live page's engine in Chromium: DOP853 and RK45 as the C engine's, in a Web Worker or
on the main thread, constrained systems (the four-bar, the Whipple bicycle), failures in words.

The truth is the C engine's ``integrate()`` of the same system with the slider's values,
at the same tolerances: the page's dense output sampled at many times must equal it to
1e-8 (the same algorithm; only ``Math.sin`` against the C code's own sine in the last bits).
"""

from __future__ import annotations

import chromium
import numpy as np
import pytest

from multibody.viz import apply_values

API = "multibodyViewer"


def _open(browser, path, worker=True):
    """The page at ``path`` (``worker=False``: without a Worker) and its watcher."""
    watched = chromium.open_page(browser, path.as_uri(), 900, 600, worker=worker)
    return watched.page, watched


def _until(page, condition, seconds):
    """Poll ``condition`` (the page's policy forbids the eval of wait_for_function's)."""
    for _ in range(int(seconds * 20)):
        if page.evaluate(condition):
            return
        page.wait_for_timeout(50)
    raise AssertionError(f"not within {seconds} s: {condition}")


def _sampled(page, times):
    return np.array(page.evaluate(f"(ts) => ts.map((t) => {API}.stateAt(t))", list(times)))


def _c_result(system, values, times, method=None):
    apply_values(system, values)
    system.times = times
    return system.integrate(**({"method": method} if method else {}))


@pytest.fixture(scope="module")
def seed_live(seed, tmp_path_factory):
    path = tmp_path_factory.mktemp("engine") / "seed-live.html"
    seed.scene.save_html(path, live=True, autoplay=False)
    return path


def _seed_system():
    from multibody.models.multidof_holonomic import derive, multidof_holonomic

    return multidof_holonomic(derive())


@pytest.mark.parametrize("worker", [True, False], ids=["worker", "main-thread"])
def test_seed_dop853_equals_the_c_engine(browser, seed_live, worker):
    page, watched = _open(browser, seed_live, worker)
    try:
        assert page.evaluate(f"{API}.method") == "DOP853"
        result = page.evaluate(f"{API}.setParameter('k', 80).then(() => "
                               f"{API}.setParameter('q2', 0.2))")
        assert result["source"] == "browser", result
        assert page.evaluate(f"{API}.engine") == ("worker" if worker else "main thread")
        assert page.evaluate(f"{API}.lastSimulation.method") == "DOP853"
        system = _seed_system()
        times = np.linspace(float(system.times[0]), float(system.times[-1]), 401)
        expected = _c_result(system, {"k": 80.0, "q2": 0.2}, times)
        assert system.results.stats.methods == ("DOP853",)
        got = _sampled(page, times)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-8)
        assert watched.console_errors == []
    finally:
        page.close()


def test_seed_rk45_in_the_page_runtime_equals_the_c_rk45(browser, seed_live):
    """The scene's Python run is integrate()'s default (DOP853), so the page integrates with
    DOP853; RK45 stays in the runtime: a job with method 'RK45' equals the C RK45."""
    page, watched = _open(browser, seed_live)
    try:
        system = _seed_system()
        times = np.linspace(float(system.times[0]), float(system.times[-1]), 301)
        spec = page.evaluate("JSON.parse(document.getElementById('mb-data').textContent).live")
        got = page.evaluate("""([spec, times]) => {
            const R = multibodyRuntime;
            const data = JSON.parse(document.getElementById('mb-data').textContent);
            const p = Float64Array.from(data.p);
            const c = spec.parameters.find((q) => q.name === 'c');
            p[c.index] = 3.0;
            const sim = R.startSimulation(multibodyModel.dynamics, {id: 1, method: 'RK45',
              t0: times[0], tEnd: times[times.length - 1], x0: spec.x0, p: Array.from(p),
              r: spec.r, tables: spec.tables, rtol: spec.rtol, atol: spec.atol, timeLimit: 60});
            const status = R.stepSimulation(sim, 1e9);
            const out = new Float64Array(spec.x0.length);
            return {status, kind: sim.run.trajectory.kind,
                    x: times.map((t) => Array.from(sim.run.trajectory.stateAt(t, out)))};
        }""", [spec, list(times)])
        assert got["status"] == "done" and got["kind"] == "rk45"
        expected = _c_result(system, {"c": 3.0}, times, "RK45")
        np.testing.assert_allclose(got["x"], expected, rtol=0, atol=1e-8)
        assert watched.console_errors == []
    finally:
        page.close()


def test_dop853_class_interface_and_on_step(browser):
    """Dop853 alone: the closed form of an oscillator, and onStep's stop."""
    from multibody.models import mass_spring_damper
    from multibody.viz.live import live_spec, runtime_source

    sys = mass_spring_damper()
    source, _ = live_spec(sys, None)
    page = browser.new_page()
    try:
        page.add_script_tag(content=runtime_source())
        page.add_script_tag(content="var msd = (function () {\n" + source + "return model; })();")
        got = page.evaluate("""() => {
            const R = multibodyRuntime, rhs = R.makeRhs(msd);
            rhs.setParameters([0.0, 4.0, 1.0], [0.0]);      // c, k, m: x'' = -4 x
            const run = new R.Dop853(rhs, 0, 10, Float64Array.from([1, 0]),
                                     {rtol: 1e-11, atol: 1e-11});
            const status = run.advance(Infinity);
            const ts = Array.from({length: 97}, (_, i) => 0.0123 + i * 0.1);
            const out = new Float64Array(2);
            const calls = [];
            const stopped = new R.Dop853(rhs, 0, 10, Float64Array.from([1, 0]), {rtol: 1e-9,
              atol: 1e-9, onStep: (a, b) => { calls.push([a, b]); return b > 1; }});
            const s2 = stopped.advance(Infinity);
            const five = new R.Dopri5(rhs, 0, 10, Float64Array.from([1, 0]), {rtol: 1e-9,
              atol: 1e-9, onStep: (a, b) => b > 2});
            return {status, x: ts.map((t) => run.trajectory.stateAt(t, out)[0]), ts,
                    s2, t2: stopped.t, calls, s5: five.advance(Infinity), t5: five.t,
                    kind: run.trajectory.kind};
        }""")
        assert got["status"] == "done" and got["kind"] == "dop853"
        np.testing.assert_allclose(got["x"], np.cos(2 * np.array(got["ts"])), atol=1e-9)
        assert got["s2"] == "stopped" and got["t2"] > 1 and got["calls"][-1][1] == got["t2"]
        assert all(a < b for a, b in got["calls"]) and got["calls"][0][0] == 0
        assert got["s5"] == "stopped" and got["t5"] > 2
    finally:
        page.close()


def test_a_blow_up_is_reported_in_words(browser, seed_live):
    """A large negative stiffness: the motion runs away and the steps shrink until the page,
    as integrate(), gives up; it says what failed and when, as the C engine does."""
    page, watched = _open(browser, seed_live)
    try:
        result = page.evaluate(f"{API}.setParameter('k', -1e4)")
        assert result["source"] == "failed"
        text = page.inner_text("#mb-error")
        assert page.is_visible("#mb-error")
        assert "failed at t = " in text and "more than 200000 steps were needed" in text, text
        t_fail = float(text.split("failed at t = ")[1].split(" s")[0])
        system = _seed_system()
        apply_values(system, {"k": -1e4})
        with pytest.raises(Exception, match="more than 200000 steps") as failure:
            system.integrate()
        t_c = float(str(failure.value).split("failed at t = ")[1].split(":")[0])
        # 200000 steps into a run-away motion, roundoff has moved the end a little
        assert t_fail == pytest.approx(t_c, rel=0.05)
        assert page.inner_text("#mb-badge") == "simulation failed"
        assert page.evaluate(f"{API}.source()") == "python"       # the last motion that worked
        # and it recovers
        assert page.evaluate(f"{API}.setParameter('k', 70)")["source"] == "browser"
        assert not page.is_visible("#mb-error")
        assert watched.console_errors == []
    finally:
        page.close()


@pytest.mark.parametrize("worker", [True, False], ids=["worker", "main-thread"])
def test_the_old_motion_keeps_playing_while_a_long_run_computes(browser, seed_live, worker,
                                                               tmp_path):
    """A run of seconds (5 million steps before it gives up): meanwhile the page plays the
    motion it has, and says it is re-simulating."""
    text = seed_live.read_text()
    assert text.count('"maxSteps":200000') == 1
    path = tmp_path / "long.html"
    path.write_text(text.replace('"maxSteps":200000', '"maxSteps":5000000'))
    page, watched = _open(browser, path, worker)
    try:
        page.evaluate(f"""() => {{ {API}.simulationTimeLimit = 3; {API}.play();
            {API}.setParameter('k', -1e4).then((r) => {{ window.outcome = r; }}); }}""")
        _until(page, "document.getElementById('mb-badge').textContent === 're-simulating ...'", 5)
        first = page.evaluate(f"{API}.time()")
        page.wait_for_timeout(400)
        assert page.evaluate("window.outcome === undefined")        # still computing
        assert page.evaluate(f"{API}.time()") > first               # and still playing
        assert page.evaluate(f"{API}.source()") == "python"
        _until(page, "window.outcome !== undefined", 60)
        assert page.evaluate("window.outcome.source") == "failed"
        assert "it took more than 3 s" in page.inner_text("#mb-error")
        assert watched.console_errors == []
    finally:
        page.close()


def test_an_exception_in_the_worker_is_shown(browser, seed_live):
    """A job the Worker cannot start (here: a table of inputs on a page without the tables'
    code, made so by wrapping postMessage) comes back as an error, shown in words."""
    page = browser.new_page()
    errors: list = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.add_init_script("""{
        const post = Worker.prototype.postMessage;
        Worker.prototype.postMessage = function (job, ...rest) {
          return post.call(this, job && job.id > 0 ? { ...job, tables: [{}] } : job, ...rest);
        };
    }""")
    try:
        page.goto(seed_live.as_uri())
        _until(page, f"window.{API} !== undefined", 20)
        assert page.evaluate(f"{API}.engine") == "worker"
        result = page.evaluate(f"{API}.setParameter('k', 80)")
        assert result["source"] == "failed"
        text = page.inner_text("#mb-error")
        assert "the re-simulation stopped with an error: multibodyTables is not defined" in text
        assert errors == []
    finally:
        page.close()


def test_a_singular_mass_matrix_is_reported_at_the_start(browser, seed_live):
    page, watched = _open(browser, seed_live, worker=False)
    try:
        results = page.evaluate(f"""Promise.all(['m_a', 'm_b', 'm_c', 'I_{{B_bo}}'].map(
            (name) => {API}.setParameter(name, 0)))""")      # one run, with all four
        assert results[-1]["source"] == "failed"
        text = page.inner_text("#mb-error")
        assert "failed at t = 0 s" in text.replace("0.00000", "0") and "singular" in text, text
        assert watched.console_errors == []
    finally:
        page.close()


def test_four_bar_re_simulates_with_its_dependent_states_solved(browser, tmp_path):
    import sympy.physics.mechanics as me

    from multibody.models import four_bar
    from multibody.viz import Scene, VisualizationFrame
    from multibody.viz.shapes import Sphere

    sys = four_bar(duration=1.0)
    N, O = sys.eom_method._inertial, me.Point("O")
    O.set_vel(N, 0)
    scene = Scene(N, O, VisualizationFrame("joint", N, O, Sphere(0.1)), system=sys)
    data = scene.page_data(live=True)
    assert data["live"]["available"] is True
    names = [p["name"] for p in data["live"]["parameters"] if p["kind"] == "state"]
    assert names == ["q1", "u1"]                  # q2, q3, u2, u3 are solved, no sliders
    path = tmp_path / "four-bar.html"
    scene.save_html(path, live=True, autoplay=False)
    page, watched = _open(browser, path)
    try:
        value = float(sys.initial_conditions[sys.states[0]]) + 0.1
        result = page.evaluate(f"{API}.setParameter('q1', {value}).then((r) => "
                               f"{API}.setParameter('u1', 0.5))")
        assert result["source"] == "browser", result
        times = np.linspace(0.0, 1.0, 201)
        fresh = four_bar(duration=1.0)
        apply_values(fresh, {"q1": value, "u1": 0.5})
        # the dependent states solved again from their old values, as the page does
        fresh.initial_conditions = fresh.consistent_initial_conditions()
        expected = _c_result(fresh, {}, times)
        np.testing.assert_allclose(_sampled(page, times), expected, rtol=0, atol=1e-8)
        assert watched.console_errors == []
    finally:
        page.close()


@pytest.fixture(scope="module")
def bicycle_page(bicycle_model, tmp_path_factory):
    from multibody.models.whipple_bicycle import scene, whipple_bicycle

    system = whipple_bicycle(bicycle_model, speed=5.0, duration=3.0)
    path = tmp_path_factory.mktemp("bicycle") / "bicycle.html"
    scene(bicycle_model, system).save_html(path, live=True, autoplay=False)
    return path


@pytest.mark.parametrize("worker", [True, False], ids=["worker", "main-thread"])
def test_whipple_bicycle_re_simulates_as_the_c_engine(browser, bicycle_model, bicycle_page,
                                                      worker):
    from multibody.models.whipple_bicycle import whipple_bicycle

    page, watched = _open(browser, bicycle_page, worker)
    try:
        names = [p["name"] for p in page.evaluate(f"{API}.parameters")]
        assert "q5" not in names                     # the pitch is solved
        result = page.evaluate(f"{API}.setParameter('u4', 0.8).then(() => "
                               f"{API}.setParameter('q4', 0.05))", )
        assert result["source"] == "browser", result
        system = whipple_bicycle(bicycle_model, speed=5.0, duration=3.0)
        times = np.linspace(0.0, 3.0, 301)
        expected = _c_result(system, {"u4": 0.8, "q4": 0.05}, times)
        np.testing.assert_allclose(_sampled(page, times), expected, rtol=0, atol=1e-8)
        assert watched.console_errors == []
    finally:
        page.close()


def test_no_chromium_needed_for_the_spec(seed):
    """live_spec without a browser: the method and the whole initial state go to the page."""
    from multibody.viz.live import live_spec

    _, spec = live_spec(seed.system, None)
    assert spec["method"] == "DOP853" and len(spec["x0"]) == 6

