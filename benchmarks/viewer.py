"""The live viewer page, measured in Chromium: re-simulation time, JS vs C, page size.

    PYTHONPATH=src .venv/bin/python benchmarks/viewer.py [--repeats 7] [--links 1 2 4 6 10]

For the seed (20 s, 500 outputs) and n-link pendulums on a cart (10 s, 1001
outputs), it writes each live page, opens it in headless Chromium (Debian's,
software WebGL) and moves a slider ``--repeats`` times (a constant: the
seed's ``k``, the pendulum's ``g``). The time is the page's own
``multibodyViewer.lastSimulationMs``: from the start of the re-simulation to
the new motion shown (integration over the whole span, the poses sampled for
the trails and framing, the plot and one render); ``integrate`` is the
integration alone. Reported: the first move after the page loaded, the best
and the median of the others. ``JS - C`` is the largest difference of any
state at the output times between the page and the C engine integrating the
same values with the same method (RK45, rtol = atol = 1e-9), and against the
C engine's default (DOP853 at 1e-9); ``C RK45`` is the C engine's
integrate() time for the same run (best of 5).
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


def measure(browser, case, repeats, folder):
    import chromium

    label, system, scene, parameter, values = case
    start = time.perf_counter()
    page_text = scene.to_html(live=True, autoplay=False)
    build = time.perf_counter() - start
    path = folder / "page.html"
    path.write_text(page_text)
    watched = chromium.open_page(browser, path.as_uri())
    page = watched.page
    page.wait_for_timeout(1500)          # after the page's warm-up
    runs = []
    for value in values[:repeats]:
        result = page.evaluate(f"multibodyViewer.setParameter('{parameter}', {value})")
        assert result["source"] == "browser", result
        runs.append(page.evaluate("multibodyViewer.lastSimulation"))
    value = values[repeats - 1]
    times = system.times
    js = np.array(page.evaluate("ts => ts.map(t => multibodyViewer.stateAt(t))",
                                np.asarray(times).tolist()))
    assert watched.console_errors == [], watched.console_errors
    page.close()
    c_rk45, c_seconds = c_reference(system, parameter, value, "RK45")
    c_default, _ = c_reference(system, parameter, value, "auto")
    others = [r["ms"] for r in runs[1:]]
    return {
        "model": label, "page KB": len(page_text.encode()) / 1024,
        "page s": build,
        "first ms": runs[0]["ms"], "best ms": min(others), "median ms": statistics.median(others),
        "integrate ms": min(r["integrateMs"] for r in runs[1:]), "steps": runs[-1]["steps"],
        "C RK45 ms": 1e3 * c_seconds,
        "JS-C RK45": np.abs(js - c_rk45).max(), "JS-C default": np.abs(js - c_default).max(),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--links", type=int, nargs="*", default=[1, 2, 4, 6, 10])
    args = parser.parse_args()
    import chromium

    cases = [seed_case()] + [pendulum_case(n) for n in args.links]
    rows = []
    with tempfile.TemporaryDirectory() as folder, chromium.launched() as browser:
        for case in cases:
            rows.append(measure(browser, case, args.repeats, Path(folder)))
            print(f"measured {rows[-1]['model']}", file=sys.stderr)
    columns = ["model", "page KB", "page s", "first ms", "best ms", "median ms", "integrate ms",
               "steps", "C RK45 ms", "JS-C RK45", "JS-C default"]
    print("| " + " | ".join(columns) + " |")
    print("|" + "---|" * len(columns))
    for row in rows:
        cells = []
        for c in columns:
            v = row[c]
            cells.append(v if isinstance(v, str) else (f"{v:.1e}" if c.startswith("JS-C")
                                                       else f"{v:.0f}" if c in ("steps", "page KB")
                                                       else f"{v:.2f}" if c == "C RK45 ms"
                                                       else f"{v:.1f}"))
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
