"""Bad input gets a clear error; an infeasible problem says so, in words."""

import builtins

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody.optimize import OptimizeInputError, optimal_control


def _ok(b, **changes):
    args = {"system": b.system, "controls": {b.F: (-10, 10)}, "duration": 2.0, "nodes": 11,
            "objective": sm.Integral(b.F ** 2, b.t), "initial": {b.x: 0, b.v: 0},
            "final": {b.x: 1, b.v: 0}}
    args.update(changes)
    return optimal_control(**args)


def test_a_control_that_is_not_a_specified(block):
    H = me.dynamicsymbols("H")
    with pytest.raises(OptimizeInputError,
                       match=r"the control H\(t\) is not a specified input.*F\(t\), G\(t\)"):
        _ok(block, controls={H: (-1, 1)})
    with pytest.raises(OptimizeInputError, match=r"the control x\(t\) is not a specified"):
        _ok(block, controls=[block.x])


def test_an_objective_with_symbols_the_model_lacks(block):
    c = sm.Symbol("c")
    with pytest.raises(OptimizeInputError, match=r"contains c, which the model lacks"):
        _ok(block, objective=sm.Integral(c * block.F ** 2, block.t))
    y = me.dynamicsymbols("y")
    with pytest.raises(OptimizeInputError, match=r"contains y\(t\), which is neither a state"):
        _ok(block, objective=sm.Integral(y ** 2, block.t))
    with pytest.raises(OptimizeInputError, match="not 'time'"):
        _ok(block, objective="energy")
    with pytest.raises(OptimizeInputError, match="may not contain the controls"):
        _ok(block, objective=block.F ** 2)
    with pytest.raises(OptimizeInputError, match="integral over time"):
        _ok(block, objective=sm.Integral(block.F ** 2, block.x))
    with pytest.raises(OptimizeInputError, match="must run over the whole motion"):
        _ok(block, objective=sm.Integral(block.F ** 2, (block.t, 0, 1)))
    assert _ok(block, objective=sm.Integral(block.F ** 2, (block.t, 0, 2))).solve().success


def test_ends_that_contradict_the_bounds(block):
    with pytest.raises(OptimizeInputError, match=r"the final value of x.*contradicts the bounds"):
        _ok(block, bounds={block.x: (-0.5, 0.5)})
    with pytest.raises(OptimizeInputError, match="is empty"):
        _ok(block, bounds={block.F: (1, -1)})
    with pytest.raises(OptimizeInputError, match=r"initial: F\(t\) is not a state"):
        _ok(block, initial={block.F: 0})


def test_durations(block):
    with pytest.raises(OptimizeInputError, match="free duration needs finite bounds"):
        _ok(block, duration=(0.5, None))
    with pytest.raises(OptimizeInputError, match="free duration needs finite bounds"):
        _ok(block, duration=(0.0, 3.0))
    with pytest.raises(OptimizeInputError, match="positive and finite"):
        _ok(block, duration=-1.0)
    with pytest.raises(OptimizeInputError, match="minimum-time objective needs a free duration"):
        _ok(block, objective="time")


def test_nodes_method_constants_and_guesses(block):
    with pytest.raises(OptimizeInputError, match="nodes must be an integer >= 2"):
        _ok(block, nodes=1)
    with pytest.raises(OptimizeInputError, match=r"unknown method 'rk4'.*hermite_simpson"):
        _ok(block, method="rk4")
    with pytest.raises(OptimizeInputError, match="the free constant q is not a constant"):
        _ok(block, free_constants={sm.Symbol("q"): (0, 1)})
    problem = _ok(block)
    with pytest.raises(OptimizeInputError, match="has shape"):
        problem.solve({block.x: np.zeros(5)})
    with pytest.raises(OptimizeInputError, match="contains NaN"):
        problem.solve({block.x: np.full(11, np.nan)})
    with pytest.raises(OptimizeInputError, match="a guess vector has"):
        problem.solve(np.zeros(3))
    with pytest.raises(OptimizeInputError, match="guess vector contains NaN"):
        problem.solve(np.full(problem.n_variables, np.nan))
    with pytest.raises(OptimizeInputError, match=r"the final value of x\(t\) is not a number"):
        _ok(block, final={block.x: np.nan})
    with pytest.raises(ValueError, match="unknown solver"):
        problem.solve(solver="snopt")


def test_a_constant_without_a_value(block):
    system = block.system
    saved = dict(system.constants)
    system.constants = {block.m: 1.0}
    try:
        with pytest.raises(OptimizeInputError, match="the constants k have no value"):
            _ok(block)
    finally:
        system.constants = saved


def test_a_known_input_that_is_a_callable_or_uses_unknown_symbols(block):
    system = block.system
    try:
        # A branch on a state does not trace, and a known input cannot depend on the states.
        system.specifieds = {block.G: lambda x, t: 1.0 if x[0] > 0.5 else 0.0}
        with pytest.raises(OptimizeInputError, match=r"the known input G\(t\) is a function "
                           "f\\(x, t\\) that cannot be traced into expressions and depends on "
                           "the states"):
            _ok(block)
        system.specifieds = {block.G: "wind"}
        with pytest.raises(OptimizeInputError, match="must be a number, a SymPy expression"):
            _ok(block)
        system.specifieds = {block.G: sm.Symbol("w") * block.t}
        with pytest.raises(OptimizeInputError, match="uses w: only time, the states"):
            _ok(block)
    finally:
        system.specifieds = {}


def test_a_path_constraint_that_is_not_an_inequality(block):
    with pytest.raises(OptimizeInputError, match="must be a SymPy inequality"):
        _ok(block, path_constraints=[block.v])


def test_an_infeasible_problem_is_not_a_success(block):
    # |F| <= 0.9 and v <= 0.6 cannot cover 1 in 2 s (it takes 2.33 s).
    result = _ok(block, controls={block.F: (-0.9, 0.9)}, bounds={block.v: (None, 0.6)}).solve()
    assert not result.success
    assert "infeasible" in result.message
    assert result.max_violation > 1e-3


def test_ipopt_asked_for_without_cyipopt_says_what_to_install(block, monkeypatch):
    problem = _ok(block)
    real_import = builtins.__import__

    def no_cyipopt(name, *args, **kwargs):
        if name == "cyipopt":
            raise ImportError("No module named 'cyipopt'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_cyipopt)
    with pytest.raises(ImportError, match=r"pip install 'multibody\[optimize\]'"):
        problem.solve(solver="ipopt")
    # The default then falls back to SciPy.
    result = problem.solve()
    assert result.solver == "scipy" and result.success
