"""Work-precision: error against time for each method on each problem with a known answer.

Run from the repository root (about 25 minutes on a shared 2-core machine)::

    .venv/bin/python benchmarks/work_precision.py --out benchmarks/WORK_PRECISION.md
    .venv/bin/python benchmarks/work_precision.py --quick     # fewer tolerances and repeats

For every problem of ``benchmarks/problems.py`` (and the seed against a tight
reference), every method at several tolerances (rtol = atol), it measures the
largest error over all output times and states (against the exact answer;
for the pendulum chain the drift of its energy) and the time of
``integrate()`` with the code built (best of repeats, in this process). PyDy
0.9.4's default (``odeint``, rtol = atol = 1.49e-8) is the row to beat; the
column "max / PyDy" is our error over PyDy's at the same problem, and
"envelope" is the largest, over the output times, of our error over the
largest PyDy error up to that time (below 1: at every output time we are no
further off than PyDy has been by then).

Runs may take up to 2 million steps (the default limit is 200 000). The stiff
problems run the implicit methods only (an explicit method needs
millions of steps there; see ``benchmarks/stiff.py`` for those figures).
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import problems  # noqa: E402

TOLERANCES = (1e-6, 1e-8, 1e-9, 1e-10, 1e-12)
QUICK_TOLERANCES = (1e-6, 1e-9, 1e-12)
EXPLICIT = ("auto", "RK45", "DOP853", "Radau")
#: Above the default 200 000 (the k = 1e8 spring needs 480 000 Radau steps at
#: 1e-9), bounded so a hopeless tolerance fails in reasonable time.
MAX_STEPS = 2_000_000
STIFF = ("auto", "Radau", "LSODA", "BDF")


def best_time(function, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def seed_problem() -> problems.Problem:
    """The seed (its own inputs) against DOP853 at rtol = atol = 1e-13 on the NumPy engine."""
    from multibody.models import multidof_holonomic
    from multibody.models.multidof_holonomic import derive, seed_inputs

    model = derive()
    reference = multidof_holonomic(model)
    reference.backend = "numpy"
    tight = reference.integrate(method="DOP853", rtol=1e-13, atol=1e-13)
    system = multidof_holonomic(model)
    return problems.Problem("seed vs tight reference", system, tight,
                            {(model.F, model.T): seed_inputs})


def measure(problem, methods, tolerances, repeats, pydy: bool):
    rows = []
    pydy_errors = None
    if pydy:
        pydy_system = problem.pydy_system()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            x = pydy_system.integrate()
            elapsed = best_time(pydy_system.integrate, max(1, repeats // 2))
        pydy_errors = problem.errors(x).max(axis=1)
        rows.append(("PyDy default (odeint)", 1.49e-8, float(pydy_errors.max()), elapsed, 1.0,
                     1.0, ""))
    system = problem.system
    for method in methods:
        for tol in tolerances:
            def run():
                return system.integrate(method=method, rtol=tol, atol=tol, progress=False,
                                        max_steps=MAX_STEPS)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                try:
                    x = run()
                except Exception as error:  # a failed run is a row too
                    reason = str(error).split(": ", 1)[-1].split(" (")[0]
                    rows.append((method, tol, float("nan"), float("nan"), float("nan"),
                                 float("nan"), f"{type(error).__name__}: {reason}"))
                    continue
                elapsed = best_time(run, repeats)
            engine = next(iter(system._engines.values()))
            stats = getattr(engine, "last_stats", None) or {}
            errors = problem.errors(x).max(axis=1)
            ratio = envelope = float("nan")
            if pydy_errors is not None:
                ratio = errors.max() / pydy_errors.max()
                running = np.maximum.accumulate(pydy_errors)
                envelope = float(np.max(errors / np.maximum(running, 1e-15)))
            note = f"{stats['steps']} steps" if "steps" in stats else ""
            if stats and "then" in stats.get("method", ""):
                note += f", {stats['method']} from t = {stats['stiff_at']:.3g}"
            rows.append((method, tol, float(errors.max()), elapsed, ratio, envelope, note))
    return rows


def _number(value: float, form: str) -> str:
    return "-" if not np.isfinite(value) else form.format(value)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="3 tolerances, fewer repeats")
    parser.add_argument("--out", type=Path, help="write the markdown tables here")
    args = parser.parse_args(argv)
    tolerances = QUICK_TOLERANCES if args.quick else TOLERANCES
    repeats = 3 if args.quick else 5
    cases = [(p, EXPLICIT, True) for p in problems.exact_problems()]
    cases.append((seed_problem(), EXPLICIT, True))
    cases.append((problems.stiff_link(), STIFF, False))
    cases.append((problems.stiff_spring(), ("Radau", "auto"), False))
    lines = ["# Work-precision: error against time", "",
             (f"`{' '.join(['benchmarks/work_precision.py'] + (argv or sys.argv[1:]))}` on "
              f"{platform.machine()}, Python {platform.python_version()}, "
              f"{time.strftime('%Y-%m-%d')}. The machine is shared (2 cores): times are the best "
              "of repeats and move by up to 2x between runs; errors do not move."), "",
             ("Error: the largest over all output times and states of |x - exact| (for the "
              "pendulum chain, |E(t) - E(0)|); time: `integrate()` with the code built."), ""]
    for problem, methods, pydy in cases:
        print(f"{problem.name} ...", file=sys.stderr, flush=True)
        rows = measure(problem, methods, tolerances, repeats, pydy)
        lines += [f"## {problem.name}", "",
                  "| method | rtol = atol | max error | time | max / PyDy | envelope | |",
                  "| --- | --- | --- | --- | --- | --- | --- |"]
        for method, tol, error, elapsed, ratio, envelope, note in rows:
            cells = [method, f"{tol:.3g}", _number(error, "{:.2e}"),
                     _number(elapsed * 1e3, "{:.3g} ms"), _number(ratio, "{:.3g}"),
                     _number(envelope, "{:.3g}"), note]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    text = "\n".join(lines)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
