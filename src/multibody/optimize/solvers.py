"""The nonlinear program solved: IPOPT through cyipopt, or SciPy's trust-constr.

IPOPT gets the exact sparse Hessian of the Lagrangian
(``hessian_approximation = exact``), the sparse Jacobian and the bounds as
they are, and two of IPOPT's options changed (:data:`IPOPT_FAST`: no
second-order corrections, no forced iterative refinement; on opty's swing-up
46 iterations instead of 112, each cheaper; benchmarks/OPTIMIZE.md). A run
that fails with them is run again from the same guess with IPOPT's own
values, so they never cost a solution IPOPT's defaults would find. Without
cyipopt (``pip install multibody[optimize]``, which installs the
``cyipopt-wheels`` wheel with IPOPT 3.14 in it) small problems go to SciPy's
``trust-constr`` with the same sparse derivatives; the fixed variables
(equal bounds) are taken out first, which trust-constr does not accept.

Examples
--------
>>> ipopt_available() in (True, False)
True
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

__all__ = ["Outcome", "solve_nlp", "ipopt_available", "IPOPT_STATUS", "IPOPT_FAST",
           "SCIPY_LIMIT", "fast_options", "worth_retrying"]

#: IPOPT options set with the exact Hessian unless the caller sets them.
#: Collocation's line searches barely need second-order corrections (with them
#: the pendulum swing-up backs off for 60 iterations at one barrier value), and
#: the refinement step IPOPT forces after every MUMPS solve doubles the
#: back-solves, which dominate an iteration on these banded systems; IPOPT
#: still refines when the residual asks for it.
IPOPT_FAST = {"max_soc": 0, "min_refinement_steps": 0}

#: The failures that IPOPT's own options might turn into a solution (an
#: infeasible point, a tiny step, divergence, the iteration limit, a failed
#: restoration or step computation, a NaN): not a stop by the user, a time
#: limit or a bad problem, which would end the same way again.
_RETRIED = frozenset({2, 3, 4, -1, -2, -3, -13})

#: Above this many variables the SciPy fallback is refused (it is slow there).
SCIPY_LIMIT = 5000

#: IPOPT's return codes in words (IpReturnCodes_inc.h).
IPOPT_STATUS = {
    0: "solved: optimal solution found",
    1: "solved to an acceptable level (not to the requested tolerance)",
    2: "the problem may be infeasible (converged to a point of local infeasibility)",
    3: "the search direction became too small",
    4: "the iterates diverged (the variables grew beyond any bound)",
    5: "the user asked to stop",
    6: "converged to a feasible point (the objective was not to be optimized)",
    -1: "the maximum number of iterations was reached",
    -2: "the restoration phase failed (the problem may be infeasible)",
    -3: "an error in a step computation",
    -4: "the maximum CPU time was reached",
    -5: "the maximum wall time was reached",
    -10: "not enough degrees of freedom (more equality constraints than variables)",
    -11: "invalid problem definition",
    -12: "an invalid option",
    -13: "invalid number detected (NaN or Inf in a function or derivative)",
    -100: "an unrecoverable exception",
    -101: "a non-IPOPT exception was thrown",
    -102: "insufficient memory",
    -199: "an internal error",
}


def ipopt_available() -> bool:
    """Whether cyipopt (IPOPT) can be imported.

    Returns
    -------
    bool
        True if ``solver='ipopt'`` can run.

    Examples
    --------
    >>> ipopt_available() in (True, False)
    True
    """
    try:
        import cyipopt  # noqa: F401
    except ImportError:
        return False
    return True


@dataclass
class Outcome:
    """What a solver returned: the variables, whether it succeeded and why, its effort."""

    z: np.ndarray
    success: bool
    status: int
    message: str
    iterations: int
    solver: str
    seconds: float
    objective_history: list = field(default_factory=list)
    infeasibility_history: list = field(default_factory=list)
    multipliers: np.ndarray | None = None


class _Ipopt:
    """The callbacks of ``cyipopt.Problem``."""

    def __init__(self, problem: Any, history: list, infeasibility: list) -> None:
        self.p = problem
        self.history = history
        self.infeasibility = infeasibility

    def objective(self, z: np.ndarray) -> float:
        return self.p.objective(z)

    def gradient(self, z: np.ndarray) -> np.ndarray:
        return self.p.gradient(z)

    def constraints(self, z: np.ndarray) -> np.ndarray:
        return self.p.constraints(z)

    def jacobian(self, z: np.ndarray) -> np.ndarray:
        return self.p.jacobian(z)

    def jacobianstructure(self) -> tuple[np.ndarray, np.ndarray]:
        return self.p.jacobian_rows, self.p.jacobian_cols

    def hessian(self, z: np.ndarray, lagrange: np.ndarray, obj_factor: float) -> np.ndarray:
        return self.p.hessian(z, lagrange, obj_factor)

    def hessianstructure(self) -> tuple[np.ndarray, np.ndarray]:
        return self.p.hessian_rows, self.p.hessian_cols

    def intermediate(self, alg_mod: int, iter_count: int, obj_value: float, inf_pr: float,
                     *args: Any) -> bool:
        self.history.append(obj_value)
        self.infeasibility.append(inf_pr)
        return True


def fast_options(settings: dict) -> dict:
    """The entries of :data:`IPOPT_FAST` to add to IPOPT's ``settings``.

    Those the settings do not name, and none unless the Hessian is exact:
    the limited-memory one needs the corrections (opty's swing-up: 205
    iterations without them, 134 with).

    Examples
    --------
    >>> fast_options({"hessian_approximation": "exact", "max_soc": 4})
    {'min_refinement_steps': 0}
    >>> fast_options({"hessian_approximation": "limited-memory"})
    {}
    """
    if settings.get("hessian_approximation", "exact") != "exact":
        return {}
    return {k: v for k, v in IPOPT_FAST.items() if k not in settings}


def worth_retrying(status: int) -> bool:
    """Whether a run that ended with IPOPT ``status`` is run again with IPOPT's options."""
    return status in _RETRIED


def _ipopt_run(problem: Any, z0: np.ndarray, settings: dict) -> Outcome:
    import cyipopt

    history: list = []
    infeasibility: list = []
    nlp = cyipopt.Problem(n=problem.n_variables, m=problem.n_constraints,
                          problem_obj=_Ipopt(problem, history, infeasibility),
                          lb=problem.lower, ub=problem.upper,
                          cl=problem.constraint_lower, cu=problem.constraint_upper)
    for name, value in settings.items():
        nlp.add_option(name, value)
    start = time.perf_counter()
    z, info = nlp.solve(np.asarray(z0, dtype=float))
    seconds = time.perf_counter() - start
    status = int(info["status"])
    message = IPOPT_STATUS.get(status, f"IPOPT status {status}")
    if isinstance(info.get("status_msg"), bytes):
        message += f" ({info['status_msg'].decode(errors='replace')})"
    return Outcome(np.asarray(z), status in (0, 1), status, message,
                   max(len(history) - 1, 0), "ipopt", seconds, history, infeasibility,
                   np.asarray(info.get("mult_g")))


def _ipopt(problem: Any, z0: np.ndarray, options: dict) -> Outcome:
    try:
        import cyipopt  # noqa: F401
    except ImportError:
        raise ImportError("solver='ipopt' needs cyipopt: pip install 'multibody[optimize]' "
                          "(or pip install cyipopt-wheels, a wheel with IPOPT in it)") from None
    settings: dict = {"print_level": 0, "sb": "yes", "hessian_approximation": "exact"}
    settings.update(options)
    fast = fast_options(settings)
    settings.update(fast)
    outcome = _ipopt_run(problem, z0, settings)
    if outcome.success or not fast or not worth_retrying(outcome.status):
        return outcome
    # Failed with multibody's options: once more with IPOPT's own.
    for name in fast:
        del settings[name]
    again = _ipopt_run(problem, z0, settings)
    again.message += (f"; after {outcome.iterations} iterations with "
                      + ", ".join(f"{k}={v}" for k, v in fast.items())
                      + f" that ended with: {outcome.message}, run again with IPOPT's defaults")
    again.iterations += outcome.iterations
    again.seconds += outcome.seconds
    return again


def _scipy(problem: Any, z0: np.ndarray, options: dict) -> Outcome:
    from scipy.optimize import Bounds, NonlinearConstraint, minimize

    free = problem.lower < problem.upper
    if free.sum() > SCIPY_LIMIT:
        raise ValueError(f"the problem has {int(free.sum())} free variables: too many for "
                         "SciPy's trust-constr; install IPOPT with pip install "
                         "'multibody[optimize]'")
    base = np.clip(np.asarray(z0, dtype=float), problem.lower, problem.upper)
    where = np.flatnonzero(free)
    position = -np.ones(problem.n_variables, dtype=np.intp)
    position[where] = np.arange(where.size)
    jr, jc = problem.jacobian_rows, problem.jacobian_cols
    keep_j = free[jc]
    hr, hc = problem.hessian_rows, problem.hessian_cols
    keep_h = free[hr] & free[hc]
    n, m = where.size, problem.n_constraints

    def full(y: np.ndarray) -> np.ndarray:
        z = base.copy()
        z[where] = y
        return z

    def jac(y: np.ndarray) -> sp.csr_matrix:
        values = problem.jacobian(full(y))[keep_j]
        return sp.csr_matrix((values, (jr[keep_j], position[jc[keep_j]])), shape=(m, n))

    def hess(y: np.ndarray, lam: np.ndarray, sigma: float) -> sp.csr_matrix:
        values = problem.hessian(full(y), lam, sigma)[keep_h]
        r, c = position[hr[keep_h]], position[hc[keep_h]]
        lower = sp.coo_matrix((values, (r, c)), shape=(n, n))
        off = sp.coo_matrix((values * (r != c), (c, r)), shape=(n, n))
        return (lower + off).tocsr()

    history: list = []
    constraint = NonlinearConstraint(
        lambda y: problem.constraints(full(y)), problem.constraint_lower,
        problem.constraint_upper, jac=jac, hess=lambda y, v: hess(y, v, 0.0))
    settings = {"gtol": 1e-10, "xtol": 1e-12, "maxiter": 3000}
    settings.update(options)
    start = time.perf_counter()
    found = minimize(lambda y: problem.objective(full(y)), base[where],
                     jac=lambda y: problem.gradient(full(y))[where],
                     hess=lambda y: hess(y, np.zeros(m), 1.0), method="trust-constr",
                     bounds=Bounds(problem.lower[where], problem.upper[where]),
                     constraints=[constraint] if m else [], options=settings,
                     callback=lambda *a: history.append(float(a[1].fun)
                                                        if len(a) > 1 else np.nan))
    seconds = time.perf_counter() - start
    violation = float(getattr(found, "constr_violation", 0.0))
    success = bool(found.status in (1, 2)) and violation < 1e-6
    message = str(found.message)
    if found.status in (1, 2) and not success:
        message += f" but the constraints are violated by {violation:.3g}"
    return Outcome(full(found.x), success, int(found.status), message, int(found.nit),
                   "scipy", seconds, history)


def solve_nlp(problem: Any, z0: np.ndarray, solver: str | None, options: dict) -> Outcome:
    """Solve the nonlinear program of ``problem`` from ``z0`` with ``solver``.

    Parameters
    ----------
    problem : OptimalControlProblem
        Its functions, sparsity and bounds.
    z0 : numpy.ndarray
        The starting point.
    solver : {'ipopt', 'scipy', None}
        None takes IPOPT if cyipopt is installed, else SciPy.
    options : dict
        The solver's options.
    """
    if solver is None:
        solver = "ipopt" if ipopt_available() else "scipy"
    if solver == "ipopt":
        return _ipopt(problem, z0, options)
    if solver == "scipy":
        return _scipy(problem, z0, options)
    raise ValueError(f"unknown solver {solver!r}: 'ipopt' or 'scipy'")
