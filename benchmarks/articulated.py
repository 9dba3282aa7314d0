"""O(n) right-hand sides (issue 22, part 2): the articulated-body recursion against the dense M.

The n-link pendulum on a cart (:mod:`multibody.models.n_link_pendulum_on_cart`)
with links of length 1/n and masses 1/n, hanging with the links at
alternating +0.05 and -0.05 rad, at rest, no cart force. Each case runs in a
fresh Python process (imports done before the clock starts) with a fresh,
empty ``MULTIBODY_CACHE_DIR``, and times:

- describe: ``derive(n, v2pt=...)`` (frames, points, velocities, bodies,
  loads), SymPy's own work. ``--descriptions located`` (the default) only
  locates the points (``locatenew``) and leaves their velocities to be found
  from the positions; ``v2pt`` sets each with ``v2pt_theory``, which SymPy
  builds in O(n^2) (each point's velocity sums all the links before it);
  ``joints`` is the same model as a sympy ``System`` of joints: a
  ``PrismaticJoint`` cart and ``PinJoint`` links whose angles are relative to
  the link before (the same hanging state, its absolute angles converted);
- its CPU: the describe stage's CPU time (SymPy alone, the load aside);
- form: ``System(..., formulation=...)`` (multibody forms the equations);
- build + integrate: the first ``integrate()`` over ``T`` (101 outputs per
  second, defaults: DOP853 at rtol = atol = 1e-9), which generates, compiles
  and caches the C, then integrates;
- total: describe + form + build + integrate, the figure of the targets;
- CPU: the CPU time of that total, the process's and its compilers' (the
  machine is shared: the wall-clock figures swell with its load, this less);
- rhs: one right-hand side, the integration's time over its evaluations, best
  of 3 warm ``integrate()`` runs (no Python per step).

The targets (issue 22): rhs at n = 100 <= 15 µs; n = 100 to a 10 s
integrate() <= 15 s; n = 1000 to a 1 s integrate() <= 60 s.

Usage::

    python benchmarks/articulated.py                      # the three targets, both paths
    python benchmarks/articulated.py --cases 100:10 --formulations articulated
    python benchmarks/articulated.py --cases 1000:1 --formulations articulated \
        --descriptions located v2pt                       # SymPy's share, both ways
    python benchmarks/articulated.py --cases 32:10 100:10 --descriptions joints
    python benchmarks/articulated.py --out benchmarks/ARTICULATED.md
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CHILD = r"""
import json, os, sys, time
from types import SimpleNamespace
import numpy as np
import sympy as sm
import sympy.physics.mechanics as me
n, horizon, formulation, how = int(sys.argv[1]), float(sys.argv[2]), sys.argv[3], sys.argv[4]
from multibody import System
from multibody.models.n_link_pendulum_on_cart import derive


def joints(n):
    # The same cart and links as a sympy System of joints: a PrismaticJoint
    # cart, PinJoint links (angles relative to the link before), each link's
    # mass at its far end (a rigid body with no inertia of its own).
    q, u = me.dynamicsymbols(f"q0:{n + 1}"), me.dynamicsymbols(f"u0:{n + 1}")
    m, l, g = sm.symbols(f"m0:{n + 1}"), sm.symbols(f"l1:{n + 1}"), sm.Symbol("g")
    ground = me.RigidBody("ground")
    system = me.System.from_newtonian(ground)

    def body(name, mass):
        frame, centre = me.ReferenceFrame(f"{name}_frame"), me.Point(f"{name}_centre")
        return me.RigidBody(name, centre, frame, mass, (me.inertia(frame, 0, 0, 0), centre))
    parent = body("cart", m[0])
    system.add_joints(me.PrismaticJoint("slider", ground, parent, q[0], u[0],
                                        joint_axis=ground.frame.x))
    for i in range(1, n + 1):
        link = body(f"link{i}", m[i])
        system.add_joints(me.PinJoint(f"J{i}", parent, link, q[i], u[i],
                                      child_point=l[i - 1] * link.frame.y,
                                      joint_axis=parent.frame.z))
        parent = link
    system.apply_uniform_gravity(-g * ground.frame.y)
    return SimpleNamespace(q=q, m=m, l=(None, *l), g=g, system=system)


c0 = os.times()
t0 = time.perf_counter()
model = joints(n) if how == "joints" else derive(n, cart_force=False, v2pt=how == "v2pt")
t1 = time.perf_counter()
c1 = os.times()
constants = {mi: 1.0 / n for mi in model.m}
constants.update({li: 1.0 / n for li in model.l[1:]})
constants[model.g] = 9.81
angles = [0.05 * (-1) ** i for i in range(n)]      # absolute: from straight down
if how == "joints":     # each PinJoint's angle is from the link before
    angles = [a - b for a, b in zip(angles, [0.0] + angles[:-1])]
ic = dict(zip(model.q[1:], angles))
sys_ = System(model.system, constants=constants, initial_conditions=ic,
              times=np.linspace(0.0, horizon, int(round(100 * horizon)) + 1),
              formulation=formulation)
t2 = time.perf_counter()
x = sys_.integrate()
t3 = time.perf_counter()
c3 = os.times()
cpu = (c3.user + c3.system + c3.children_user + c3.children_system
       - c0.user - c0.system - c0.children_user - c0.children_system)
engine = next(iter(sys_._engines.values()))
best = float("inf")
repeats = 3 if t3 - t2 < 20 else 1
for _ in range(repeats):
    a = time.perf_counter(); y = sys_.integrate(); b = time.perf_counter()
    best = min(best, (b - a) / engine.last_stats["evaluations"])
print(json.dumps({"describe": t1 - t0,
                  "describe_cpu": c1.user + c1.system - c0.user - c0.system,
                  "form": t2 - t1, "build_integrate": t3 - t2,
                  "total": t3 - t0, "cpu": cpu, "rhs": best,
                  "evaluations": engine.last_stats["evaluations"],
                  "program": len(sys_.equations.program),
                  "explicit": bool(sys_.equations.mass_matrix.is_Identity),
                  "final": [float(v) for v in x[-1, :3]],
                  "load": os.getloadavg()[0]}))
"""


def run_case(n: int, horizon: float, formulation: str, description: str = "located") -> dict:
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, MULTIBODY_CACHE_DIR=cache, MULTIBODY_PROGRESS="0")
        done = subprocess.run([sys.executable, "-c", CHILD, str(n), str(horizon), formulation,
                               description],
                              env=env, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"n={n} {formulation} failed:\n{done.stderr}")
    return json.loads(done.stdout.strip().splitlines()[-1])


COLUMNS = [("formulation", "formulation", "{}"), ("description", "description", "{}"),
           ("n", "n", "{}"), ("T (s)", "horizon", "{:g}"), ("describe (s)", "describe", "{:.2f}"),
           ("its CPU (s)", "describe_cpu", "{:.2f}"), ("form (s)", "form", "{:.2f}"),
           ("build + integrate (s)", "build_integrate", "{:.2f}"),
           ("**total (s)**", "total", "**{:.2f}**"), ("CPU (s)", "cpu", "{:.2f}"),
           ("rhs (µs)", "rhs_us", "{:.2f}"), ("evaluations", "evaluations", "{}"),
           ("program", "program", "{}"), ("load avg", "load", "{:.1f}")]


def row(r: dict) -> str:
    r = dict(r, rhs_us=r["rhs"] * 1e6)
    return "| " + " | ".join(fmt.format(r[key]) for _, key, fmt in COLUMNS) + " |"


HEAD = ("| " + " | ".join(title for title, _, _ in COLUMNS) + " |\n| "
        + " | ".join("---" if i < 2 else "---:" for i in range(len(COLUMNS))) + " |")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cases", nargs="*", default=["32:10", "100:10", "1000:1"],
                        help="n:T, links and integration horizon")
    parser.add_argument("--formulations", nargs="*", default=["dense", "articulated"])
    parser.add_argument("--descriptions", nargs="*", default=["located"],
                        choices=["located", "v2pt", "joints"],
                        help="points only located (velocities from the positions), "
                             "v2pt_theory, or a sympy System of joints (PrismaticJoint "
                             "cart, PinJoint links: relative angles)")
    parser.add_argument("--dense-max", type=int, default=32,
                        help="skip the dense path above this n (minutes)")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    results = []
    print(HEAD, flush=True)
    for case in args.cases:
        n, horizon = case.split(":")
        for description in args.descriptions:
            for formulation in args.formulations:
                if formulation == "dense" and int(n) > args.dense_max:
                    continue
                r = run_case(int(n), float(horizon), formulation, description)
                r.update(n=int(n), horizon=float(horizon), formulation=formulation,
                         description=description)
                results.append(r)
                print(row(r), flush=True)
    text = (f"# O(n) right-hand sides: articulated-body recursion vs dense M (issue 22)\n\n"
            f"`python benchmarks/articulated.py {' '.join(argv or sys.argv[1:])}` on "
            f"{os.cpu_count()} cores (shared), {time.strftime('%Y-%m-%d %H:%M')}, load average "
            f"{os.getloadavg()[0]:.1f} at the end; one fresh process "
            "with an empty cache per row (see the module doc). n-link pendulum on a cart, "
            "links and masses 1/n, links at alternating ±0.05 rad.\n\n"
            + HEAD + "\n" + "\n".join(row(r) for r in results) + "\n")
    print(text)
    if args.out:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
