"""Known inputs given as functions of time that do not trace: evaluated at the points' times.

The oracle: the same input as a SymPy Piecewise (which the collocation takes
as an expression), and the closed-form optimum SymPy integrates.
"""

import itertools

import numpy as np
import pytest
import sympy as sm

from multibody import Tabulated
from multibody.optimize import METHODS, OptimizeInputError, optimal_control

#: A gust G(t), piecewise linear with its kinks on nodes of 21 over 2 s.
KNOTS, GUST = [0.0, 0.5, 1.5, 2.0], [0.0, 2.0, -1.0, 0.0]


def _move(b, method="hermite_simpson", nodes=21, duration=2.0):
    return optimal_control(b.system, [b.F], duration, nodes, sm.Integral(b.F ** 2, b.t),
                           initial={b.x: 0, b.v: 0}, final={b.x: 1, b.v: 0}, method=method)


def _piecewise(t):
    pieces = []
    for (t0, t1), (g0, g1) in zip(itertools.pairwise(KNOTS), itertools.pairwise(GUST)):
        line = g0 + (g1 - g0) * (t - t0) / (t1 - t0)
        pieces.append((sm.nsimplify(line), t <= t1))
    return sm.Piecewise(*pieces, (0, True))


def _closed_form():
    """min ∫F² with x'' = F + G, rest to rest 0 -> 1 in T: F = c0 + c1 t (the adjoint)."""
    s, t, c0, c1 = sm.symbols("s t c0 c1", real=True)
    T = 2
    accel = c0 + c1 * s + _piecewise(s)
    v_end = sm.integrate(accel, (s, 0, T))
    x_end = sm.integrate((T - s) * accel, (s, 0, T))
    sol = sm.solve([v_end, x_end - 1], [c0, c1])
    return float(sm.integrate((sol[c0] + sol[c1] * t) ** 2, (t, 0, T)))


@pytest.mark.parametrize("given", ["interp", "table"])
def test_a_gust_of_time_alone_is_evaluated_at_the_points(block, given):
    b = block
    b.system.specifieds = {b.G: (lambda x, t: float(np.interp(t, KNOTS, GUST)))
                           if given == "interp" else Tabulated(KNOTS, GUST)}
    try:
        problem = _move(b)
        result = problem.solve(tol=1e-12)
    finally:
        b.system.specifieds = {}
    assert result.success, result.message
    # x is cubic between the nodes (F linear, G linear there): Hermite–Simpson is exact.
    assert result.objective == pytest.approx(_closed_form(), rel=1e-9)
    # The function itself is played into integrate(): the found force reaches 1 at rest.
    assert result.gap() < 1e-8
    assert result.played_system().specifieds[b.G] is problem.known_functions[b.G]


def test_every_method_sees_it_as_the_same_input_given_as_an_expression(block):
    b = block
    objectives = {}
    for given in ("piecewise", "interp"):
        b.system.specifieds = {b.G: _piecewise(b.t) if given == "piecewise" else
                               (lambda x, t: np.interp(t, KNOTS, GUST))}
        try:
            for method in METHODS:
                result = _move(b, method).solve(tol=1e-12)
                assert result.success, (given, method, result.message)
                objectives[given, method] = result.objective
        finally:
            b.system.specifieds = {}
    # Linear between the nodes, the midpoint rule's mean of the ends is its middle value.
    for method in METHODS:
        assert objectives["interp", method] == pytest.approx(objectives["piecewise", method],
                                                             rel=1e-10), method


def test_a_function_of_time_that_cannot_be_used(block):
    b = block
    try:
        b.system.specifieds = {b.G: lambda x, t: np.interp(t, KNOTS, GUST)}
        with pytest.raises(OptimizeInputError, match=r"G\(t\) .* a free duration leaves "
                                                     "unknown: fix the duration"):
            optimal_control(b.system, {b.F: (-10, 10)}, (1.0, 3.0), 11, "time",
                            initial={b.x: 0, b.v: 0}, final={b.x: 1, b.v: 0})
        b.system.specifieds = {b.G: lambda x, t: np.interp(x[0], KNOTS, GUST)}
        with pytest.raises(OptimizeInputError, match=r"G\(t\) .* depends on the states"):
            _move(b)
        b.system.specifieds = {b.G: lambda x, t: np.nan if t == 1.0 else 0.0}
        with pytest.raises(OptimizeInputError, match=r"G\(t\) is not finite"):
            _move(b)

        def broken(x, t):
            raise KeyError("no wind table")

        b.system.specifieds = {b.G: broken}
        with pytest.raises(OptimizeInputError, match=r"G\(t\) failed .*no wind table"):
            _move(b)
    finally:
        b.system.specifieds = {}


def test_one_function_for_the_control_and_a_known_input(block):
    # {(F, G): f}: F is found, G is f's second value (a function of time alone).
    b = block
    b.system.specifieds = {(b.F, b.G): lambda x, t: [0.0, np.interp(t, KNOTS, GUST)]}
    try:
        result = _move(b).solve(tol=1e-12)
    finally:
        b.system.specifieds = {}
    assert result.success, result.message
    assert result.objective == pytest.approx(_closed_form(), rel=1e-9)
    played = result.played_system().specifieds
    assert set(played) == {b.F, b.G} and played[b.G](None, 0.5) == 2.0
    assert result.gap() < 1e-8
