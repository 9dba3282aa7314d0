"""IPOPT's options in multibody.optimize: IPOPT_FAST by default, IPOPT's own after a failure.

The truth is the block moved over D in T with the least ∫F² dt: 12 D²/T³,
which Hermite–Simpson reaches exactly (a cubic path).
"""

import pytest
import sympy as sm

from multibody.optimize import optimal_control, solvers

pytest.importorskip("cyipopt")

D, T = 1.0, 2.0
EXACT = 12 * D ** 2 / T ** 3


def _block_move(block, method="hermite_simpson", nodes=41):
    return optimal_control(block.system, {block.F: (-100, 100)}, T, nodes,
                           sm.Integral(block.F ** 2, block.t),
                           initial={block.x: 0, block.v: 0}, final={block.x: D, block.v: 0},
                           method=method)


def test_fast_options_are_the_default_and_the_callers_win(block):
    problem = _block_move(block)
    fast = problem.solve(tol=1e-12)
    assert fast.success, fast.message
    assert fast.objective == pytest.approx(EXACT, abs=1e-10)
    assert "run again" not in fast.message
    own = problem.solve(tol=1e-12, max_soc=4, min_refinement_steps=1)
    assert own.success and own.objective == pytest.approx(EXACT, abs=1e-10)
    assert solvers.fast_options({"max_soc": 4}) == {"min_refinement_steps": 0}
    assert solvers.fast_options({"hessian_approximation": "limited-memory"}) == {}


def test_a_run_that_fails_with_the_fast_options_is_run_again_with_ipopts(block, monkeypatch):
    # The fast options made to fail (two iterations allowed) to exercise the second run,
    # which has IPOPT's own options and limits, on the block move at tol=1e-12.
    monkeypatch.setattr(solvers, "IPOPT_FAST", {**solvers.IPOPT_FAST, "max_iter": 2})
    result = _block_move(block, "midpoint").solve(tol=1e-12)
    assert result.success, result.message
    # The midpoint rule's objective at 41 nodes: 12 D²/T³ + 9.38e-4 (benchmarks/OPTIMIZE.md).
    assert result.objective == pytest.approx(EXACT, abs=2e-3)
    assert "after 2 iterations with max_soc=0, min_refinement_steps=0, max_iter=2" in \
        result.message
    assert "the maximum number of iterations was reached" in result.message
    assert result.iterations > 2
    exact = _block_move(block).solve(tol=1e-12)
    assert exact.success and exact.objective == pytest.approx(EXACT, abs=1e-10)


def test_a_failure_no_second_run_can_mend_is_not_run_again(block, monkeypatch):
    monkeypatch.setattr(solvers, "IPOPT_FAST", {**solvers.IPOPT_FAST, "max_iter": 2})
    assert not solvers.worth_retrying(-12) and solvers.worth_retrying(-1)
    # The caller's own iteration limit: no fast options left to drop, one run.
    result = _block_move(block).solve(max_iter=1, max_soc=0, min_refinement_steps=0)
    assert not result.success and result.status == -1
    assert "run again" not in result.message
