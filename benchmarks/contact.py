"""Impacts (issue 21): a bouncing ball to rest and a 10 s walk of the rimless wheel.

Run from the repository root (a minute)::

    .venv/bin/python benchmarks/contact.py

1. The bouncing ball (h = 1, e = 0.5, 3 s, 301 outputs: 13 impacts, then at
   rest from t∞ = 1.3546 s): ``integrate()`` (DOP853 in the compiled loop,
   segment by segment) against SciPy's ``solve_ivp(method='DOP853')`` on the
   same compiled right-hand side (``engine.rhs``), with a terminal event on
   the gap and a restart after each reset, stopped at the same rest rule
   (a rebound lower than 10 atol). Same rtol = atol = 1e-9; impact times
   against the closed form; time best of repeats after a warm-up (no
   compiling timed).
2. The rimless wheel (8 spokes, slope 0.1, 10 s, 1001 outputs): the time of
   ``integrate()`` and its angular speed after the last impact against
   McGeer's steady speed.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def best_of(f, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - start)
    return best


def ball_scipy(sys, e: float, g: float, tol: float):
    """solve_ivp's DOP853 with a terminal gap event, restarted after each bounce."""
    from scipy.integrate import solve_ivp

    times, p, x0, plan, engine = sys._prepare()
    r = plan.values(x0, times[0])

    def rhs(t, x):
        return engine.rhs(t, x, p, r)

    def gap(t, x):
        return x[1]
    gap.terminal, gap.direction = True, -1
    t, x, hits = times[0], x0.copy(), []
    while t < times[-1]:
        sol = solve_ivp(rhs, (t, times[-1]), x, method="DOP853", rtol=tol, atol=tol,
                        events=gap, t_eval=times[(times > t)])
        if sol.status != 1:
            break
        t, x = sol.t_events[0][0], sol.y_events[0][0].copy()
        hits.append(t)
        x[3] = -e * x[3]
        if x[3] ** 2 <= 2 * g * 10 * tol:          # the same rest rule as multibody's
            break
    return np.array(hits)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    from multibody.models.contact_models import (
        bouncing_ball,
        rimless_wheel,
        rimless_wheel_steady_speed,
    )

    g, e, h = 9.81, 0.5, 1.0
    sys = bouncing_ball(height=h, restitution=e, duration=3.0)
    sys.integrate(progress=False)              # compiles (not timed)
    ours = best_of(lambda: sys.integrate(progress=False), args.repeats)
    events = sys.results.events
    t1 = np.sqrt(2 * h / g)
    exact = t1 + np.concatenate(([0.0], np.cumsum(2 * e ** np.arange(1, 13) * g * t1 / g)))
    impacts = events[events["event"] != "release"]["t"].to_numpy()
    error = np.max(np.abs(impacts[:13] - exact[:len(impacts[:13])]))
    hits = ball_scipy(sys, e, g, 1e-9)
    theirs = best_of(lambda: ball_scipy(sys, e, g, 1e-9), args.repeats)
    scipy_error = np.max(np.abs(hits[:13] - exact[:len(hits[:13])]))
    print("| run | impacts | max error of impact times | time | ratio |")
    print("|---|---|---|---|---|")
    print(f"| ball, multibody DOP853 (C loop) | {len(impacts)} | {error:.1e} | "
          f"{ours * 1e3:.2f} ms | 1 |")
    print(f"| ball, solve_ivp DOP853 on engine.rhs | {len(hits)} | {scipy_error:.1e} | "
          f"{theirs * 1e3:.2f} ms | {theirs / ours:.0f} |")

    wheel = rimless_wheel(spokes=8, slope=0.1, speed=1.5, duration=10.0, inertia=0.01)
    wheel.integrate(progress=False)
    walk = best_of(lambda: wheel.integrate(progress=False), args.repeats)
    found = wheel.results.events
    after = found[found["event"] == "release"]["omega"].to_numpy()
    steady = rimless_wheel_steady_speed(8, 0.1, inertia=0.01)
    print(f"| rimless wheel, 10 s, multibody | {len(after)} steps | "
          f"speed {after[-1]:.6f} vs McGeer {steady:.6f} | {walk * 1e3:.1f} ms | |")


if __name__ == "__main__":
    main()
