"""The stiff figures of issue 12: the compiled Radau against SciPy's LSODA, at equal tolerances.

Run from the repository root (a minute or two)::

    .venv/bin/python benchmarks/stiff.py --out benchmarks/STIFF.md

1. The stiff damped link of ``benchmarks/problems.py`` (m1 = 1 on k1 = 1; m2 =
   0.01 on k2 = 1e8, c2 = 1e3; 100 s, 1001 outputs; linear, exact by its
   eigen-decomposition): multibody's ``Radau`` and ``auto`` against SciPy's
   LSODA on a lambdified right-hand side with the exact (lambdified)
   Jacobian, both through ``scipy.integrate.odeint`` (the Fortran loop) and
   ``solve_ivp(method='LSODA')``, at the same rtol = atol; error against the
   exact solution, time best of repeats, ratio = LSODA's time / ours.
2. A unit mass on an undamped k = 1e8 spring over 1 s (1001 outputs): the time
   of ``Radau`` (target: under a second) and of ``auto``. Not stiff but fast:
   1600 periods, which Radau resolves in 480 000 steps at 1e-9, above the
   default step limit (200 000), so these runs pass ``max_steps=None``.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import sympy as sm

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import problems  # noqa: E402
from work_precision import best_time  # noqa: E402

TOLERANCES = (1e-6, 1e-8, 1e-9, 1e-10)


def lambdified(system):
    """``f(x, t)`` and its exact Jacobian, lambdified from the model (its constants substituted)."""
    kane = system.eom_method
    states = system.states
    xdot = kane.mass_matrix_full.LUsolve(kane.forcing_full)
    values = dict(system.constants)
    plain = sm.symbols(f"x0:{len(states)}")
    rule = dict(zip(states, plain))
    xdot = sm.Matrix(xdot).subs(values).xreplace(rule)
    jac = xdot.jacobian(plain)
    f = sm.lambdify([plain], list(xdot), "numpy")
    j = sm.lambdify([plain], jac, "numpy")
    return (lambda x, t: np.array(f(x), dtype=float)), (lambda x, t: np.array(j(x), dtype=float))


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    from scipy.integrate import odeint, solve_ivp

    lines = ["# Stiff problems: compiled Radau against LSODA", "",
             (f"`benchmarks/stiff.py` on {platform.machine()}, Python "
              f"{platform.python_version()}, {time.strftime('%Y-%m-%d')}; shared 2-core machine, "
              "times best of repeats. Ratio: LSODA's time over multibody's (above 1: multibody "
              "faster)."), ""]
    link = problems.stiff_link()
    system = link.system
    f, jac = lambdified(system)
    x0 = np.array([system.initial_conditions.get(s, 0.0) for s in system.states])
    times = system.times
    lines += [f"## {link.name}, 100 s, {len(times)} outputs", "",
              ("multibody's `auto` starts with DOP853 (RK45 at 1e-6) and goes on with Radau "
               "where the stiffness test fires."), "",
              ("| rtol = atol | method | max error vs exact | time | LSODA (odeint) time / this |"
               " LSODA (solve_ivp) time / this |"),
              "| --- | --- | --- | --- | --- | --- |"]
    for tol in TOLERANCES:
        def lsoda_odeint():
            return odeint(f, x0, times, Dfun=jac, rtol=tol, atol=tol, mxstep=10**7)

        def lsoda_ivp():
            return solve_ivp(lambda t, x: f(x, t), (times[0], times[-1]), x0, method="LSODA",
                             t_eval=times, jac=lambda t, x: jac(x, t), rtol=tol, atol=tol).y.T
        rows = []
        for name, run in (("LSODA, odeint", lsoda_odeint), ("LSODA, solve_ivp", lsoda_ivp)):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                x = run()
                rows.append((name, link.errors(x).max(), best_time(run, args.repeats)))
        base_odeint, base_ivp = rows[0][2], rows[1][2]
        for method in ("Radau", "auto"):
            def ours():
                return system.integrate(method=method, rtol=tol, atol=tol, progress=False)
            x = ours()
            rows.append((f"multibody {method}", link.errors(x).max(),
                         best_time(ours, args.repeats)))
        for name, error, elapsed in rows:
            lines.append(f"| {tol:.0e} | {name} | {error:.2e} | {elapsed * 1e3:.3g} ms | "
                         f"{base_odeint / elapsed:.2f} | {base_ivp / elapsed:.2f} |")
        print(lines[-1], file=sys.stderr, flush=True)
    spring = problems.stiff_spring()
    lines += ["", f"## {spring.name}, 1 s, {len(spring.system.times)} outputs", "",
              "| method | rtol = atol | max error vs exact | time | steps |",
              "| --- | --- | --- | --- | --- |"]
    for method in ("Radau", "auto"):
        for tol in (1e-6, 1e-9):
            def ours():
                return spring.system.integrate(method=method, rtol=tol, atol=tol,
                                               progress=False, max_steps=None)
            x = ours()
            steps = next(iter(spring.system._engines.values())).last_stats["steps"]
            lines.append(f"| {method} | {tol:.0e} | {spring.errors(x).max():.2e} | "
                         f"{best_time(ours, 3) * 1e3:.3g} ms | {steps} |")
            print(lines[-1], file=sys.stderr, flush=True)
    text = "\n".join(lines)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
