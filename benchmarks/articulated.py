"""O(n) right-hand sides (issue 22, part 2): the articulated-body recursion against the dense M.

The n-link pendulum on a cart (:mod:`multibody.models.n_link_pendulum_on_cart`)
with links of length 1/n and masses 1/n, hanging with the links at
alternating +0.05 and -0.05 rad, at rest, no cart force. Each case runs in a
fresh Python process (imports done before the clock starts) with a fresh,
empty ``MULTIBODY_CACHE_DIR``, and times:

- describe: ``derive(n)`` (frames, points, velocities, bodies, loads);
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
import numpy as np
n, horizon, formulation = int(sys.argv[1]), float(sys.argv[2]), sys.argv[3]
from multibody import System
from multibody.models.n_link_pendulum_on_cart import derive
c0 = os.times()
t0 = time.perf_counter()
model = derive(n, cart_force=False)
t1 = time.perf_counter()
constants = {mi: 1.0 / n for mi in model.m}
constants.update({li: 1.0 / n for li in model.l[1:]})
constants[model.g] = 9.81
ic = {qi: 0.05 * (-1) ** i for i, qi in enumerate(model.q[1:])}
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
print(json.dumps({"describe": t1 - t0, "form": t2 - t1, "build_integrate": t3 - t2,
                  "total": t3 - t0, "cpu": cpu, "rhs": best,
                  "evaluations": engine.last_stats["evaluations"],
                  "program": len(sys_.equations.program),
                  "explicit": bool(sys_.equations.mass_matrix.is_Identity),
                  "final": [float(v) for v in x[-1, :3]],
                  "load": os.getloadavg()[0]}))
"""


def run_case(n: int, horizon: float, formulation: str) -> dict:
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, MULTIBODY_CACHE_DIR=cache, MULTIBODY_PROGRESS="0")
        done = subprocess.run([sys.executable, "-c", CHILD, str(n), str(horizon), formulation],
                              env=env, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"n={n} {formulation} failed:\n{done.stderr}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def row(r: dict) -> str:
    return (f"| {r['formulation']} | {r['n']} | {r['horizon']:g} | {r['describe']:.2f} | "
            f"{r['form']:.2f} | {r['build_integrate']:.2f} | **{r['total']:.2f}** | "
            f"{r['cpu']:.2f} | "
            f"{r['rhs'] * 1e6:.2f} | {r['evaluations']} | {r['program']} | {r['load']:.1f} |")


HEAD = ("| formulation | n | T (s) | describe (s) | form (s) | build + integrate (s) | "
        "**total (s)** | CPU (s) | rhs (µs) | evaluations | program | load avg |\n"
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cases", nargs="*", default=["32:10", "100:10", "1000:1"],
                        help="n:T, links and integration horizon")
    parser.add_argument("--formulations", nargs="*", default=["dense", "articulated"])
    parser.add_argument("--dense-max", type=int, default=32,
                        help="skip the dense path above this n (minutes)")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    results = []
    print(HEAD, flush=True)
    for case in args.cases:
        n, horizon = case.split(":")
        for formulation in args.formulations:
            if formulation == "dense" and int(n) > args.dense_max:
                continue
            r = run_case(int(n), float(horizon), formulation)
            r.update(n=int(n), horizon=float(horizon), formulation=formulation)
            results.append(r)
            print(row(r), flush=True)
    text = (f"# O(n) right-hand sides: articulated-body recursion vs dense M (issue 22)\n\n"
            f"`python benchmarks/articulated.py {' '.join(argv or sys.argv[1:])}` on "
            f"{os.cpu_count()} cores (shared), {time.strftime('%Y-%m-%d')}; one fresh process "
            "with an empty cache per row (see the module doc). n-link pendulum on a cart, "
            "links and masses 1/n, links at alternating ±0.05 rad.\n\n"
            + HEAD + "\n" + "\n".join(row(r) for r in results) + "\n")
    print(text)
    if args.out:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
