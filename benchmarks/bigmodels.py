"""Big models (issue 9): from the description to the first integrate(), multibody forming.

Each case runs in a fresh Python process (imports done before the clock
starts) with a fresh, empty ``MULTIBODY_CACHE_DIR``, and times:

- describe: building the model with sympy (frames, points, velocities,
  bodies, loads, a sympy ``System``): ``derive(n)`` of the catalog model;
- form: ``System(...)`` with the unformed model (multibody forms M and f);
- build + integrate: the first ``integrate()`` over 10 s (1001 outputs,
  defaults: DOP853 at rtol = atol = 1e-9), which generates, compiles and
  caches the C, then integrates;
- total: describe + form + build + integrate, the figure of the targets;
- rhs: one right-hand side evaluation, the integration's time divided by its
  evaluations, best of a few warm ``integrate()`` runs (no Python per step);
- program / statements: size of the program and of the generated C.

Usage::

    python benchmarks/bigmodels.py                    # n = 4 ... 100, best of 3
    python benchmarks/bigmodels.py --ns 32 100 --repeats 5 --classic 32
    python benchmarks/bigmodels.py --out benchmarks/BIGMODELS.md

``--classic N`` also times the classic path at those n (``kanes_equations()``
then multibody's CSE code generation): minutes at n = 32.
The machine is shared: every figure is the best of ``--repeats`` runs, and
the load average is recorded with it.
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

HERE = Path(__file__).resolve().parent

CHILD = r"""
import json, os, sys, time
import numpy as np
kind, n, classic = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1"
from multibody import System
from multibody.models.chain_3d import derive as derive_chain
from multibody.models.n_link_pendulum_on_cart import derive as derive_link
from multibody.codegen.program_c import statement_count
t0 = time.perf_counter()
if kind == "n_link":
    model = derive_link(n, formed=classic)
    constants = {mi: 1.0 for mi in model.m}
    constants.update({li: 1.0 for li in model.l[1:]})
    constants[model.g] = 9.81
    ic = {qi: 0.1 for qi in model.q[1:]}
    specifieds = {model.F: 0.0}
else:
    model = derive_chain(n, formed=classic)
    # the catalog's numbers (multibody.models.chain_3d)
    constants = {model.g: 9.81, model.d: 0.05}
    for mi, li, (ixx, iyy, izz, ixy, iyz, izx) in zip(model.m, model.l, model.inertia):
        constants.update({mi: 1.0, li: 1.0, ixx: 0.09, iyy: 0.02, izz: 0.09, ixy: 0.004,
                          iyz: 0.003, izx: 0.002})
    ic = {}
    for i in range(n):
        ic.update(zip(model.q[3 * i:3 * i + 3], (0.1, 0.2, 0.3)))
    specifieds = {}
t1 = time.perf_counter()
sys_ = System(model.kane if classic else model.system, constants=constants,
              specifieds=specifieds, initial_conditions=ic, times=np.linspace(0, 10, 1001))
t2 = time.perf_counter()
sys_.integrate()
t3 = time.perf_counter()
engine = next(iter(sys_._engines.values()))
best = float("inf")
for _ in range(3):
    a = time.perf_counter(); sys_.integrate(); b = time.perf_counter()
    best = min(best, (b - a) / engine.last_stats["evaluations"])
prep = engine._prepare() if sys_.equations.program else None
print(json.dumps({"describe": t1 - t0, "form": t2 - t1, "build_integrate": t3 - t2,
                  "total": t3 - t0, "rhs": best, "evaluations": engine.last_stats["evaluations"],
                  "program": len(sys_.equations.program),
                  "statements": statement_count(prep) if prep else None,
                  "load": os.getloadavg()[0]}))
"""


def run_case(kind: str, n: int, classic: bool) -> dict:
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, MULTIBODY_CACHE_DIR=cache, MULTIBODY_PROGRESS="0")
        done = subprocess.run([sys.executable, "-c", CHILD, kind, str(n), "1" if classic else "0"],
                              env=env, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{kind} n={n} failed:\n{done.stderr}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def best_of(kind: str, n: int, repeats: int, classic: bool = False) -> dict:
    runs = [run_case(kind, n, classic) for _ in range(repeats)]
    best = min(runs, key=lambda r: r["total"])
    out = dict(best)
    for key in ("describe", "form", "build_integrate", "rhs"):
        out[key] = min(r[key] for r in runs)
    out["totals"] = [r["total"] for r in runs]
    out["loads"] = [r["load"] for r in runs]
    return out


def table(results: list) -> str:
    lines = [("| model | n | states | describe (s) | form (s) | build + integrate (s) | "
              "**total (s)** | rhs (µs) | program | C statements | totals of the runs (s) | "
              "load avg |"),
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | --- |"]
    for r in results:
        states = 2 * (r["n"] + 1) if r["kind"] == "n_link" else 6 * r["n"]
        lines.append(
            f"| {r['kind']}{' (classic)' if r['classic'] else ''} | {r['n']} | {states} | "
            f"{r['describe']:.2f} | {r['form']:.2f} | {r['build_integrate']:.2f} | "
            f"**{r['total']:.2f}** | {r['rhs'] * 1e6:.1f} | {r['program']} | "
            f"{r['statements'] or '-'} | {', '.join(f'{t:.2f}' for t in r['totals'])} | "
            f"{', '.join(f'{x:.1f}' for x in r['loads'])} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--ns", type=int, nargs="*", default=[4, 8, 16, 32, 64, 100])
    parser.add_argument("--chain-ns", type=int, nargs="*", default=[4, 8, 16, 32])
    parser.add_argument("--classic", type=int, nargs="*", default=[])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    results = []
    for kind, ns in (("n_link", args.ns), ("chain_3d", args.chain_ns)):
        for n in ns:
            r = best_of(kind, n, args.repeats)
            r.update(kind=kind, n=n, classic=False)
            results.append(r)
            print(table([r]).splitlines()[-1], flush=True)
    for n in args.classic:
        r = best_of("n_link", n, 1, classic=True)
        r.update(kind="n_link", n=n, classic=True)
        results.append(r)
        print(table([r]).splitlines()[-1], flush=True)
    text = (f"# Big models: description to first integrate() (issue 9)\n\n"
            f"`python benchmarks/bigmodels.py {' '.join(argv or sys.argv[1:])}` on "
            f"{os.cpu_count()} cores, {time.strftime('%Y-%m-%d')}; best of {args.repeats} "
            "fresh processes with an empty cache each (see the module doc).\n\n"
            + table(results) + "\n")
    print(text)
    if args.out:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
