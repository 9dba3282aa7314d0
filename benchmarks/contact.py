"""Impacts (issue 21): a bouncing ball to rest and a 10 s walk of the rimless wheel.

Run from the repository root (two minutes; ``--only-sweep`` for part 3)::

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
3. A 1,000-run sweep of bouncing balls (e from 0.2 to 0.9 by 40, drop
   heights from 0.5 to 2 m by 25; 3 s, 301 outputs each): ``sys.sweep()``
   (each run through the hybrid segment loop; in a thread per core, and in
   one) against a
   loop of ``integrate()`` (one run after another, reading
   ``sys.results.events``) and a loop of the solve_ivp driver of 1 (its own
   rhs, p and x0 per run, no multibody in its loop), side by side in this
   process; every impact time of every run against the closed form. Best of
   ``--sweep-repeats`` after a warm-up, the variants interleaved.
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
    times, p, x0, plan, engine = sys._prepare()
    return ball_scipy_run(engine, p, plan.values(x0, times[0]), x0, times, e, g, tol)


def ball_scipy_run(engine, p, r, x0, times, e: float, g: float, tol: float):
    """The impact times of one ball: :func:`ball_scipy` on the engine, ``p`` and ``x0`` given."""
    from scipy.integrate import solve_ivp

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
    parser.add_argument("--sweep-repeats", type=int, default=2)
    parser.add_argument("--only-sweep", action="store_true",
                        help="part 3 only (the 1,000-run sweep)")
    args = parser.parse_args(argv)
    if args.only_sweep:
        sweep_of_balls(args.sweep_repeats)
        return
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
    sweep_of_balls(args.sweep_repeats)


def exact_impacts(h: float, e: float, g: float, count: int) -> np.ndarray:
    """A ball's first ``count`` impact times: t1 = sqrt(2h/g), t_{k+1} = t_k + 2 e^k v1/g."""
    t1 = np.sqrt(2 * h / g)
    return t1 + np.concatenate(([0.0], np.cumsum(2 * e ** np.arange(1, count) * t1)))


def sweep_of_balls(repeats: int) -> None:
    """Part 3: a 1,000-run sweep against loops of integrate() and of solve_ivp."""
    import os
    import platform

    from multibody.ensemble import events_table
    from multibody.ensemble.local import default_jobs
    from multibody.models.contact_models import bouncing_ball

    g = 9.81
    es, heights = np.linspace(0.2, 0.9, 40), np.linspace(0.5, 2.0, 25)
    runs = [(e, h) for e in es for h in heights]      # the sweep's grid order
    sys = bouncing_ball(duration=3.0)
    sys.sweep({"e": es[:2], "z": heights[:2]}, progress=False)       # compiles (not timed)
    found: dict = {}

    def ours():
        found["sweep"] = sys.sweep({"e": es, "z": heights}, progress=False)

    def ours_one_thread():
        found["sweep, 1 thread"] = sys.sweep({"e": es, "z": heights}, progress=False,
                                             n_jobs=1)

    def loop_integrate():
        hits = []
        for e, h in runs:
            sys.constants["e"], sys.initial_conditions["z"] = e, h
            sys.integrate(progress=False)
            events = sys.results.events
            hits.append(events[events["event"] == "impact"]["t"].to_numpy())
        found["integrate"] = hits

    times, p, x0, plan, engine = sys._prepare()
    r = plan.values(x0, times[0])
    e_at = [str(c) for c in engine.equations.constants].index("e")

    def loop_scipy():
        hits = []
        for e, h in runs:
            p_run, x_run = p.copy(), x0.copy()
            p_run[e_at], x_run[1] = e, h
            hits.append(ball_scipy_run(engine, p_run, r, x_run, times, e, g, 1e-9))
        found["scipy"] = hits

    load = os.getloadavg()[0]
    # Interleaved (each repeat runs every variant once): a shared machine's load
    # changes from one minute to the next.
    variants = (ours, ours_one_thread, loop_integrate, loop_scipy)
    best = [np.inf] * len(variants)
    for _ in range(repeats):
        for k, variant in enumerate(variants):
            best[k] = min(best[k], best_of(variant, 1))
    t_sweep, t_one, t_integrate, t_scipy = best
    table = events_table(found["sweep"])
    impacts = table[table["event"] == "impact"]
    sweep_hits = [impacts[impacts["run"] == i]["t"].to_numpy() for i in range(len(runs))]
    assert found["sweep"].equals(found["sweep, 1 thread"])      # the same runs
    assert all(np.array_equal(a, b) for a, b in zip(sweep_hits, found["integrate"]))

    def largest_error(hits):
        return max(np.max(np.abs(t - exact_impacts(h, e, g, len(t)))) if len(t) else 0.0
                   for t, (e, h) in zip(hits, runs))
    count = {name: sum(len(t) for t in hits) for name, hits in
             (("sweep", sweep_hits), ("integrate", found["integrate"]),
              ("scipy", found["scipy"]))}
    print()
    print(f"1,000 bouncing balls, 3 s each ({platform.machine()}, {os.cpu_count()} cores, "
          f"load average {load:.1f} at the start; best of {repeats}):")
    print()
    print("| run | impacts | largest error of the impact times | time | per run | ratio |")
    print("|---|---:|---:|---:|---:|---:|")
    for name, label, seconds, hits in (
            ("sweep", (f"`sys.sweep()` ({default_jobs()} threads), each run through the "
             "hybrid loop"), t_sweep, sweep_hits),
            ("sweep", "`sys.sweep(n_jobs=1)`", t_one, sweep_hits),
            ("integrate", "a loop of `integrate()`", t_integrate, found["integrate"]),
            ("scipy", ("a loop of `solve_ivp` DOP853 on engine.rhs, restarted (its "
             "last hit, where the rest rule stops it, counted)"), t_scipy,
             found["scipy"])):
        per_run = seconds * 1e3 / len(runs)
        print(f"| {label} | {count[name]} | {largest_error(hits):.1e} s | {seconds:.2f} s | "
              f"{per_run:.2f} ms | {seconds / t_sweep:.1f} |")


if __name__ == "__main__":
    main()
