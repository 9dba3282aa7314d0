"""Demonstrations run by ``multibody demo NAME``: the bicycle benchmark, the optimal swing-up.

:func:`bicycle_demo` derives the Carvallo-Whipple bicycle
(:mod:`multibody.models.whipple_bicycle`), linearizes it upright over a
range of speeds (the eigenvalues-against-speed figure of Meijaard et al.
2007, with the weave and capsize speeds found by root bracketing),
simulates it at 5 m/s (self-stable: a 0.5 rad/s push in roll decays) and at
3 m/s (below the weave speed: from a 0.01 rad/s push the weave grows until a
terminal event at 60 degrees of lean),
and writes an animation of the stable run.

:func:`optimize_demo` solves opty's pendulum swing-up
(:func:`multibody.models.problems.pendulum_swing_up`) and writes its figures,
its states and controls and its optimal motion's page.

:func:`contact_demo` drops a bouncing ball
(:func:`multibody.models.contact_models.bouncing_ball`) and releases
Newton's cradle, draws the motions with the impacts found (the ball's beside
their closed-form times) and writes each one's page.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from .atomic import atomic_path

__all__ = ["ball_impact_times", "bicycle_demo", "contact_demo", "lean_steer_matrix",
           "optimize_demo", "weave_and_capsize_speeds"]

#: The states of the benchmark's linear model, in its order.
LEAN_STEER = ("q4", "q7", "u4", "u7")


def lean_steer_matrix(system, speed: float) -> np.ndarray:
    """The bicycle's 4x4 roll/steer ``A`` upright at ``speed``: the benchmark's state space.

    The reduced model's rows and columns of roll ``q4``, steer ``q7`` and their
    rates; the others (yaw, contact point, wheel angles, rear wheel rate) are
    ignorable or decoupled there.
    """
    r_rear = float(system.constants["r_R"])
    lin = system.linearize({"q4": 0.0, "q7": 0.0, "u4": 0.0, "u7": 0.0,
                            "u6": -speed / r_rear})
    rows = [lin.state_names.index(name) for name in LEAN_STEER]
    return lin.A[np.ix_(rows, rows)]


def weave_and_capsize_speeds(system) -> tuple[float, float]:
    """The weave and capsize speeds, by Brent's method on smooth functions of the speed.

    The weave speed is where the oscillatory pair's real part crosses zero
    (between 4 and 5 m/s for the benchmark), the capsize speed where
    ``det A`` (the product of the eigenvalues) does, as the capsize
    eigenvalue passes through zero (between 5.5 and 6.5 m/s).
    """
    from scipy.optimize import brentq

    def weave(v):
        values = np.linalg.eigvals(lean_steer_matrix(system, v))
        return float(np.max(values[np.abs(values.imag) > 1e-9].real))

    def capsize(v):
        return float(np.linalg.det(lean_steer_matrix(system, v)))

    v_weave = brentq(weave, 4.0, 5.0, xtol=1e-13, rtol=1e-15)
    v_capsize = brentq(capsize, 5.5, 6.5, xtol=1e-13, rtol=1e-15)
    return v_weave, v_capsize


def bicycle_demo(out: Path, model=None) -> list[Path]:
    """Write the bicycle demo's figures, trajectories and animation to ``out``."""
    import matplotlib.pyplot as plt
    import sympy as sm

    from .events import Event
    from .models.whipple_bicycle import derive, scene, whipple_bicycle
    from .plot import plot_eigenvalues

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    start = time.perf_counter()
    model = derive() if model is None else model
    print(f"derived the Whipple bicycle in {time.perf_counter() - start:.1f} s")
    system = whipple_bicycle(model, speed=5.0)

    start = time.perf_counter()
    speeds = np.linspace(0.0, 10.0, 101)
    matrices = [lean_steer_matrix(system, v) for v in speeds]
    v_weave, v_capsize = weave_and_capsize_speeds(system)
    print(f"linearized at {len(speeds)} speeds and found the stability limits in "
          f"{time.perf_counter() - start:.1f} s (with compiling, the first time)")
    print(f"  weave speed   {v_weave:.11f} m/s (Meijaard et al. 2007: 4.29238253634111)")
    print(f"  capsize speed {v_capsize:.11f} m/s (Meijaard et al. 2007: 6.02426201538837)")
    fig = plot_eigenvalues(speeds, [np.linalg.eigvals(a) for a in matrices],
                           parameter="speed v [m/s]")
    ax = fig.axes[0]
    for v, label in ((v_weave, "weave"), (v_capsize, "capsize")):
        ax.axvline(v, color="0.3", linestyle=":", linewidth=1)
        ax.annotate(f"{label} {v:.3f}", (v, ax.get_ylim()[1]), rotation=90, va="top",
                    ha="right", fontsize=8)
    ax.set_ylim(-10, 10)
    ax.set_title("Benchmark bicycle, upright: eigenvalues against speed")
    written.append(_save(fig, out / "eigenvalues.png"))

    lean = model.q[3]
    limit = [Event(lean - sm.pi / 3, terminal=True, name="lean > 60 deg"),
             Event(lean + sm.pi / 3, terminal=True, name="lean < -60 deg")]
    runs = {}
    for speed, push in ((5.0, 0.5), (3.0, 0.01)):
        system.initial_conditions = {**{q: 0.0 for q in model.q if q is not model.q[4]},
                                     model.u[1]: push, model.u[3]: -speed / 0.3,
                                     model.u[4]: 0.0}
        start = time.perf_counter()
        system.integrate(events=limit)
        results = system.results
        print(f"simulated {speed:g} m/s (roll rate {push:g} rad/s) for "
              f"{results.times[-1]:.2f} s in "
              f"{time.perf_counter() - start:.2f} s: {results.message}; largest constraint "
              f"residual {np.abs(results.constraint_residuals.to_numpy()).max():.1e}")
        runs[speed] = (push, results)
        path = out / f"trajectory_{speed:g}ms.csv"
        results.to_csv(path)
        written.append(path)
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    for ax, (speed, (push, results)) in zip(axes, runs.items()):
        ax.plot(results.times, np.rad2deg(results["q4"]), label="roll $q_4$")
        ax.plot(results.times, np.rad2deg(results["q7"]), label="steer $q_7$")
        ax.set_ylabel("Angle [deg]")
        stable = "self-stable" if v_weave < speed < v_capsize else "weave grows"
        ax.set_title(f"{speed:g} m/s, roll rate {push:g} rad/s at t = 0 ({stable})",
                     fontsize=10)
        ax.legend()
    axes[-1].set_xlabel("Time [s]")
    written.append(_save(fig, out / "simulations.png"))

    # The animation replays the stable run.
    system.initial_conditions = {**{q: 0.0 for q in model.q if q is not model.q[4]},
                                 model.u[1]: 0.5, model.u[3]: -5.0 / 0.3, model.u[4]: 0.0}
    path = scene(model, system).save_html(out / "animation.html", plot=["q4", "q7"])
    written.append(Path(path))
    for path in written:
        print(f"  wrote {path}")
    return written


def optimize_demo(out: Path, nodes: int = 101) -> Any:
    """Solve the pendulum swing-up and write its files to ``out``; the result.

    Hermite–Simpson at ``nodes`` nodes from opty's random guess (normal, seed
    0): ``optimal.csv``, ``optimization.png``, ``resimulated.png`` and
    ``motion.html`` (:func:`multibody.optimize.files.save_outputs`).
    """
    from .models.problems import pendulum_swing_up, scene
    from .optimize.files import save_outputs

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    problem = pendulum_swing_up(nodes=nodes)
    setup = time.perf_counter() - start
    start = time.perf_counter()
    result = problem.solve(np.random.default_rng(0).normal(size=problem.n_variables))
    print(f"pendulum swing-up, {problem!r}")
    print(f"  setup {setup:.2f} s; solve {time.perf_counter() - start:.2f} s, "
          f"{result.iterations} iterations: {result.message}")
    print(f"  least effort (integral of T^2) {result.objective:.8g} (the local optimum "
          "9.31395 at many nodes); the found torque re-integrated stays within "
          f"{result.gap():.1e} from the found states")
    for path in save_outputs(result, out, scene(result)):
        print(f"  wrote {path}")
    return result


def ball_impact_times(height: float, restitution: float, g: float, count: int) -> np.ndarray:
    """The first ``count`` impact times of a ball dropped from ``height``: closed form.

    ``t1 = sqrt(2 h / g)``; the flight after impact ``n`` lasts ``2 e^n v1 / g``
    with ``v1 = g t1`` the first impact's speed.

    Examples
    --------
    >>> ball_impact_times(1.0, 0.5, 9.81, 3).round(6).tolist()
    [0.451524, 0.903047, 1.128809]
    """
    t1 = np.sqrt(2 * height / g)
    flights = 2 * restitution ** np.arange(1, count) * (g * t1) / g
    return t1 + np.concatenate([[0.0], np.cumsum(flights)])


def contact_demo(out: Path, height: float = 1.0, restitution: float = 0.5) -> list[Path]:
    """Write the contact demo's figure and pages to ``out``; the paths written.

    A ball dropped from ``height`` (restitution ``restitution``) bounces until
    it rests; its impacts (``sys.results.events``) are printed and drawn
    beside the closed-form times (:func:`multibody.demos.ball_impact_times`). Newton's cradle
    (five balls, one lifted) passes the impact along the row.
    ``contact.png``, ``bouncing_ball.html`` and ``newtons_cradle.html``.
    """
    import matplotlib.pyplot as plt

    from .models.contact_models import bouncing_ball, newtons_cradle

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    g = 9.81
    ball = bouncing_ball(height=height, restitution=restitution, g=g)
    start = time.perf_counter()
    ball.integrate()
    events = ball.results.events
    impacts = events[events["event"] == "impact"]
    exact = ball_impact_times(height, restitution, g, len(impacts))
    rest = float(np.sqrt(2 * height / g) * (1 + restitution) / (1 - restitution))
    print(f"bouncing ball (h = {height:g} m, e = {restitution:g}): {len(impacts)} impacts "
          f"in {time.perf_counter() - start:.2f} s, at rest from t = "
          f"{float(events['t'].iloc[-1]):.9f} s (the impacts accumulate at {rest:.9f} s)")
    found = impacts["t"].to_numpy()
    print(f"  impact times within {np.abs(found - exact).max():.1e} s of the closed form")
    for n, (t, t_exact) in enumerate(zip(found[:4], exact[:4]), start=1):
        print(f"  impact {n}: t = {t:.9f} s (closed form {t_exact:.9f} s)")

    cradle = newtons_cradle()
    start = time.perf_counter()
    cradle.integrate()
    hits = cradle.results.events
    print(f"Newton's cradle: {len(hits)} impacts in {time.perf_counter() - start:.2f} s")

    fig, axes = plt.subplots(2, 1, figsize=(7, 6.5))
    ax = axes[0]
    ax.plot(ball.results.times, ball.results["z"], color="C0", label="height $z$")
    for t in exact:
        ax.axvline(t, color="0.6", linestyle=":", linewidth=0.8)
    ax.plot(found, impacts["z"], "o", color="C3", markersize=4,
            label="impacts found (events)")
    ax.plot([], [], ":", color="0.6", label=r"closed form $t_{n+1} = t_n + 2e^n v_1/g$")
    ax.axvline(rest, color="k", linestyle="--", linewidth=0.8, label="impacts accumulate")
    ax.set_xlabel("Time [s]")
    ax.set_ylabel("Height [m]")
    ax.set_title(f"Bouncing ball, h = {height:g} m, e = {restitution:g}", fontsize=10)
    ax.legend(fontsize=8)
    ax = axes[1]
    for i in range(len(cradle.coordinates)):
        ax.plot(cradle.results.times, np.rad2deg(cradle.results.states[:, i]),
                label=f"ball {i + 1}")
    for t in np.unique(hits["t"]):
        ax.axvline(t, color="0.6", linestyle=":", linewidth=0.8)
    ax.set_xlabel("Time [s]")
    ax.set_ylabel("Angle [deg]")
    ax.set_title("Newton's cradle, e = 1: the impacts (dotted) pass the swing along",
                 fontsize=10)
    ax.legend(fontsize=8, ncol=5)
    fig.tight_layout()
    written.append(_save(fig, out / "contact.png"))
    ball_scene = _ball_scene(ball)
    ball_scene.contact_forces = True             # the impulses, then the floor's force at rest
    written.append(Path(ball_scene.save_html(out / "bouncing_ball.html", plot=["z"])))
    written.append(Path(_cradle_scene(cradle).save_html(out / "newtons_cradle.html")))
    for path in written:
        print(f"  wrote {path}")
    return written


def _ball_scene(system) -> Any:
    """The ball (its lowest point the model's point) over the floor, z up, in the model's
    frame and floor point (so that its contact force can be drawn)."""
    from .contact.impact import inertial_frame
    from .viz import Scene
    from .viz.shapes import Plane, Sphere
    from .viz.visualization_frame import VisualizationFrame

    x, z = system.coordinates
    radius = 0.05
    N, O = inertial_frame(system.eom_method), system.contacts[0].plane_point
    center = O.locatenew("C", x * N.x + (z + radius) * N.z)
    frames = [VisualizationFrame("floor", N, O, Plane(1.0, 1.0, color="#8a8f98", name="floor")),
              VisualizationFrame("ball", N, center, Sphere(radius, color="crimson",
                                                           name="ball"))]
    return Scene(N, O, *frames, name="bouncing ball", system=system, up=N.z)


def _cradle_scene(system) -> Any:
    """Newton's cradle: the balls on their strings, z up."""
    import sympy as sm
    import sympy.physics.mechanics as me

    from .viz import Scene
    from .viz.shapes import Cylinder, Sphere
    from .viz.visualization_frame import VisualizationFrame

    values = {str(k): float(v) for k, v in system.constants.items()}
    length, radius = values["l"], values["r"]
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    frames = []
    for i, theta in enumerate(system.coordinates):
        # the string's frame: its y along the string (a Cylinder's axis), turned by theta
        B = N.orientnew(f"S{i + 1}", "Axis", (theta, N.y))
        pivot = O.locatenew(f"A{i + 1}", 2 * radius * i * N.x)
        string = B.orientnew(f"T{i + 1}", "Axis", (sm.pi / 2, B.x))
        frames.append(VisualizationFrame(
            f"string{i + 1}", string, pivot.locatenew(f"M{i + 1}", -length / 2 * B.z),
            Cylinder(length, 0.002, color="silver", name=f"string{i + 1}")))
        frames.append(VisualizationFrame(
            f"ball{i + 1}", B, pivot.locatenew(f"P{i + 1}", -length * B.z),
            Sphere(radius, color="silver", name=f"ball{i + 1}")))
    return Scene(N, O, *frames, name="Newton's cradle", system=system, up=N.z)


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    try:
        with atomic_path(path) as temporary:
            fig.savefig(temporary, dpi=120, bbox_inches="tight")
    finally:
        plt.close(fig)
    return path
