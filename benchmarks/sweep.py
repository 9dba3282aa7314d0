"""Sweep benchmark: 2,000 runs of the seed, in one process, as ratios side by side.

    .venv/bin/python benchmarks/sweep.py [--runs 2000] [--pydy-runs 40] [--repeats 5]
                                         [--no-dask] [--out FILE]

Rows (all on the seed: 500 outputs over 20 s, multibody's default
integration, the spring stiffness k swept over 40..80 N/m):

- ``sys.sweep(...)``: the compiled batch (DOP853 runs four at a time,
  integrators/lanes.c) from a thread pool (every core), and on one thread;
- a Python loop of ``sys.integrate()`` setting ``k`` each time;
- a loop of PyDy-Cython ``integrate()`` (odeint, PyDy's defaults), timed on
  ``--pydy-runs`` runs and scaled per run (it takes about 60 ms a run);
- the same sweep on a Dask ``LocalCluster`` (2 worker processes, 1 thread
  each, started before the clock).

The sweep and the loop are timed in turns (``--repeats`` rounds, the best of
each kept), so they see the same load; the load averages (``os.getloadavg``)
before and after are printed with the table. The ratios are what to read on
a shared machine, and the CPU time per run (the process's, all its threads:
what the work costs, whatever the load). PyDy's Cython generator needs Cython
(``pip install 'multibody[bench]'``).
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

#: The CPU time (every thread of this process) of the calls timed, best of each row.
CPU: dict[str, float] = {}


def timed(function, row: str = "") -> float:
    """Wall seconds of ``function()``; its CPU seconds go to CPU[row] (the best)."""
    start, cpu = time.perf_counter(), time.process_time()
    function()
    seconds = time.perf_counter() - start
    if row:
        CPU[row] = min(CPU.get(row, np.inf), time.process_time() - cpu)
    return seconds


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=2000)
    parser.add_argument("--pydy-runs", type=int, default=40)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--no-dask", action="store_true")
    parser.add_argument("--out", help="also write the table (Markdown) to this file")
    args = parser.parse_args(argv)

    from multibody.integrators.simulation import prepare
    from multibody.models import multidof_holonomic
    from multibody.models.multidof_holonomic import derive

    model = derive()
    sys = multidof_holonomic(model)
    engine = prepare(sys, warn=False)[4]
    engine.wait_optimized(600)                # time the optimized library, never the quick one
    # The first sweep builds the batch library (the model over four runs at
    # once, CEngine.batch_library; cached): timed here, before the clock.
    start = time.perf_counter()
    lanes = engine.batch_library().mb_batch_lanes()
    batch_build = time.perf_counter() - start
    k_values = np.linspace(40.0, 80.0, args.runs)
    sys.sweep({"k": k_values[:8]}, progress=False)          # warm: threads, imports
    load_before = os.getloadavg()

    def loop():
        for k in k_values:
            sys.constants[model.k] = k
            sys.integrate()

    best = {"sweep": np.inf, "sweep1": np.inf, "loop": np.inf}
    for _ in range(args.repeats):               # in turns: each sees the same load
        best["sweep"] = min(best["sweep"],
                            timed(lambda: sys.sweep({"k": k_values}, progress=False), "sweep"))
        best["sweep1"] = min(best["sweep1"], timed(
            lambda: sys.sweep({"k": k_values}, progress=False, n_jobs=1), "sweep1"))
        best["loop"] = min(best["loop"], timed(loop, "loop"))
    sweep_seconds = best["sweep"]
    rows = [(f"multibody sys.sweep ({os.cpu_count()} threads)", sweep_seconds, "sweep"),
            ("multibody sys.sweep (n_jobs=1)", best["sweep1"], "sweep1"),
            ("multibody loop of integrate()", best["loop"], "loop")]

    try:
        import Cython  # noqa: F401
        from pydy.system import System as PyDySystem

        pydy = PyDySystem(model.kane, constants=dict(sys.constants),
                          specifieds=dict(sys.specifieds),
                          initial_conditions=dict(sys.initial_conditions), times=sys.times)
        pydy.generate_ode_function(generator="cython")

        def pydy_loop():
            for k in k_values[:args.pydy_runs]:
                pydy.constants[model.k] = k
                pydy.integrate()
        pydy_seconds = timed(pydy_loop, "pydy") / args.pydy_runs * args.runs
        CPU["pydy"] *= args.runs / args.pydy_runs
        rows.append((f"PyDy-Cython loop of integrate() ({args.pydy_runs} runs timed, scaled)",
                     pydy_seconds, "pydy"))
    except ImportError as error:
        print(f"(no PyDy-Cython row: {error})")

    if not args.no_dask:
        from dask.distributed import Client, LocalCluster

        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          host="127.0.0.1", dashboard_address=None) as cluster, \
                Client(cluster) as client:
            sys.sweep({"k": k_values[:8]}, client=client, progress=False)   # workers load it
            dask_seconds = min(timed(lambda: sys.sweep({"k": k_values}, client=client,
                                                       progress=False)) for _ in range(3))
        rows.append(("multibody sys.sweep on a Dask LocalCluster (2 processes)", dask_seconds,
                     ""))
    load_after = os.getloadavg()

    def loads(values) -> str:
        return ", ".join(f"{v:.2f}" for v in values)

    lines = [(f"Sweep of the seed, {args.runs} runs (k from 40 to 80), "
              f"{platform.machine()}, {os.cpu_count()} cores, {lanes} runs per batch step, "
              f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; load average "
              f"{loads(load_before)} before, {loads(load_after)} after; the batch "
              f"library loaded or built (the first sweep's) in {batch_build:.2f} s"), "",
             "| how | total | per run | the sweep is faster by | CPU per run (this process) |",
             "| --- | --- | --- | --- | --- |"]
    for name, seconds, row in rows:
        cpu = f"{CPU[row] / args.runs * 1e3:.3f} ms" if row in CPU else "(other processes)"
        lines.append(f"| {name} | {seconds:.3f} s | {seconds / args.runs * 1e3:.3f} ms | "
                     f"{seconds / sweep_seconds:.1f}x | {cpu} |")
    text = "\n".join(lines)
    print(text)
    if args.out:
        with open(args.out, "w") as stream:
            stream.write(text + "\n\nCommand: `.venv/bin/python benchmarks/sweep.py`\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
