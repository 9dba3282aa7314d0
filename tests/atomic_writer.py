"""A process that rewrites one kind of output file, for the kill -9 and full-disk tests.

``python atomic_writer.py KIND FOLDER REFERENCES``: KIND is csv, netcdf, png
or html. It writes version 0 (the old file) to ``FOLDER/out.EXT`` and prints
one JSON line: the SHA-256 and size of both versions (each written once, the
same way, into REFERENCES; version 1 is a quarter larger or more) and how
long one write took. Then, for each line on stdin:

- ``rewrite``: forks a child that rewrites the file, version 1, 0, 1, ...,
  until it is killed; prints the child's pid; the next line, ``reap``, waits
  for it.
- ``limit N``: forks a child that rewrites it (version 1) once with writes
  past N bytes refused (RLIMIT_FSIZE: what a full disk does to a write);
  prints ``error ERRNO`` (an OSError, as wanted) or ``wrote``.
- ``once PATH``: the same, without a limit, to PATH (on a disk that fills up).

Everything is prepared before the first fork, so a child does nothing but
write through multibody's own functions.
"""

from __future__ import annotations

import hashlib
import json
import os
import resource
import signal
import sys
import time
from pathlib import Path

import numpy as np

EXTENSIONS = {"csv": ".csv", "netcdf": ".nc", "png": ".png", "html": ".html"}


def writers(kind: str):
    """Two functions, each writing one version of a KIND file to the path it is given."""
    if kind == "csv":
        import sympy.physics.mechanics as me

        from multibody.results import Trajectory

        runs = []
        for count in (40_000, 50_000):
            times = np.linspace(0.0, 10.0, count)
            states = np.sin(np.outer(times, [1.0, 2.0, 3.0, 4.0]) + 0.1)
            runs.append(Trajectory(times, states, tuple(me.dynamicsymbols("a b c d"))))
        return [run.to_csv for run in runs]
    if kind in ("netcdf", "png"):
        import xarray as xr

        from multibody.ensemble.files import plot_final_states, save_netcdf

        rng = np.random.default_rng(7)
        sets = []
        for version in range(2):
            shown = [f"q{i}" for i in range(8 + 2 * version)]
            n = 300 if kind == "netcdf" else 3000
            values = {name: (("run", "time"), rng.normal(size=(n, 2000 if kind == "netcdf"
                                                                 else 1)))
                      for name in shown}
            sets.append(xr.Dataset(
                {**values, "k": ("run", rng.uniform(1, 2, n)),
                 "status": ("run", ["success"] * n)},
                attrs={"parameters": ["k"], "coordinate_names": shown, "grid": 0,
                       "version": version}))
        if kind == "netcdf":
            return [lambda path, d=d: save_netcdf(d, path) for d in sets]
        import matplotlib

        matplotlib.use("Agg")
        return [lambda path, d=d: plot_final_states(d, path) for d in sets]
    if kind == "html":
        import sympy.physics.mechanics as me

        from multibody.viz import Scene
        from multibody.viz.shapes import Sphere
        from multibody.viz.visualization_frame import VisualizationFrame

        q = me.dynamicsymbols("q")
        N = me.ReferenceFrame("N")
        A = N.orientnew("A", "Axis", (q, N.z))
        O = me.Point("O")
        times = np.linspace(0, 200, 20_001)
        scene = Scene(N, O, VisualizationFrame("bob", A, O.locatenew("P", -A.y), Sphere(0.1)),
                      times=times, states_symbols=[q],
                      states_trajectories=np.sin(3 * times)[:, None], name="swing")
        pages = [scene.to_html(max_frames=frames) for frames in (8_000, 20_001)]

        def write(version):
            def save(path):
                scene.to_html = lambda **options: pages[version]   # the page made once
                scene.save_html(path)
            return save
        return [write(0), write(1)]
    raise SystemExit(f"unknown kind {kind!r}")


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def main() -> None:
    kind, folder, references = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3])
    write = writers(kind)
    target = folder / f"out{EXTENSIONS[kind]}"
    hashes, sizes = [], []
    for version in range(2):
        reference = references / f"{version}{EXTENSIONS[kind]}"
        start = time.perf_counter()
        write[version](reference)
        seconds = time.perf_counter() - start
        hashes.append(digest(reference))
        sizes.append(reference.stat().st_size)
    write[0](target)
    print(json.dumps({"hashes": hashes, "sizes": sizes, "seconds": seconds,
                      "size": target.stat().st_size}), flush=True)
    child = None
    for line in sys.stdin:
        command = line.split()
        if command[0] == "rewrite":
            child = os.fork()
            if child == 0:
                version = 1
                while True:
                    write[version](target)
                    version = 1 - version
            print(child, flush=True)
        elif command[0] == "reap":
            os.waitpid(child, 0)
            print("reaped", flush=True)
        elif command[0] in ("limit", "once"):
            child = os.fork()
            if child == 0:
                path = target
                if command[0] == "limit":
                    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)   # EFBIG, as ENOSPC would be
                    resource.setrlimit(resource.RLIMIT_FSIZE, (int(command[1]),) * 2)
                else:
                    path = Path(command[1])
                try:
                    write[1](path)
                except OSError as error:
                    os._exit(100 + (error.errno or 0))
                os._exit(0)
            _, status = os.waitpid(child, 0)
            code = os.waitstatus_to_exitcode(status)
            print(f"error {code - 100}" if code >= 100 else "wrote", flush=True)


if __name__ == "__main__":
    main()
