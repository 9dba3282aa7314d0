"""The equations as JavaScript (codegen/js_printer.py, codegen/dopri.js), run in Chromium.

Against truths the JavaScript did not produce: the C engine's right-hand side,
its RK45 integration, a closed form, and SciPy's not-a-knot cubic spline.
"""

from __future__ import annotations

import types

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody.codegen.c_engine import CEngine
from multibody.codegen.engine import Engine
from multibody.codegen.js_printer import JSPrintError, js_function, model_source, runtime_source
from multibody.equations import EquationsOfMotion
from multibody.formulation import equations_of_motion
from multibody.inputs import InputPlan
from multibody.integrators import IntegrationOptions
from multibody.integrators.run import run


@pytest.fixture(scope="module")
def page(browser):
    page = browser.new_page()
    page.add_script_tag(content=runtime_source())
    yield page
    page.close()


def _flat(eom, expressions=None):
    holder = types.SimpleNamespace(equations=eom, expressions=dict(expressions or {}))
    return Engine.plain_expressions(holder)


def _load(page, name, eom, expressions=None):
    page.add_script_tag(content=f"var {name} = (function () {{\n"
                        + model_source(eom, _flat(eom, expressions)) + "return model; })();")


_RHS = """([name, cases]) => cases.map(([t, x, p, r]) => {
    const rhs = multibodyRuntime.makeRhs(globalThis[name]);
    rhs.setParameters(p, r);
    const out = new Float64Array(x.length);
    return rhs.eval(t, Float64Array.from(x), out) ? Array.from(out) : null; })"""


def _cases(eom, rng, n=12):
    return [(float(rng.uniform(0, 5)), rng.normal(size=len(eom.states)).tolist(),
             rng.uniform(0.5, 2.0, size=len(eom.constants)).tolist(),
             rng.normal(size=len(eom.specifieds)).tolist()) for _ in range(n)]


def _check_rhs(page, name, eom, expressions=None, seed=0):
    _load(page, name, eom, expressions)
    cases = _cases(eom, np.random.default_rng(seed))
    got = page.evaluate(_RHS, [name, cases])
    c = CEngine(eom, dict(expressions or {}))
    for (t, x, p, r), js in zip(cases, got):
        expected = c.rhs(t, np.array(x), np.array(p), np.array(r))
        np.testing.assert_allclose(js, expected, rtol=1e-10, atol=1e-12)


def test_seed_rhs_with_input_expressions_matches_c(page, seed):
    eom = seed.system.equations
    t = eom.time
    expressions = {0: 5 * sm.sin(2 * sm.pi * t), 1: 10 * sm.cos(2 * sm.pi * t)}
    _check_rhs(page, "seedModel", eom, expressions)
    source = model_source(eom, _flat(eom, expressions))
    assert "SYMMETRIC: true" in source and "Math.sin" in source


def test_pendulum_on_cart_rhs_matches_c(page):
    from multibody.models.n_link_pendulum_on_cart import n_link_pendulum_on_cart

    _check_rhs(page, "cart3", n_link_pendulum_on_cart(3).equations, seed=1)


def test_non_symmetric_and_lagrange_multiplier_systems_use_lu(page):
    q1, q2, u1, u2 = me.dynamicsymbols("q1 q2 u1 u2")
    a, b = sm.symbols("a b")
    eom = EquationsOfMotion((q1, q2), (u1, u2), sm.Matrix([u1 + q2, u2]),
                            sm.Matrix([[1 + sm.cos(q1)**2, a], [b * sm.sin(q2), 2]]),
                            sm.Matrix([-q1 + u2, -sm.sin(q2) * u1]))
    assert "SYMMETRIC: false" in model_source(eom, _flat(eom))
    _check_rhs(page, "nonSymmetric", eom, seed=2)

    x, y = me.dynamicsymbols("x y")
    m, g, l = sm.symbols("m g l")
    N = me.ReferenceFrame("N")
    P = me.Point("P")
    P.set_vel(N, x.diff() * N.x + y.diff() * N.y)
    particle = me.Particle("p", P, m)
    particle.potential_energy = m * g * y
    lagrange = me.LagrangesMethod(me.Lagrangian(N, particle), [x, y],
                                  hol_coneqs=[x**2 + y**2 - l**2])
    lagrange.form_lagranges_equations()
    eom = equations_of_motion(lagrange)
    _load(page, "lagrange", eom)
    p = [{"g": 9.81, "l": 1.0, "m": 2.0}[str(s)] for s in eom.constants]
    state = [np.sin(0.3), -np.cos(0.3), 0.5 * np.cos(0.3), 0.5 * np.sin(0.3)]
    (got,) = page.evaluate(_RHS, ["lagrange", [(0.0, state, p, [])]])
    expected = CEngine(eom, {}).rhs(0, np.array(state), np.array(p), np.zeros(0))
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-13)


def test_a_singular_mass_matrix_is_reported_not_solved(page, seed):
    eom = seed.system.equations
    _load(page, "seedSingular", eom)
    zero_masses = [0.0 if str(s).startswith(("m_", "I_")) else 1.0 for s in eom.constants]
    (got,) = page.evaluate(_RHS, ["seedSingular", [(0.0, [0.0] * 6, zero_masses, [0.0, 0.0])]])
    assert got is None


_INTEGRATE = """([name, x0, p, r, times, rtol]) => {
    const rhs = multibodyRuntime.makeRhs(globalThis[name]);
    rhs.setParameters(p, r);
    const run = new multibodyRuntime.Dopri5(rhs, times[0], times[times.length - 1],
                                            Float64Array.from(x0), {rtol, atol: rtol});
    run.advance(Infinity);
    const out = new Float64Array(x0.length);
    return {status: run.status, steps: run.steps,
            states: times.map((t) => Array.from(run.trajectory.stateAt(t, out)))}; }"""


def test_integrator_matches_the_c_rk45_and_dense_output_between_steps(page):
    from multibody.models.n_link_pendulum_on_cart import n_link_pendulum_on_cart

    sys = n_link_pendulum_on_cart(2)
    eom = sys.equations
    _load(page, "cart2", eom)
    rng = np.random.default_rng(3)
    p = rng.uniform(0.5, 1.5, size=len(eom.constants))
    x0 = np.array([0.1, 0.5, -0.3, 0.0, 0.2, 0.0])
    times = np.linspace(0.0, 2.0, 37)
    got = page.evaluate(_INTEGRATE, ["cart2", x0.tolist(), p.tolist(), [0.0], times.tolist(),
                                     1e-9])
    assert got["status"] == "done"
    plan = InputPlan(tuple(eom.specifieds), np.zeros(len(eom.specifieds)))
    c = run(CEngine(eom, {}), times, x0, p, plan, IntegrationOptions("RK45", 1e-9, 1e-9, np.inf))
    # the same algorithm: only Math.sin vs libm in the last bit apart
    np.testing.assert_allclose(got["states"], c, atol=1e-9)


def test_integrator_against_the_closed_form(page):
    from multibody.models import mass_spring_damper

    sys = mass_spring_damper()                  # constants c, k, m; x'' = -k/m x - c/m x'
    eom = sys.equations
    _load(page, "msd", eom)
    times = np.linspace(0.0, 10.0, 101) + 0.0123       # between steps, mostly
    times[0] = 0.0
    got = page.evaluate(_INTEGRATE, ["msd", [1.0, 0.0], [0.0, 4.0, 1.0], [0.0],
                                     times.tolist(), 1e-11])
    assert got["status"] == "done"
    np.testing.assert_allclose(np.array(got["states"])[:, 0], np.cos(2 * times), atol=1e-8)


@pytest.mark.parametrize("m", [2, 3, 4, 11])
def test_spline_is_scipys_not_a_knot_spline(page, m):
    from scipy.interpolate import CubicSpline

    rng = np.random.default_rng(m)
    times = np.sort(rng.uniform(0, 3, size=m))
    states = np.column_stack([np.sin(2 * times), rng.normal(size=m)])
    fine = np.linspace(times[0], times[-1], 97)
    got = page.evaluate("""([times, states, fine]) => {
        const s = new multibodyRuntime.SplineTrajectory(Float64Array.from(times),
            Float64Array.from(states.flat()), 2);
        const out = new Float64Array(2);
        return fine.map((t) => Array.from(s.stateAt(t, out))); }""",
                        [times.tolist(), states.tolist(), fine.tolist()])
    np.testing.assert_allclose(got, CubicSpline(times, states)(fine), rtol=1e-10, atol=1e-10)


def test_spline_starts_again_at_a_repeated_time(page):
    # A jump (an impact): the state before, then after, at t = 1: two splines, scipy's each.
    from scipy.interpolate import CubicSpline

    before = np.array([0.0, 0.3, 0.7, 1.0])
    after = np.array([1.0, 1.4, 1.5, 2.0, 2.2])
    states = np.concatenate([1 - before ** 2, 3 * (after - 1) * (2.2 - after)])
    times = np.concatenate([before, after])
    fine = np.array([0.1, 0.5, 0.99, 1.0, 1.01, 1.2, 1.77, 2.1])
    got = page.evaluate("""([times, states, fine]) => {
        const s = new multibodyRuntime.SplineTrajectory(Float64Array.from(times),
            Float64Array.from(states), 1);
        const out = new Float64Array(1);
        return fine.map((t) => s.stateAt(t, out)[0]); }""",
                        [times.tolist(), states.tolist(), fine.tolist()])
    expected = np.where(fine < 1, CubicSpline(before, states[:4])(fine),
                        CubicSpline(after, states[4:])(fine))
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)


def test_printer_products_errors_and_large_functions(page):
    x, y = sm.symbols("x y", real=True)
    text = js_function("f", "x, out", ["out[0]"], [x**3 + 1 / y**2], {x: "x[0]", y: "x[1]"}, "c")
    assert "x[0]*x[0]*x[0]" in text and "1/(x[1]*x[1])" in text and "Math.pow" not in text
    with pytest.raises(JSPrintError, match="besselj"):
        js_function("f", "x, out", ["out[0]"], [sm.besselj(0, x)], {x: "x[0]"}, "c")
    with pytest.raises(JSPrintError, match="symbol y"):
        js_function("f", "x, out", ["out[0]"], [x + y], {x: "x[0]"}, "c")
    # past 400 temporaries they go into one array, in helpers of 250 statements
    exprs = [sm.sin(x + i) * (1 + sm.sin(x + i)) for i in range(450)]
    text = js_function("big", "x, out", [f"out[{i}]" for i in range(450)], exprs,
                       {x: "x[0]"}, "c")
    assert "function big_0(x, out, c)" in text and "new Float64Array(450)" in text
    page.add_script_tag(content=text)
    got = page.evaluate("() => { const out = new Float64Array(450); big([0.7], out); "
                        "return Array.from(out); }")
    expected = [np.sin(0.7 + i) * (1 + np.sin(0.7 + i)) for i in range(450)]
    np.testing.assert_allclose(got, expected, rtol=1e-14, atol=1e-15)


def test_a_squared_symbol_in_a_denominator_keeps_its_parentheses():
    """x**2 prints as x*x: b/a**2 is b/(a*a) (it was b/a*a, which is b)."""
    import math

    from multibody.codegen.js_printer import ArrayCPrinter

    a, b, c = sm.symbols("a b c", real=True)
    printer = ArrayCPrinter({a: "a", b: "b", c: "c"})
    values = {a: 1.7, b: 0.3, c: 2.9}
    for expr in (b / a**2, -c**4 / a**2, b / (a**2 * c), -b / a**3, c / (a**2 * b**3),
                 (a + b**2) * c, -1 / a**2):
        text = printer.doprint(expr)
        assert eval(text, {"Math": math}, {str(k): v for k, v in values.items()}) \
            == pytest.approx(float(expr.subs(values)), rel=1e-14), text
    assert printer.doprint(a**2 + b**3) == "a*a + b*b*b"        # a sum's terms stay plain

