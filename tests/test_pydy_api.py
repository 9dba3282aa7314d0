"""PyDy's ways of using a System, checked against PyDy itself where it can say."""

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me
from scipy.integrate import odeint

from multibody import System
from multibody.errors import InputError
from multibody.keys import SymbolSet
from multibody.models import multi_mass_spring_damper

pydy = pytest.importorskip("pydy")
from pydy.models import multi_mass_spring_damper as pydy_msd  # noqa: E402
from pydy.models import n_link_pendulum_on_cart as pydy_n_link  # noqa: E402


def msd(n=1, **options):
    """multi_mass_spring_damper configured as PyDy code would: m = 1, k = 10, c = 0.5, g;
    x0 from 0.1 m, 501 times over 10 s, every force 0."""
    sys = multi_mass_spring_damper(n, **options)
    sys.constants = {c: {"m": 1.0, "k": 10.0, "c": 0.5, "g": 9.81}[str(c)[0]]
                     for c in sys.constants_symbols}
    sys.specifieds = dict.fromkeys(sys.specifieds_symbols, 0.0)
    sys.initial_conditions = {sys.states[0]: 0.1}
    sys.times = np.linspace(0.0, 10.0, 501)
    return sys


@pytest.fixture(scope="module")
def nlink():
    return pydy_n_link(2, cart_force=True, joint_torques=True)


def test_symbol_sets_compare_like_sets_and_iterate_sorted(nlink):
    sys = System(nlink.eom_method)
    assert sys.constants_symbols == set(nlink.constants_symbols)
    assert sys.specifieds_symbols - set(nlink.specifieds_symbols) == set()
    assert list(sys.constants_symbols) == sorted(nlink.constants_symbols,
                                                 key=sm.default_sort_key)
    assert isinstance(sys.constants_symbols | {sm.Symbol("z")}, SymbolSet)


def test_our_multi_mass_spring_damper_is_pydys(nlink):
    bare, theirs = multi_mass_spring_damper(2), pydy_msd(2)
    for attribute in ("constants", "specifieds", "initial_conditions"):   # nothing preset
        assert dict(getattr(bare, attribute)) == dict(getattr(theirs, attribute)) == {}
    assert len(bare.times) == len(theirs.times) == 0
    ours = msd(3, apply_gravity=True, apply_external_forces=True)
    theirs = pydy_msd(3, apply_gravity=True, apply_external_forces=True)
    assert ours.states == theirs.states
    assert ours.constants_symbols == theirs.constants_symbols
    constants = dict(ours.constants)
    theirs.constants = constants
    rng = np.random.default_rng(3)
    specified = dict.fromkeys(theirs.specifieds_symbols, 0.3)
    pydy_rhs = theirs.generate_ode_function()
    for _ in range(3):
        x = rng.standard_normal(6)
        np.testing.assert_allclose(
            ours.generate_ode_function()(x, 0.2, specified, constants),
            pydy_rhs(x, 0.2, specified, constants), rtol=1e-12)


@pytest.mark.parametrize("generator", ["lambdify", "cython"])
def test_generated_function_takes_every_pydy_argument_form(nlink, generator):
    ours = System(nlink.eom_method)
    rhs = ours.generate_ode_function(generator=generator)
    assert rhs is ours.evaluate_ode_function
    reference = nlink.generate_ode_function()           # PyDy's own, lambdify
    constants = {c: 1.0 + 0.1 * i for i, c in enumerate(ours.constants_symbols)}
    p_array = np.array([constants[c] for c in ours.constants_symbols])
    spec = list(ours.specifieds_symbols)
    r_array = np.array([1.0, 2.0, 3.0])
    x = np.random.default_rng(0).standard_normal(6)
    expected = reference(x, 0.5, dict(zip(spec, r_array)), constants)
    forms = [
        (dict(zip(spec, r_array)), constants),
        (r_array, p_array),
        (lambda x, t: r_array, constants),
        ({spec[0]: 1.0, (spec[2], spec[1]): lambda x, t: np.array([3.0, 2.0])}, p_array),
        ({spec[0]: sm.Integer(1), spec[1]: 2.0, spec[2]: 3 * sm.cos(me.dynamicsymbols._t - 0.5)},
         constants),
    ]
    for r, p in forms:
        np.testing.assert_allclose(rhs(x, 0.5, r, p), expected, rtol=1e-12)
    first = ours.generate_ode_function(generator=generator, time_first=True,
                                       constants_arg_type="array",
                                       specifieds_arg_type="array")
    np.testing.assert_allclose(first(0.5, x, r_array, p_array), expected, rtol=1e-12)
    assert "x : the states, in this order: q0(t), q1(t), q2(t), u0(t)" in rhs.__doc__


def test_generator_errors_and_kept_sources(nlink, tmp_path):
    sys = System(nlink.eom_method)
    with pytest.raises(NotImplementedError, match="made-up is not a valid generator"):
        sys.generate_ode_function(generator="made-up")
    with pytest.raises(ValueError, match="'lapack' is not a valid solver"):
        sys.generate_ode_function(linear_sys_solver="lapack")
    sys.generate_ode_function(generator="cython", prefix="mine", tmp_dir=tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine_model.c", "mine_model.so"]


def test_ode_solver_and_solver_options(nlink):
    sys = msd(2, apply_gravity=True)
    assert sys.ode_solver is odeint                    # what PyDy users expect to see
    ours = sys.integrate()                             # but ours integrates by default
    trajectory, info = sys.integrate(full_output=True)  # odeint's own option: odeint runs
    assert "nfe" in info and trajectory.shape == ours.shape
    np.testing.assert_allclose(trajectory, ours, atol=1e-6)
    np.testing.assert_array_equal(sys.results.states, trajectory)
    calls = []

    def solver(f, x0, t, args=()):
        calls.append(len(t))
        return odeint(f, x0, t, args=args, rtol=1e-11, atol=1e-11)

    sys.ode_solver = solver
    np.testing.assert_allclose(sys.integrate(), ours, atol=1e-8)
    assert calls == [len(sys.times)]
    with pytest.raises(InputError, match="ode_solver must be a function"):
        sys.ode_solver = 5
    with pytest.raises(InputError, match="method= and max_step= choose multibody"):
        sys.integrate(method="RK45")


def test_times_as_pydy_has_them(nlink):
    sys = System(nlink.eom_method)
    assert sys.times == []
    with pytest.raises(InputError, match="times is not set"):
        sys.times.append(1.0)
    with pytest.raises(TypeError, match="not the number 4"):
        sys.times = 4
    with pytest.raises(ValueError, match="strictly increasing"):
        sys.times = [0, -2, 7]


def test_older_and_shorter_specified_forms():
    sys = msd(2, apply_external_forces=True)
    f0, f1 = sys.specifieds_symbols
    sys.specifieds = {(f0, f1): 2.0}                                 # one number for each
    both = sys.integrate()
    sys.specifieds = {"symbols": [f0, f1], "values": [2.0, 2.0]}     # PyDy's older form
    np.testing.assert_array_equal(sys.integrate(), both)
    sys.specifieds = {f0: 2.0, f1: 2.0}
    np.testing.assert_array_equal(sys.integrate(), both)
    with pytest.raises(ValueError):
        sys.specifieds = {"symbols": [sm.Symbol("m1")], "values": [1.0]}


def _prescribed():
    """A pendulum whose support angle beta(t) is prescribed (PyDy issue #339)."""
    beta, q, u = me.dynamicsymbols("beta q u")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (beta, N.z))
    B = A.orientnew("B", "Axis", (q, A.z))
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", -B.y)
    P.v2pt_theory(O, N, B)
    B.set_ang_vel(A, u * A.z)
    kane = me.KanesMethod(N, [q], [u], kd_eqs=[q.diff() - u])
    kane.kanes_equations([me.Particle("p", P, 1.0)], [(P, -9.81 * N.y)])
    return beta, System(kane, times=np.linspace(0, 2, 41), initial_conditions={q: 0.2})


def test_derivatives_of_a_prescribed_motion_are_specifieds_and_derived():
    beta, sys = _prescribed()
    t = me.dynamicsymbols._t
    # the tangential force needs beta'' (beta' only enters the centripetal part)
    assert set(sys.specifieds_symbols) == {beta, beta.diff(t, 2)}
    motion = 0.3 * sm.sin(2 * t)
    sys.specifieds = {beta: motion}
    derived = sys.integrate()
    sys.specifieds = {beta: motion, beta.diff(t, 2): motion.diff(t, 2)}
    np.testing.assert_allclose(derived, sys.integrate(), atol=1e-12)
    sys.specifieds = {(beta, beta.diff(t, 2)):
                      lambda x, t: np.array([0.3 * np.sin(2 * t), -1.2 * np.sin(2 * t)])}
    np.testing.assert_allclose(derived, sys.integrate(), atol=1e-8)
    sys.specifieds = {beta: 0.4}              # held still: its rates are exactly zero
    held = sys.integrate()
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sys.integrate()
    # a support held at 0.4 rad: the absolute angle q + beta moves as with beta = 0
    sys.specifieds = {beta: 0.0}
    sys.initial_conditions = {"q": 0.6}
    still = sys.integrate()
    np.testing.assert_allclose(held[:, 0] + 0.4, still[:, 0], atol=1e-9)
    np.testing.assert_allclose(held[:, 1], still[:, 1], atol=1e-9)


def test_evaluate_ode_is_the_rhs_at_the_start():
    sys = msd(1, apply_gravity=True)
    np.testing.assert_allclose(sys.evaluate_ode(), [0.0, -10.0 * 0.1 + 9.81])


def test_the_odeint_path_gives_what_integrate_gives(monkeypatch):
    """Derivatives of a prescribed motion, input expressions, traced functions: the
    odeint-style path takes the inputs as integrate() computes them."""
    beta, sys = _prescribed()
    t = me.dynamicsymbols._t
    sys.specifieds = {beta: 0.3 * sm.sin(2 * t)}
    ours = sys.integrate(rtol=1e-11, atol=1e-11)
    sys.ode_solver = odeint
    np.testing.assert_allclose(sys.integrate(rtol=1e-11, atol=1e-11), ours, atol=1e-8)


def test_a_generated_function_is_made_again_when_the_inputs_change():
    sys = msd(1, apply_external_forces=True)
    rhs = sys.generate_ode_function(generator="lambdify")
    f0 = sys.specifieds_symbols[0]
    k_p = sm.Symbol("k_p")
    sys.specifieds = {f0: -k_p * sys.states[0]}
    sys.constants[k_p] = 5.0
    expected = sys.integrate()
    trajectory, info = sys.integrate(full_output=True)
    assert sys.evaluate_ode_function is not rhs
    assert sys.evaluate_ode_function.options["generator"] == "lambdify"
    np.testing.assert_allclose(trajectory, expected, atol=1e-6)


def test_unknown_integrate_options_are_named():
    sys = msd(1)
    with pytest.raises(TypeError, match=r"rtoll.*neither multibody's integrators"):
        sys.integrate(rtoll=1e-6)


def test_every_path_warns_of_an_unspecified_input():
    sys = msd(1, apply_external_forces=True)
    sys.specifieds = {}
    for call in (sys.evaluate_ode, lambda: sys.integrate(full_output=True), sys.integrate):
        with pytest.warns(UserWarning, match="specified input"):
            call()


def test_symbol_sets_have_the_named_methods_of_sets(nlink):
    symbols = System(nlink.eom_method).constants_symbols
    g = sm.Symbol("g")
    assert symbols.union({sm.Symbol("z")}) == set(symbols) | {sm.Symbol("z")}
    assert symbols.difference({g}) == set(symbols) - {g} and symbols.issuperset({g})
    assert symbols.intersection({g}) == {g} and symbols.copy() == symbols


def test_pydys_older_form_keeps_its_order_and_can_be_edited(nlink):
    """{'symbols': [...], 'values': ...}: r of the generated function in that order, and
    specifieds['symbols'] / ['values'] read and written as in PyDy (PyDy as the oracle)."""
    from pydy.system import System as PyDySystem

    F, T1, T2 = sorted(nlink.specifieds_symbols, key=str)
    constants = {c: 1.0 + 0.3 * i for i, c in enumerate(sorted(nlink.constants_symbols, key=str))}
    x = np.random.default_rng(0).normal(size=6)
    results = []
    for make in (PyDySystem, System):
        sys = make(nlink.eom_method, constants=constants, times=np.linspace(0, 1, 5),
                   specifieds={"symbols": [T2, F, T1], "values": np.array([1.3, 0.7, -0.4])})
        rhs = sys.generate_ode_function()
        # (copies: PyDy's function returns its own buffer, which later calls overwrite)
        by_array = np.array(rhs(x, 0.37, np.array([1.3, 0.7, -0.4]), constants))  # T2, F, T1
        by_name = np.array(rhs(x, 0.37, {T2: 1.3, F: 0.7, T1: -0.4}, constants))
        assert list(sys.specifieds["symbols"]) == [T2, F, T1]
        sys.specifieds["values"] = np.array([0.5, -1.0, 2.0])
        sys.ode_solver = odeint
        results.append((by_array, by_name, sys.integrate(rtol=1e-12, atol=1e-12)))
    (a0, n0, x0), (a1, n1, x1) = results
    np.testing.assert_allclose(a1, a0, rtol=1e-12)
    np.testing.assert_allclose(n1, n0, rtol=1e-12)
    np.testing.assert_allclose(x1, x0, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("options", [{"specifieds_arg_type": "dictionary"},
                                     {"constants_arg_type": "array"},
                                     {"constants_arg_type": "dictionary",
                                      "specifieds_arg_type": "dictionary"}])
def test_odeint_takes_the_arguments_the_generated_function_was_made_for(nlink, options):
    from pydy.system import System as PyDySystem

    constants = {c: 1.0 + 0.3 * i for i, c in enumerate(sorted(nlink.constants_symbols, key=str))}
    F, T1, T2 = sorted(nlink.specifieds_symbols, key=str)
    runs = []
    for make in (PyDySystem, System):
        sys = make(nlink.eom_method, constants=constants, ode_solver=odeint,
                   specifieds={F: lambda x, t: np.sin(t), T1: 0.2, T2: -0.1},
                   initial_conditions=dict.fromkeys(nlink.states, 0.1),
                   times=np.linspace(0, 1, 5))
        sys.generate_ode_function(**options)
        runs.append(sys.integrate(rtol=1e-12, atol=1e-12))
    np.testing.assert_allclose(runs[1], runs[0], rtol=1e-9, atol=1e-12)


def test_pydys_import_paths():
    from multibody.codegen.ode_function_generators import generate_ode_function  # noqa: F401
    from multibody.viz import Cube, Sphere, VisualizationFrame  # noqa: F401  (pydy.viz's)


def test_the_older_form_survives_pickling(nlink):
    import pickle

    F, T1, T2 = sorted(nlink.specifieds_symbols, key=str)
    sys = System(nlink.eom_method, specifieds={"symbols": [T2, F, T1], "values": [1.0, 2.0, 3.0]})
    back = pickle.loads(pickle.dumps(sys))
    assert back.specifieds["symbols"] == [T2, F, T1]
    assert list(back.specifieds["values"]) == [1.0, 2.0, 3.0]


@pytest.mark.parametrize("generator", ["cython", "lambdify"])
def test_the_fast_path_gives_pydys_values_whatever_changes_between_calls(nlink, generator):
    """The generated function keeps buffers and the constants' subexpressions between
    calls: an array edited in place, dicts with the same keys, keys in another order
    or by name, and the results already returned must all stay right (PyDy the oracle)."""
    import threading

    ours = System(nlink.eom_method)
    rhs = ours.generate_ode_function(generator=generator)
    reference = nlink.generate_ode_function()
    constants = list(ours.constants_symbols)
    spec = list(ours.specifieds_symbols)
    rng = np.random.default_rng(5)
    x, r = rng.normal(size=6), np.array([0.4, -0.3, 1.1])
    p = np.linspace(0.5, 1.5, len(constants))

    def expected(x, r, p):
        return np.array(reference(x, 0.1, dict(zip(spec, r)), dict(zip(constants, p))))

    first = rhs(x, 0.1, r, p)
    np.testing.assert_allclose(first, expected(x, r, p), rtol=1e-12)
    kept = first.copy()
    p[2] *= 3.0                                         # edited in place
    np.testing.assert_allclose(rhs(x, 0.1, r, p), expected(x, r, p), rtol=1e-12)
    np.testing.assert_array_equal(first, kept)         # a result is never overwritten
    as_dict = dict(zip(constants, p))
    np.testing.assert_allclose(rhs(x, 0.1, r, as_dict), expected(x, r, p), rtol=1e-12)
    as_dict[constants[0]] = 2.5                         # same keys, a new value
    p[0] = 2.5
    np.testing.assert_allclose(rhs(x, 0.1, r, as_dict), expected(x, r, p), rtol=1e-12)
    backwards = dict(reversed(list(as_dict.items())))
    np.testing.assert_allclose(rhs(x, 0.1, r, backwards), expected(x, r, p), rtol=1e-12)
    by_name = {str(c): v for c, v in as_dict.items()}
    np.testing.assert_allclose(rhs(x, 0.1, r, by_name), expected(x, r, p), rtol=1e-12)
    np.testing.assert_allclose(rhs(list(x), 0.1, list(r), list(p)), expected(x, r, p),
                               rtol=1e-12)
    calls = []

    def one_value(x, t):
        calls.append(t)
        return 0.7                                      # one value for every input
    np.testing.assert_allclose(rhs(x, 0.1, one_value, p), expected(x, np.full(3, 0.7), p),
                               rtol=1e-12)
    assert calls == [0.1]                               # called once
    states = rng.normal(size=(8, 6))
    wanted = [expected(s, r, p) for s in states]
    got = [None] * 8

    def worker(i):
        for _ in range(50):
            got[i] = rhs(states[i], 0.1, r, p)
    threads = [threading.Thread(target=worker, args=(i,)) for i in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    for g, w in zip(got, wanted):
        np.testing.assert_allclose(g, w, rtol=1e-12)


def test_the_fast_path_still_names_what_is_wrong(nlink):
    rhs = System(nlink.eom_method).generate_ode_function(generator="cython")
    x, r, p = np.zeros(6), np.zeros(3), np.ones(6)
    with pytest.raises(ValueError, match=r"x must have shape \(6,\), not \(5,\)"):
        rhs(np.zeros(5), 0.0, r, p)
    with pytest.raises(ValueError, match="the constants array must have 6 values"):
        rhs(x, 0.0, r, np.ones(7))
    with pytest.raises(ValueError, match="the specifieds must have 3 values"):
        rhs(x, 0.0, np.ones(2), p)
    with pytest.raises(ValueError, match="the specifieds must have 3 values"):
        rhs(x, 0.0, lambda x, t: np.ones(2), p)
    with pytest.raises(ValueError, match="have no value for"):
        rhs(x, 0.0, r, {})
    with pytest.raises(TypeError, match=r"rhs takes \(x, t, r, p\)"):
        rhs(x, 0.0, p)


@pytest.mark.parametrize("generator", ["cython", "lambdify"])
def test_a_singular_mass_matrix_gives_nan_rates_not_stale_ones(generator):
    from multibody.codegen.ode_function_generators import generate_ode_function

    q, u = me.dynamicsymbols("q u")
    m, k = sm.symbols("m k")
    rhs = generate_ode_function(sm.Matrix([-k * q]), [q], [u], [m, k],
                                mass_matrix=sm.Matrix([m]), coordinate_derivatives=sm.Matrix([u]),
                                generator=generator)
    np.testing.assert_allclose(rhs(np.array([1.0, 0.5]), 0.0, np.array([2.0, 8.0])), [0.5, -4.0])
    xdot = rhs(np.array([1.0, 0.5]), 0.0, np.array([0.0, 8.0]))      # m = 0
    assert xdot[0] == 0.5 and np.isnan(xdot[1])
    np.testing.assert_allclose(rhs(np.array([1.0, 0.5]), 0.0, {m: 4.0, k: 8.0}), [0.5, -2.0])


def test_lambdify_gives_numpys_inf_and_nan_where_python_floats_would_raise():
    """'lambdify' evaluates on Python floats; a division by zero, the root of a negative,
    a fractional power of one must still give NumPy's inf and nan, as PyDy's does."""
    from pydy.codegen.ode_function_generators import generate_ode_function as pydy_generate

    from multibody.codegen.ode_function_generators import generate_ode_function

    q1, q2, u1, u2 = me.dynamicsymbols("q1 q2 u1 u2")
    a = sm.Symbol("a")
    rhs = sm.Matrix([u1, u2, a / q1, sm.sqrt(q2) + q1 ** sm.Rational(1, 3)])
    ours = generate_ode_function(rhs, [q1, q2], [u1, u2], [a], generator="lambdify")
    theirs = pydy_generate(rhs, [q1, q2], [u1, u2], [a])
    for x in ([0.0, 4.0, 1.0, 2.0], [-8.0, -1.0, 0.0, 0.0], [8.0, 4.0, 0.0, 0.0]):
        x = np.array(x)
        with np.errstate(all="ignore"):
            expected = np.array(theirs(x, 0.0, np.array([3.0])))
            got = ours(x, 0.0, np.array([3.0]))
        np.testing.assert_array_equal(got, expected)
