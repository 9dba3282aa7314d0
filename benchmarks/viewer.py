"""The live viewer page, measured in Chromium: re-simulation time, JS vs C, page size.

    PYTHONPATH=src .venv/bin/python benchmarks/viewer.py [--repeats 7] [--links 1 2 4 6 10]
        [--engines DOP853/worker RK45/worker DOP853/main RK45/main] [--no-bicycle]

For the seed (20 s, 500 outputs) and n-link pendulums on a cart (10 s, 1001
outputs), it writes each live page, opens it in headless Chromium (Debian's,
software WebGL) and moves a slider ``--repeats`` times (a constant: the
seed's ``k``, the pendulum's ``g``). The time is the page's own
``multibodyViewer.lastSimulationMs``: from the start of the re-simulation to
the new motion shown (integration over the whole span, the poses sampled for
the trails and framing, the plot and one render); ``integrate`` is the
integration alone (in the Worker, when it runs there). Each case runs with
each of ``--engines``: the method (the page's default is DOP853, as the C
engine's; ``multibodyViewer.method = 'RK45'`` switches) and where it runs
(``worker``: the page's Web Worker; ``main``: the main-thread fallback, in
slices of 30 ms). Reported: the first move after the page loaded, the best
and the median of the others, and ``pause ms``, the longest gap between two
animation frames of the page while it re-simulated (what a user sees as a
freeze). ``JS - C`` is the largest difference of any state at the output
times between the page and the C engine integrating the same values with the
same method (rtol = atol = 1e-9); ``C ms`` is the C engine's integrate()
time for the same run and method (best of 5). The Whipple bicycle (14
states, 5 s, constrained: the page solves its pitch and dependent rates)
moves its initial roll rate ``u4``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "viz"))


def seed_case():
    from multibody.models.multidof_holonomic import derive, multidof_holonomic
    from multibody.viz.seed_scene import scene

    model = derive()
    system = multidof_holonomic(model)
    return "seed (6 states, 20 s)", system, scene(model, system), "k", [61.0 + i for i in range(50)]


def pendulum_case(n: int):
    from multibody import System
    from multibody.models.n_link_pendulum_on_cart import derive
    from multibody.viz import Scene
    from multibody.viz.shapes import Cube, Sphere
    from multibody.viz.visualization_frame import VisualizationFrame

    model = derive(n)
    constants = dict.fromkeys(model.m, 1.0)
    constants.update(dict.fromkeys(model.l[1:], 1.0))
    constants[model.g] = 9.81
    system = System(model.system, constants=constants,
                    specifieds=dict.fromkeys(model.specifieds, 0.0),
                    initial_conditions=dict.fromkeys(model.q[1:], 0.1),
                    times=np.linspace(0.0, 10.0, 1001))
    frames = [VisualizationFrame("cart", model.N, model.points[0], Cube(0.3))]
    frames += [VisualizationFrame(f"bob{i}", model.N, p, Sphere(0.1))
               for i, p in enumerate(model.points[1:], start=1)]
    return (f"{n}-link pendulum on a cart ({2 * n + 2} states, 10 s)", system,
            Scene(model.N, model.O, *frames, system=system), "g",
            [9.0 + 0.05 * i for i in range(50)])


def bicycle_case():
    from multibody.models.whipple_bicycle import derive, scene, whipple_bicycle

    model = derive()
    system = whipple_bicycle(model, speed=5.0)
    return ("Whipple bicycle (14 states, 5 s)", system, scene(model, system), "u4",
            [0.55 + 0.01 * i for i in range(50)])


_TIMED = """async ([name, value]) => {
    let last = performance.now(), pause = 0, on = true;
    const tick = (now) => {
        pause = Math.max(pause, now - last); last = now;
        if (on) requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
    const result = await multibodyViewer.setParameter(name, value);
    on = false;
    pause = Math.max(pause, performance.now() - last);
    return {result, pause, run: multibodyViewer.lastSimulation};
}"""


def c_reference(system, name, value, method):
    from multibody.viz import apply_values

    constants = dict(system.constants)
    apply_values(system, {name: value})
    try:
        states = system.integrate(method=method)
        best = np.inf
        for _ in range(5):
            start = time.perf_counter()
            system.integrate(method=method)
            best = min(best, time.perf_counter() - start)
    finally:
        system.constants = constants
    return states, best


def measure(browser, case, repeats, folder, engines):
    label, system, scene, parameter, values = case
    start = time.perf_counter()
    page_text = scene.to_html(live=True, autoplay=False)
    build = time.perf_counter() - start
    path = folder / "page.html"
    path.write_text(page_text)
    rows = []
    for engine in engines:
        method, where = engine.split("/")
        page = browser.new_page(viewport={"width": 1000, "height": 700})
        errors: list = []
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        if where == "main":
            page.add_init_script("window.multibodyNoWorker = true;")
        page.goto(path.as_uri())
        page.wait_for_function("window.multibodyViewer !== undefined", timeout=20000)
        page.wait_for_timeout(1500)          # after the page's warm-up
        page.evaluate(f"multibodyViewer.method = '{method}'")
        assert page.evaluate("multibodyViewer.engine") == ("worker" if where == "worker"
                                                           else "main thread")
        runs, pauses = [], []
        for value in values[:repeats]:
            out = page.evaluate(_TIMED, [parameter, value])
            assert out["result"]["source"] == "browser", out["result"]
            runs.append(out["run"])
            pauses.append(out["pause"])
        value = values[repeats - 1]
        js = np.array(page.evaluate("ts => ts.map(t => multibodyViewer.stateAt(t))",
                                    np.asarray(system.times).tolist()))
        assert errors == [], errors
        page.close()
        c_states, c_seconds = c_reference(system, parameter, value, method)
        others = [r["ms"] for r in runs[1:]]
        rows.append({
            "model": label, "engine": engine, "page KB": len(page_text.encode()) / 1024,
            "page s": build,
            "first ms": runs[0]["ms"], "best ms": min(others),
            "median ms": statistics.median(others),
            "integrate ms": min(r["integrateMs"] for r in runs[1:]), "steps": runs[-1]["steps"],
            "pause ms": statistics.median(pauses[1:]),
            "C ms": 1e3 * c_seconds, "JS-C": np.abs(js - c_states).max(),
        })
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--links", type=int, nargs="*", default=[1, 2, 4, 6, 10])
    parser.add_argument("--engines", nargs="*", default=["DOP853/worker", "RK45/worker",
                                                         "DOP853/main", "RK45/main"])
    parser.add_argument("--no-bicycle", action="store_true")
    args = parser.parse_args()
    import chromium

    cases = [seed_case()] + ([] if args.no_bicycle else [bicycle_case()])
    cases += [pendulum_case(n) for n in args.links]
    rows = []
    with tempfile.TemporaryDirectory() as folder, chromium.launched() as browser:
        for case in cases:
            rows += measure(browser, case, args.repeats, Path(folder), args.engines)
            print(f"measured {rows[-1]['model']}", file=sys.stderr)
    columns = ["model", "engine", "page KB", "page s", "first ms", "best ms", "median ms",
               "integrate ms", "steps", "pause ms", "C ms", "JS-C"]
    print("| " + " | ".join(columns) + " |")
    print("|" + "---|" * len(columns))
    for row in rows:
        cells = []
        for c in columns:
            v = row[c]
            cells.append(v if isinstance(v, str) else (f"{v:.1e}" if c.startswith("JS-C")
                                                       else f"{v:.0f}" if c in ("steps", "page KB")
                                                       else f"{v:.2f}" if c == "C ms"
                                                       else f"{v:.1f}"))
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
