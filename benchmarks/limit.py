"""One seed run against the hand-written C of ``../shared/limit/``, at equal accuracy.

    .venv/bin/python benchmarks/limit.py [--limit DIR] [--repeats N] [--out FILE]

``limit.c`` (the seed's equations derived by hand: 3 ``sincos``, one
division; Dormand-Prince 5(4) with dense output) is compiled here (``-O2
-shared -fPIC -DLIMIT_NO_MAIN``, into a temporary directory) and called
through ctypes in this process, with the same outputs as multibody's run:
the 500 times of the tight reference ``multidof_reference_tight_DOP853.csv``
(SciPy's DOP853 at 1e-13) and the seed's sinusoidal inputs. The error of a
run is its largest difference from that reference over all outputs and
states. Both are timed (best of N) over a range of tolerances
(work-precision); the hand-written time at the error of multibody's default
``integrate()`` is read off its curve (log-log interpolation) and the ratio
of the two times is the figure (target <= 1.1). Also measured: Python
around the C loop (``integrate()`` minus the loop's own wall time, target
<= 30 us: best of N between the hand-written runs, and best of 5 N in a loop
of ``integrate()`` alone) and one right-hand side per call, generated against hand-written,
both called through a function pointer from the same C timing loop over the
reference's 500 states.
"""

from __future__ import annotations

import argparse
import ctypes
import os
import platform
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
# ../shared/limit beside the repository (or beside a worktree's parent folder)
DEFAULT_LIMIT = next((d for d in (HERE.parent.parent / "shared" / "limit",
                                  HERE.parent.parent.parent / "shared" / "limit")
                      if (d / "limit.c").exists()), HERE.parent.parent / "shared" / "limit")
TOLERANCES = 10.0 ** -np.arange(7.0, 11.51, 0.25)
BLOCK = 10   # calls in a row of one program, between the other's

# One right-hand side per call: ``calls`` evaluations cycling over ``n``
# states, through a pointer (no inlining into the timing loop); best of
# ``runs``, in ns per call.
_RHS_TIMER = r"""
#include <time.h>
typedef int (*mb_rhs_fn)(double, const double *, const double *, const double *,
                         const double *, double *);
typedef void (*limit_rhs_fn)(double, const double *, double *);
static double now(void) { struct timespec s; clock_gettime(CLOCK_MONOTONIC, &s);
                          return s.tv_sec * 1e9 + s.tv_nsec; }
double time_mb(mb_rhs_fn f, int n, const double *t, const double *x, const double *p,
               const double *k, const double *r, long calls, int runs, double *sink)
{
    double best = 1e300, out[64];
    for (int run = 0; run < runs; ++run) {
        double start = now();
        for (long c = 0, i = 0; c < calls; ++c) {
            f(t[i], x + 6 * i, p, k, r, out);
            *sink += out[3] + out[5];
            if (++i == n) i = 0;
        }
        double ns = (now() - start) / calls;
        if (ns < best) best = ns;
    }
    return best;
}
double time_limit(limit_rhs_fn f, int n, const double *t, const double *x, long calls,
                  int runs, double *sink)
{
    double best = 1e300, out[6];
    for (int run = 0; run < runs; ++run) {
        double start = now();
        for (long c = 0, i = 0; c < calls; ++c) {
            f(t[i], x + 6 * i, out);
            *sink += out[3] + out[5];
            if (++i == n) i = 0;
        }
        double ns = (now() - start) / calls;
        if (ns < best) best = ns;
    }
    return best;
}
"""


def _ptr(a: np.ndarray) -> ctypes.c_void_p:
    return a.ctypes.data_as(ctypes.c_void_p)


def _compile(compiler: str, source: Path, target: Path) -> ctypes.CDLL:
    subprocess.run([compiler, "-O2", "-shared", "-fPIC", "-DLIMIT_NO_MAIN", "-o", str(target),
                    str(source), "-lm"], check=True)
    return ctypes.CDLL(str(target))


def best_of(function, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def at_error(errors: np.ndarray, seconds: np.ndarray, error: float) -> float:
    """Time at ``error`` on a work-precision curve (log-log, errors sorted)."""
    order = np.argsort(errors)
    return float(np.exp(np.interp(np.log(error), np.log(errors[order]),
                                  np.log(seconds[order]))))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--limit", default=str(DEFAULT_LIMIT),
                        help="directory with limit.c and the tight reference")
    parser.add_argument("--repeats", type=int, default=200, help="best of N (default 200)")
    parser.add_argument("--out")
    args = parser.parse_args(argv)
    limit = Path(args.limit)
    table = np.loadtxt(limit / "multidof_reference_tight_DOP853.csv", delimiter=",",
                       skiprows=1)
    times, reference = np.ascontiguousarray(table[:, 0]), table[:, 1:]

    from multibody.models import multidof_holonomic

    system = multidof_holonomic()
    system.times = times
    system.integrate()
    engine = next(iter(system._engines.values()))
    engine.wait_optimized()   # the gcc library, not the quick first one
    ours = system.integrate()
    stats = dict(engine.last_stats)
    ours_error = float(np.abs(ours - reference).max())

    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        raise SystemExit("no C compiler (cc or gcc) on PATH")
    build = Path(tempfile.mkdtemp(prefix="mb-bench-limit-"))
    try:
        lib = _compile(compiler, limit / "limit.c", build / "liblimit.so")
        timer_c = build / "timer.c"
        timer_c.write_text(_RHS_TIMER)
        timer = _compile(compiler, timer_c, build / "libtimer.so")
        lib.limit_integrate.restype = ctypes.c_int
        lib.limit_integrate.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p,
                                        ctypes.c_void_p, ctypes.c_double, ctypes.c_double,
                                        ctypes.c_void_p]
        x0 = np.ascontiguousarray(reference[0])
        out = np.empty((len(times), 6))
        counts = np.zeros(3, dtype=np.dtype(f"i{ctypes.sizeof(ctypes.c_long)}"))
        args_c = (_ptr(x0), len(times), _ptr(times), _ptr(out))
        c_rows = []
        for tol in TOLERANCES:
            if lib.limit_integrate(*args_c, float(tol), float(tol), _ptr(counts)) != 0:
                raise RuntimeError(f"limit_integrate failed at tolerance {tol:g}")
            c_rows.append([tol, int(counts[0]), float(np.abs(out - reference).max()), np.inf])

        # Interleaved in blocks, so that both see the same load of a shared
        # machine and each its own warm caches: per block BLOCK default
        # integrate() calls (each one's total, and the loop's own wall time),
        # then BLOCK hand-written runs at each tolerance; best of N of each.
        totals, loops = [], []
        for _ in range(max(args.repeats // BLOCK, 1)):
            for _ in range(BLOCK):
                start = time.perf_counter()
                system.integrate()
                totals.append(time.perf_counter() - start)
                loops.append(engine.last_stats["wall"])
            for row in c_rows:
                for _ in range(BLOCK):
                    start = time.perf_counter()
                    lib.limit_integrate(*args_c, row[0], row[0], _ptr(counts))
                    row[3] = min(row[3], time.perf_counter() - start)
        totals_a, loops_a = np.array(totals), np.array(loops)
        ours_time, loop_time = float(totals_a.min()), float(loops_a.min())
        around = float((totals_a - loops_a).min())
        # And in a loop of integrate() alone, as a user's loop runs it (the
        # hand-written runs between them above leave the caches colder).
        tight_runs = 5 * args.repeats
        arounds = []
        for _ in range(tight_runs):
            start = time.perf_counter()
            system.integrate()
            arounds.append(time.perf_counter() - start - engine.last_stats["wall"])
        tight_around = min(arounds)

        ours_rows = []
        for tol in TOLERANCES:
            x = system.integrate(rtol=float(tol), atol=float(tol))
            method = engine.last_stats["method"]
            nfe = engine.last_stats["evaluations"]
            seconds = best_of(lambda t=float(tol): system.integrate(rtol=t, atol=t),
                              max(args.repeats // 4, 5))
            ours_rows.append((tol, method, nfe, float(np.abs(x - reference).max()), seconds))

        # One right-hand side, generated against hand-written (same loop, same states).
        tstates = np.ascontiguousarray(times)
        xstates = np.ascontiguousarray(reference)
        from multibody.integrators.simulation import prepare

        _, p, _, plan, _ = prepare(system)
        p = np.ascontiguousarray(p, dtype=float)
        k_alive, k_ptr = engine.constants_of(p)
        r = np.ascontiguousarray(plan.constant, dtype=float)
        sink = ctypes.c_double(0.0)
        timer.time_mb.restype = timer.time_limit.restype = ctypes.c_double
        timer.time_mb.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p,
                                  ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p,
                                  ctypes.c_void_p, ctypes.c_long, ctypes.c_int,
                                  ctypes.c_void_p]
        timer.time_limit.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p,
                                     ctypes.c_void_p, ctypes.c_long, ctypes.c_int,
                                     ctypes.c_void_p]
        calls, runs = 200_000, 21
        mb_fn = ctypes.cast(engine.library.mb_rhs_k, ctypes.c_void_p)
        limit_fn = ctypes.cast(lib.limit_rhs, ctypes.c_void_p)
        ns_mb = timer.time_mb(mb_fn, len(tstates), _ptr(tstates), _ptr(xstates), _ptr(p),
                              k_ptr, _ptr(r), calls, runs, ctypes.byref(sink))
        ns_limit = timer.time_limit(limit_fn, len(tstates), _ptr(tstates), _ptr(xstates),
                                    calls, runs, ctypes.byref(sink))
        del k_alive
    finally:
        shutil.rmtree(build, ignore_errors=True)

    c_err = np.array([row[2] for row in c_rows])
    c_sec = np.array([row[3] for row in c_rows])
    c_time = at_error(c_err, c_sec, ours_error)
    ratio = ours_time / c_time
    ours_err = np.array([row[3] for row in ours_rows])
    ours_sec = np.array([row[4] for row in ours_rows])
    load = os.getloadavg()
    stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    curve = at_error(ours_err, ours_sec, ours_error)
    lines = [
        f"Seed, one run against hand-written C, {stamp}",
        (f"machine: {platform.machine()} {platform.processor() or ''} {os.cpu_count()} cores,"
         f" load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; best of {args.repeats}"),
        "",
        "| run | tolerance | evaluations | max error vs tight reference | time |",
        "| --- | --- | --- | --- | --- |",
        (f"| **multibody integrate() default ({stats['method']})** | 1e-9 | "
         f"{stats['evaluations']} | {ours_error:.2e} | {ours_time * 1e3:.3f} ms |"),
    ]
    lines += [f"| multibody integrate(rtol=atol=tol) ({m}) | {tol:.2e} | {nfe} | {err:.2e} | "
              f"{sec * 1e3:.3f} ms |" for tol, m, nfe, err, sec in ours_rows]
    lines += [f"| hand-written C, DOPRI5 | {tol:.2e} | {nfe} | {err:.2e} | {sec * 1e3:.3f} ms |"
              for tol, nfe, err, sec in c_rows]
    lines += [
        "",
        (f"multibody default: {ours_time * 1e3:.3f} ms, of which the C loop "
         f"{loop_time * 1e3:.3f} ms; Python around the loop {around * 1e6:.1f} us "
         f"(target <= 30 us; {tight_around * 1e6:.1f} us in a loop of integrate() alone, "
         f"best of {tight_runs})"),
        (f"hand-written C at multibody's error ({ours_error:.2e}), interpolated: "
         f"{c_time * 1e3:.3f} ms; **multibody / hand-written = {ratio:.2f}** (target <= 1.1)"),
        f"multibody's own curve at that error: {curve * 1e3:.3f} ms (interpolated)",
        (f"one right-hand side (the reference's 500 states, best of {runs} x {calls} calls): "
         f"generated {ns_mb:.1f} ns, hand-written {ns_limit:.1f} ns "
         f"({ns_mb / ns_limit:.2f}x)"),
    ]
    text = "\n".join(lines)
    print(text)
    if args.out:
        Path(args.out).write_text(f"{text}\n\nCommand: `.venv/bin/python benchmarks/limit.py"
                                  f" --out {args.out}`\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
