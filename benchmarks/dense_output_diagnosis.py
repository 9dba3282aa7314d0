"""Why DOP853 at rtol = atol = 1e-9 was 1e-6 off on the driven oscillator (issue 12).

Run from the repository root (a few seconds)::

    .venv/bin/python benchmarks/dense_output_diagnosis.py

It steps SciPy's DOP853 (the same method, error estimate and interpolant as
the old compiled loop) over the driven oscillator of ``problems.py`` and, for
every step it took, restarts that step from the *exact* state and measures,
in units of the tolerance (``atol + rtol |y|``):

- the step's own error estimate (what the controller saw),
- the true error at the step's end (RMS over the states, as the estimate),
- the true error of the order-7 interpolant inside the step (the worst of 19
  points), which the estimate does not control at all.

And the global picture: the largest error of the trajectory at the step
ends and at points between them, and the RMS against max norm question.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import problems


def main() -> None:
    from scipy.integrate import DOP853

    problem = problems.driven_oscillator()
    exact_at = _exact_function()

    def f(t, y):
        return np.array([y[1], 2.0 * np.sin(1.5 * t) - 0.4 * y[1] - 4.0 * y[0]])

    tol = 1e-9
    solver = DOP853(f, 0.0, np.zeros(2), 20.0, rtol=tol, atol=tol)
    rows, end_error, dense_error = [], 0.0, 0.0
    while solver.status == "running":
        solver.step()
        t0, t1 = solver.t_old, solver.t
        h = t1 - t0
        end_error = max(end_error, np.abs(solver.y - exact_at(t1)).max())
        dense = solver.dense_output()
        for theta in np.linspace(0.05, 0.95, 19):
            t = t0 + theta * h
            dense_error = max(dense_error, np.abs(dense(t) - exact_at(t)).max())
        # The same step from the exact state.
        local = DOP853(f, t0, exact_at(t0), t1, rtol=tol, atol=tol, first_step=h)
        local.step()
        if abs(local.t - t1) > 1e-12 * abs(t1):  # it rejected h: skip (rare)
            continue
        y0, y1 = exact_at(t0), local.y
        scale = tol + tol * np.maximum(np.abs(y0), np.abs(y1))
        estimate = local._estimate_error_norm(local.K, h, scale)
        true_end = np.sqrt(np.mean(((y1 - exact_at(t1)) / scale) ** 2))
        inside = local.dense_output()
        true_inside = max(np.max(np.abs(inside(t0 + th * h) - exact_at(t0 + th * h)) / scale)
                          for th in np.linspace(0.05, 0.95, 19))
        rows.append((t0, h, estimate, true_end, true_inside))
    r = np.array(rows)
    print(f"steps: {len(r)}, h from {r[:, 1].min():.3g} to {r[:, 1].max():.3g}")
    print(f"trajectory: max error at step ends {end_error:.2e}, between them {dense_error:.2e}")
    ratio = r[:, 3] / r[:, 2]
    print(f"step end, true / estimate: median {np.median(ratio):.2f} (the estimate is "
          "pessimistic on most steps)")
    worst = r[np.argmax(r[:, 4])]
    print(f"interpolant error in tolerances: median {np.median(r[:, 4]):.2g}, "
          f"max {worst[4]:.3g} in the step from t = {worst[0]:.4g} (h = {worst[1]:.3g}), "
          f"whose estimate was {worst[2]:.2g} and true end error {worst[3]:.2g}")
    print("error norm: RMS over 2 states; the max norm is at most sqrt(2) = 1.41 times it,"
          " far from the factor seen")
    x = problem.system.integrate()
    print(f"multibody's default now: max error {problem.errors(x).max():.2e}")


def _exact_function():
    """x(t), v(t) of the driven oscillator by mpmath (sympy.dsolve's solution)."""
    import mpmath
    import sympy as sm

    s = sm.symbols("t")
    X = sm.Function("X")
    ode = X(s).diff(s, 2) + sm.Rational(2, 5) * X(s).diff(s) + 4 * X(s) - 2 * sm.sin(
        sm.Rational(3, 2) * s)
    solution = sm.dsolve(ode, X(s), ics={X(0): 0, X(s).diff(s).subs(s, 0): 0}).rhs
    function = sm.lambdify(s, [solution, solution.diff(s)], "mpmath")

    def exact(t):
        with mpmath.workdps(30):
            return np.array([float(v) for v in function(mpmath.mpf(float(t)))])
    return exact


if __name__ == "__main__":
    main()
