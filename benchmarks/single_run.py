"""One seed run against the hand-written C program, at equal accuracy (work-precision).

    .venv/bin/python benchmarks/single_run.py [--out FILE]

The error of a run is the largest difference from a tight reference
(multibody's DOP853 at rtol = atol = 1e-13) over all 500 outputs and states.
The hand-written C program (``reference_c/seed.c``: the equations derived by
hand, Dormand-Prince 5(4), the same step control) is timed at tolerances from
1e-7 to 1e-11; its time at the error of multibody's default ``integrate()`` is
read off that curve (log-log interpolation). The ratio of the two times is the
figure: the cost of multibody's whole call (checks, inputs, the C loop)
against a program that only integrates, at the same accuracy.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def best_of(function, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out")
    args = parser.parse_args(argv)
    from multibody.models import multidof_holonomic

    sys = multidof_holonomic()
    reference = sys.integrate(method="DOP853", rtol=1e-13, atol=1e-13, max_steps=None)
    ours = sys.integrate()
    ours_error = np.abs(ours - reference).max()
    ours_time = best_of(sys.integrate, 200)
    method = next(iter(sys._engines.values())).last_stats["method"]

    compiler = shutil.which("cc") or shutil.which("gcc")
    build = Path(tempfile.mkdtemp(prefix="mb-bench-single-"))
    exe = build / "seed"
    subprocess.run([compiler, "-O2", "-o", str(exe), str(HERE / "reference_c" / "seed.c"),
                    "-lm"], check=True)
    rows = []
    for tol in 10.0 ** -np.arange(7.0, 11.01, 0.25):
        out = subprocess.run([str(exe), "--tol", f"{tol:.17g}", "200"], check=True,
                             capture_output=True, text=True).stdout.splitlines()
        seconds = float(out[0].split()[1])
        trajectory = np.array([line.split() for line in out[2:]], dtype=float)[:, 1:]
        rows.append((tol, np.abs(trajectory - reference).max(), seconds))
    shutil.rmtree(build, ignore_errors=True)
    errors = np.array([r[1] for r in rows])
    seconds = np.array([r[2] for r in rows])
    order = np.argsort(errors)
    c_time = float(np.exp(np.interp(np.log(ours_error), np.log(errors[order]),
                                    np.log(seconds[order]))))
    lines = [f"Seed, one integrate(), {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}", "",
             "| run | tolerance | max error vs reference | time |", "| --- | --- | --- | --- |",
             (f"| multibody integrate() default ({method}) | 1e-9 | {ours_error:.2e} | "
              f"{ours_time * 1e3:.3f} ms |")]
    lines += [f"| hand-written C, DOPRI5 | {tol:.2e} | {err:.2e} | {sec * 1e3:.3f} ms |"
              for tol, err, sec in rows]
    lines += ["", (f"Hand-written C at multibody's error ({ours_error:.2e}), interpolated: "
                   f"{c_time * 1e3:.3f} ms; multibody / C = {ours_time / c_time:.2f}")]
    text = "\n".join(lines)
    print(text)
    if args.out:
        command = "`.venv/bin/python benchmarks/single_run.py`"
        Path(args.out).write_text(f"{text}\n\nCommand: {command}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
