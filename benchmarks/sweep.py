"""Sweep benchmark: 2,000 runs of the seed, in one process, as ratios.

    .venv/bin/python benchmarks/sweep.py [--runs 2000] [--pydy-runs 40] [--out FILE]

Rows (all on the seed: 500 outputs over 20 s, multibody's default
integration, the spring stiffness k swept over 40..80 N/m):

- ``sys.sweep(...)``: the compiled batch from a thread pool (every core);
- a Python loop of ``sys.integrate()`` setting ``k`` each time;
- a loop of PyDy-Cython ``integrate()`` (odeint, PyDy's defaults), timed on
  ``--pydy-runs`` runs and given per run (it takes about 60 ms a run);
- the same sweep on a Dask ``LocalCluster`` (2 worker processes, 1 thread
  each, started before the clock).

The machine's other load matters: run it on an idle machine. PyDy's Cython
generator needs Cython (``pip install 'multibody[bench]'``).
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np


def best(function, repeats: int = 3) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=2000)
    parser.add_argument("--pydy-runs", type=int, default=40)
    parser.add_argument("--no-dask", action="store_true")
    parser.add_argument("--out", help="also write the table (Markdown) to this file")
    args = parser.parse_args(argv)

    from multibody.models import multidof_holonomic
    from multibody.models.multidof_holonomic import derive

    model = derive()
    sys = multidof_holonomic(model)
    k_values = np.linspace(40.0, 80.0, args.runs)
    sys.sweep({"k": k_values[:4]}, progress=False)          # compile, warm the cache

    rows = []
    sweep_seconds = best(lambda: sys.sweep({"k": k_values}, progress=False), 3)
    rows.append(("multibody sys.sweep (threads)", sweep_seconds, args.runs))

    def loop():
        for k in k_values:
            sys.constants[model.k] = k
            sys.integrate()
    loop_seconds = best(loop, 2)
    rows.append(("multibody loop of integrate()", loop_seconds, args.runs))

    pydy_per_run = None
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
        pydy_seconds = best(pydy_loop, 1)
        pydy_per_run = pydy_seconds / args.pydy_runs
        rows.append((f"PyDy-Cython loop of integrate() ({args.pydy_runs} runs timed)",
                     pydy_per_run * args.runs, args.runs))
    except ImportError as error:
        print(f"(no PyDy-Cython row: {error})")

    if not args.no_dask:
        from dask.distributed import Client, LocalCluster

        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          host="127.0.0.1", dashboard_address=None) as cluster, \
                Client(cluster) as client:
            sys.sweep({"k": k_values[:8]}, client=client, progress=False)   # workers load it
            dask_seconds = best(lambda: sys.sweep({"k": k_values}, client=client,
                                                  progress=False), 3)
        rows.append(("multibody sys.sweep on a Dask LocalCluster (2 processes)",
                     dask_seconds, args.runs))

    lines = [(f"Sweep of the seed, {args.runs} runs (k from 40 to 80), "
              f"{platform.machine()}, {__import__('os').cpu_count()} cores, "
              f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}"), "",
             "| how | total | per run | sweep is faster by |", "| --- | --- | --- | --- |"]
    for name, seconds, runs in rows:
        lines.append(f"| {name} | {seconds:.3f} s | {seconds / runs * 1e3:.3f} ms | "
                     f"{seconds / sweep_seconds:.1f}x |")
    text = "\n".join(lines)
    print(text)
    if args.out:
        with open(args.out, "w") as stream:
            stream.write(text + "\n\nCommand: `.venv/bin/python benchmarks/sweep.py`\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
