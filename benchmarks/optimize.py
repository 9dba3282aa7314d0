"""Trajectory optimization (issue 20): multibody.optimize side by side with opty 1.5.

Two of opty's gallery problems: the pendulum swing-up and the double
pendulum on a cart brought upright in the least time (a free duration).

opty's gallery pendulum swing-up (I θ'' + m g d sin θ = T, I = m = d = 1,
g = 9.81, 10 s, |T| <= 2, from hanging at rest to upright at rest,
minimum ∫T² dt), 501 nodes, opty's backward Euler, both started from the
same random guess (normal, seed 0, opty's layout converted). For each:

- build: from the symbolic equations to a problem ready to solve (opty:
  ``Problem(...)``, with its code generation and, for the Cython backend,
  its compile; multibody: ``optimal_control(...)``, cold = empty cache,
  warm = cached library);
- solve: IPOPT's run, wall and CPU (process) time, best of ``--repeats``;
- iterations and time per iteration;
- in functions: the time spent in the problem's callbacks (multibody:
  constraints, Jacobian, Hessian, objective, gradient), the rest being IPOPT
  (its linear solver, MUMPS);
- objective.

multibody runs IPOPT with the exact Hessian (its default) and, for
comparison, with IPOPT's limited-memory approximation (opty's default).
Its Hermite–Simpson row is another discretization (another objective).

Usage::

    python benchmarks/optimize.py                        # opty numpy and cython, best of 3
    python benchmarks/optimize.py --no-cython --out benchmarks/OPTIMIZE.md

The machine is shared: the load average is recorded with the figures.
"""

from __future__ import annotations

import argparse
import itertools
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

HERE = Path(__file__).resolve().parent
NODES = 501
DURATION = 10.0


def pendulum():
    """The pendulum as a multibody System (the catalog's, Kane's method)."""
    from multibody.models.problems import pendulum_model

    model = pendulum_model()
    return model.system, model.theta, model.omega, model.T


def opty_problem(backend: str):
    """opty's gallery problem, as its example writes it (opty 1.5's objective helper)."""
    from opty import Problem, create_objective_function

    I, m, g, d, t = sm.symbols("I, m, g, d, t")
    theta, omega, T = sm.symbols("theta, omega, T", cls=sm.Function)
    eom = sm.Matrix([theta(t).diff() - omega(t),
                     I * omega(t).diff() + m * g * d * sm.sin(theta(t)) - T(t)])
    h = DURATION / (NODES - 1)
    obj, grad = create_objective_function(sm.Integral(T(t) ** 2, t), (theta(t), omega(t)),
                                          (T(t),), (), NODES, h, time_symbol=t)
    problem = Problem(obj, grad, eom, (theta(t), omega(t)), NODES, h,
                      known_parameter_map={I: 1.0, m: 1.0, g: 9.81, d: 1.0},
                      instance_constraints=(theta(0.0), theta(DURATION) - np.pi, omega(0.0),
                                            omega(DURATION)),
                      bounds={T(t): (-2.0, 2.0)}, time_symbol=t, backend=backend)
    problem.add_option("print_level", 0)
    return problem


def guess() -> np.ndarray:
    return np.random.default_rng(0).normal(size=3 * NODES)


def opty_row(problem, make_guess, repeats: int, backend: str, build: float) -> dict:
    """The best of ``repeats`` solves of an opty problem from ``make_guess()``: a table row."""
    best = None
    for _ in range(repeats):
        problem.obj_value = []
        wall, cpu = time.perf_counter(), time.process_time()
        _, info = problem.solve(make_guess())
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        row = {"wall": wall, "cpu": cpu, "iterations": len(problem.obj_value) - 1,
               "objective": info["obj_val"], "status": info["status"]}
        if best is None or wall < best["wall"]:
            best = row
    assert best is not None
    return {"name": f"opty 1.5, {backend} backend (limited-memory Hessian)", "build": build,
            "build_warm": None, "functions": None, **best}


def run_opty(backend: str, repeats: int) -> dict:
    start = time.perf_counter()
    problem = opty_problem(backend)
    build = time.perf_counter() - start
    return opty_row(problem, guess, repeats, backend, build)


class _Timed:
    """The problem's callbacks, timed (what is in functions; the rest is IPOPT)."""

    def __init__(self, problem) -> None:
        self.problem, self.seconds = problem, 0.0
        for name in ("objective", "gradient", "constraints", "jacobian", "hessian"):
            setattr(problem, name, self._wrap(getattr(problem, name)))

    def _wrap(self, function):
        def timed(*args):
            start = time.perf_counter()
            try:
                return function(*args)
            finally:
                self.seconds += time.perf_counter() - start
        return timed


#: IPOPT's own values of the options multibody changes (solvers.IPOPT_FAST): the "before".
IPOPT_DEFAULTS = {"max_soc": 4, "min_refinement_steps": 1}


def run_multibody(method: str, repeats: int, hessian: str = "exact", mu: str = "monotone",
                  ipopt_defaults: bool = False) -> dict:
    from multibody.optimize import optimal_control

    system, theta, omega, T = pendulum()
    t = me.dynamicsymbols._t

    def build():
        return optimal_control(system, {T: (-2, 2)}, DURATION, NODES, sm.Integral(T ** 2, t),
                               initial={theta: 0, omega: 0},
                               final={theta: np.pi, omega: 0}, method=method)

    with tempfile.TemporaryDirectory() as cold:
        os.environ["MULTIBODY_CACHE_DIR"] = cold
        start = time.perf_counter()
        build()
        cold_build = time.perf_counter() - start
        start = time.perf_counter()
        problem = build()
        warm_build = time.perf_counter() - start
        timer = _Timed(problem)
        z0 = guess().reshape(3, NODES).T.ravel() if method == "backward_euler" else \
            np.random.default_rng(0).normal(size=problem.n_variables)
        best = None
        for _ in range(repeats):
            timer.seconds = 0.0
            wall, cpu = time.perf_counter(), time.process_time()
            result = problem.solve(z0, hessian_approximation=hessian, mu_strategy=mu,
                                   **(IPOPT_DEFAULTS if ipopt_defaults else {}))
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
            row = {"wall": wall, "cpu": cpu, "iterations": result.iterations,
                   "objective": result.objective, "status": result.status,
                   "functions": timer.seconds}
            if best is None or wall < best["wall"]:
                best = row
    assert best is not None
    label = {"exact": "exact Hessian", "limited-memory": "limited-memory Hessian"}[hessian]
    if mu != "monotone":
        label += f", mu_strategy={mu}"
    if ipopt_defaults:
        label += ", IPOPT's max_soc=4, min_refinement_steps=1"
    return {"name": f"multibody, {method.replace('_', ' ')} ({label})", "build": cold_build,
            "build_warm": warm_build, **best}


CART_NODES = 300


def cart_model():
    """opty's gallery double pendulum on a cart (the catalog's: its par_map, eom and ends)."""
    from multibody.models.problems import cart_double_pendulum_model

    return cart_double_pendulum_model()


def cart_guess() -> np.ndarray:
    """The gallery script's first guess (opty's layout): links on a line, F = 50, h = 0.01."""
    n = CART_NODES
    guess = np.zeros(7 * n + 1)
    guess[n:2 * n] = np.linspace(-np.pi / 2, np.pi / 2, n)
    guess[2 * n:3 * n] = np.linspace(-np.pi / 2, np.pi / 2, n)
    guess[6 * n:7 * n] = 50.0
    guess[-1] = 0.01
    return guess


def run_cart_opty(backend: str, repeats: int) -> dict:
    from opty import Problem

    c = cart_model()
    h = sm.symbols("h")
    duration = (CART_NODES - 1) * h
    instance = (tuple(x.subs({c.t: 0}) - v for x, v in c.initial.items())
                + tuple(x.subs({c.t: duration}) - v for x, v in c.final.items()))
    start = time.perf_counter()
    problem = Problem(lambda free: free[-1],
                      lambda free: np.hstack([np.zeros(len(free) - 1), 1.0]),
                      c.eom, c.states, CART_NODES, h, known_parameter_map=c.par_map,
                      instance_constraints=instance, time_symbol=c.t,
                      bounds={c.F: (-150.0, 150.0), c.states[0]: (-5.0, 5.0), h: (0.0, 1.0)},
                      backend=backend)
    problem.add_option("print_level", 0)
    build = time.perf_counter() - start
    return opty_row(problem, cart_guess, repeats, backend, build)


def run_cart_multibody(repeats: int, mu: str = "monotone", ipopt_defaults: bool = False
                       ) -> dict:
    from multibody import System
    from multibody.optimize import optimal_control

    c = cart_model()
    system = System(c.kane, constants=c.par_map)
    n = CART_NODES

    def build():
        return optimal_control(system, {c.F: (-150, 150)}, (1e-6, float(n - 1)), n, "time",
                               initial=c.initial, final=c.final,
                               bounds={c.states[0]: (-5, 5)}, method="backward_euler")

    with tempfile.TemporaryDirectory() as cold:
        os.environ["MULTIBODY_CACHE_DIR"] = cold
        start = time.perf_counter()
        build()
        cold_build = time.perf_counter() - start
        start = time.perf_counter()
        problem = build()
        warm_build = time.perf_counter() - start
        timer = _Timed(problem)
        g = cart_guess()
        z0 = np.concatenate([g[:7 * n].reshape(7, n).T.ravel(), [g[-1] * (n - 1)]])
        best = None
        for _ in range(repeats):
            timer.seconds = 0.0
            wall, cpu = time.perf_counter(), time.process_time()
            result = problem.solve(z0, mu_strategy=mu,
                                   **(IPOPT_DEFAULTS if ipopt_defaults else {}))
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
            row = {"wall": wall, "cpu": cpu, "iterations": result.iterations,
                   "objective": result.duration / (n - 1), "status": result.status,
                   "functions": timer.seconds}
            if best is None or wall < best["wall"]:
                best = row
    assert best is not None
    label = "exact Hessian" + (f", mu_strategy={mu}" if mu != "monotone" else "")
    if ipopt_defaults:
        label += ", IPOPT's max_soc=4, min_refinement_steps=1"
    return {"name": f"multibody, backward euler ({label})", "build": cold_build,
            "build_warm": warm_build, **best}


def block_system(k: float):
    """A unit mass on a spring of stiffness k pushed by F: x'' = F - k x."""
    from multibody import System

    x, v, F = me.dynamicsymbols("x v F")
    ks = sm.Symbol("k")
    N = me.ReferenceFrame("N")
    P = me.Point("O").locatenew("P", x * N.x)
    P.set_vel(N, v * N.x)
    kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
    kane.kanes_equations([me.Particle("p", P, 1)], [(P, (F - ks * x) * N.x)])
    return System(kane, constants={ks: k}), x, v, F


def spring_optimum(duration: float) -> float:
    """The least ∫F² for x'' + x = F from rest at 0 to rest at 1: F = a cos t + b sin t."""
    from scipy.integrate import quad

    kernels = (lambda s: np.sin(duration - s), lambda s: np.cos(duration - s))
    rows = [[quad(lambda s, f=f, k=k: k(s) * f(s), 0, duration, epsabs=1e-14)[0]
             for f in (np.cos, np.sin)] for k in kernels]
    a, b = np.linalg.solve(np.array(rows), [1.0, 0.0])
    return quad(lambda s: (a * np.cos(s) + b * np.sin(s)) ** 2, 0, duration, epsabs=1e-14)[0]


def orders() -> str:
    """Objective error against nodes on the two closed-form optima, and the orders seen."""
    from multibody.optimize import METHODS, optimal_control

    nodes = (6, 11, 21, 41, 81)
    lines = []
    for k, exact, name in ((0.0, 12 / 8, "block move, x'' = F (exact 12 D²/T³ = 1.5)"),
                           (1.0, spring_optimum(2.0), "on a spring, x'' = F - x")):
        system, x, v, F = block_system(k)
        lines += [f"{name}, D = 1 in T = 2: |objective - exact| at nodes "
                  + ", ".join(map(str, nodes)) + " (orders: log2 of successive ratios)", "",
                  "| method | " + " | ".join(map(str, nodes)) + " | orders |",
                  "|---|" + "---:|" * (len(nodes) + 1)]
        for method in METHODS:
            errors = []
            for n in nodes:
                result = optimal_control(system, [F], 2.0, n,
                                         sm.Integral(F ** 2, me.dynamicsymbols._t),
                                         initial={x: 0, v: 0}, final={x: 1, v: 0},
                                         method=method).solve(tol=1e-13)
                errors.append(abs(result.objective - exact))
            seen = ", ".join(f"{np.log2(a / b):.2f}" if b > 1e-12 else "exact"
                             for a, b in itertools.pairwise(errors))
            lines.append(f"| {method} | " + " | ".join(f"{e:.2e}" for e in errors)
                         + f" | {seen} |")
        lines.append("")
    return "\n".join(lines)


def table(rows: list[dict]) -> str:
    lines = [("| run | build (cold / warm) | solve wall | solve CPU | iterations | per iteration "
             "| in functions | objective | status |"),
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        build = f"{r['build']:.2f} s" + (f" / {r['build_warm'] * 1e3:.0f} ms"
                                          if r["build_warm"] is not None else "")
        per = r["wall"] / max(r["iterations"], 1)
        functions = "" if r["functions"] is None else f"{r['functions']:.3f} s"
        lines.append(f"| {r['name']} | {build} | {r['wall']:.3f} s | {r['cpu']:.3f} s | "
                     f"{r['iterations']} | {per * 1e3:.1f} ms | {functions} | "
                     f"{r['objective']:.10f} | {r['status']} |")
    return "\n".join(lines)


def ratio(rows: list[dict]) -> str:
    """multibody's default row (the first) against opty's Cython row, when it ran."""
    opty = [r for r in rows if r["name"].startswith("opty 1.5, cython")]
    if not opty:
        return ""
    ours, theirs = rows[0], opty[0]
    return (f"\nmultibody's default / opty's Cython: solve wall "
            f"{ours['wall'] / theirs['wall']:.2f}×, solve CPU {ours['cpu'] / theirs['cpu']:.2f}×"
            f"; with IPOPT's max_soc and min_refinement_steps (multibody's before): wall "
            f"{rows[1]['wall'] / theirs['wall']:.2f}×, CPU {rows[1]['cpu'] / theirs['cpu']:.2f}×"
            "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-cython", action="store_true", help="skip opty's Cython backend")
    parser.add_argument("--no-opty", action="store_true")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    rows = [run_multibody("backward_euler", args.repeats),
            run_multibody("backward_euler", args.repeats, ipopt_defaults=True),
            run_multibody("backward_euler", args.repeats, "limited-memory"),
            run_multibody("backward_euler", args.repeats, mu="adaptive"),
            run_multibody("hermite_simpson", args.repeats),
            run_multibody("hermite_simpson", args.repeats, ipopt_defaults=True),
            run_multibody("hermite_simpson", args.repeats, mu="adaptive")]
    if not args.no_opty:
        rows.append(run_opty("numpy", args.repeats))
        if not args.no_cython:
            rows.append(run_opty("cython", args.repeats))
    cart = [run_cart_multibody(args.repeats),
            run_cart_multibody(args.repeats, ipopt_defaults=True),
            run_cart_multibody(args.repeats, "adaptive")]
    if not args.no_opty:
        cart.append(run_cart_opty("numpy", args.repeats))
        if not args.no_cython:
            cart.append(run_cart_opty("cython", args.repeats))
    load = os.getloadavg()
    text = "\n".join([
        "# Trajectory optimization: multibody.optimize and opty 1.5",
        "",
        f"opty's pendulum swing-up, {NODES} nodes, 10 s, |T| <= 2, minimum ∫T² dt, from the "
        "same random guess (normal, seed 0). Written by `python benchmarks/optimize.py"
        + (" --no-cython" if args.no_cython else "") + "`"
        f" (best of {args.repeats} solves; build once; load average "
        f"{load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} on a 2-core machine shared with "
        "other jobs). status: IPOPT's (0 = solved).",
        "",
        table(rows),
        ratio(rows),
        "",
        (f"opty's gallery double pendulum on a cart brought upright in the least time "
         f"(|F| <= 150, |q1| <= 5), {CART_NODES} nodes, backward Euler, from the gallery "
         "script's first guess (links on a straight line, F = 50, h = 0.01; the script then "
         "solves from a stored solution instead, for which 0.009780127706 was recorded). "
         "objective: h, the node interval (T / 299)."),
        "",
        table(cart),
        ratio(cart),
        "",
        "## Convergence on closed-form optima (minimum ∫F² dt, rest to rest)",
        "",
        orders(),
        ("- build: opty's `Problem(...)` (its code generation, and for the Cython backend its "
        "compile); multibody's `optimal_control(...)` with an empty cache (cold: symbolic "
        "derivatives, C generation, compile) and again with the library cached (warm)."),
        ("- in functions: the time in the problem's callbacks (constraints, Jacobian, "
        "Hessian, objective, gradient); the rest of the solve is IPOPT itself (MUMPS)."),
        ("- multibody runs IPOPT with max_soc=0 and min_refinement_steps=0 "
         "(`multibody.optimize.solvers.IPOPT_FAST`; a run that fails with them is run again "
         "with IPOPT's values); the rows marked \"IPOPT's max_soc=4, min_refinement_steps=1\" "
         "are IPOPT's own values, multibody's default before. The second-order corrections "
         "cost the swing-up some 60 iterations of short steps at one barrier value; the "
         "refinement forced after each MUMPS solve doubles the back-solves, which with the "
         "factorizations are most of an iteration (MUMPS's tiny fronts on a banded system: "
         "`perf` shows it in many small BLAS calls)."),
        ("- mu_strategy=adaptive (IPOPT's adaptive barrier update; multibody keeps IPOPT's "
         "monotone default): on the block move (midpoint, 41 nodes, tol=1e-12) it ran "
         "3000 iterations without converging where the monotone update took 4; with "
         "multibody's options it saves a few iterations on the swing-ups and none on the "
         "cart, so multibody keeps the monotone update."),
        ("- Hermite–Simpson is another discretization (fourth order): its objective is "
        "another number."),
        ""])
    print(text)
    if args.out:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
