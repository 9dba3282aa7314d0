"""What writing outputs atomically costs: a plain write against multibody.atomic's.

    PYTHONPATH=src .venv/bin/python benchmarks/atomic_writes.py [--dir .] [--repeats 9]

Rewrites a trajectory CSV (the seed's 20 s at 1000 outputs per second, as
``Trajectory.to_csv`` writes it) and a viewer page (the seed's, about
0.7 MB) in ``--dir`` (a real disk: on tmpfs the fsync costs nothing),
``--repeats`` times each way, and prints the median seconds as a markdown
table. ``plain`` writes to the path as before; ``atomic`` is what
multibody does now: a mkstemp file beside it, fsync, ``os.replace``, fsync
of the folder.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np


def cases():
    from multibody.models.multidof_holonomic import derive, multidof_holonomic
    from multibody.viz.seed_scene import scene

    model = derive()
    system = multidof_holonomic(model)
    system.times = np.linspace(0.0, 20.0, 20_001)
    system.integrate()
    frame = system.results.to_dataframe()
    page = scene(model, system).to_html()
    return {
        "trajectory CSV": (".csv", lambda path: frame.to_csv(path, float_format="%.17g")),
        "viewer page": (".html", lambda path: Path(path).write_text(page, encoding="utf-8")),
    }


def main() -> None:
    from multibody.atomic import atomic_path

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dir", type=Path, default=Path.cwd())
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args()
    print("| file | size | plain [s] | atomic [s] |\n| --- | --- | --- | --- |")
    with tempfile.TemporaryDirectory(dir=args.dir) as folder:
        for name, (suffix, write) in cases().items():
            target = Path(folder) / f"out{suffix}"

            def atomic(path, write=write):
                with atomic_path(path) as temporary:
                    write(temporary)

            times = {}
            for how, run in (("plain", write), ("atomic", atomic)):
                spent = []
                for _ in range(args.repeats):
                    start = time.perf_counter()
                    run(target)
                    spent.append(time.perf_counter() - start)
                times[how] = statistics.median(spent)
            size = target.stat().st_size / 1e6
            print(f"| {name} | {size:.1f} MB | {times['plain']:.4f} | {times['atomic']:.4f} |")


if __name__ == "__main__":
    main()
