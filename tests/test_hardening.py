"""A new user's mistakes: each gets an error or a warning, never a silently wrong result."""

import warnings

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System
from multibody.errors import (
    InputError,
    IntegrationError,
    MissingConstantError,
    ModelError,
    UnknownSymbolError,
    UnspecifiedInputWarning,
)
from multibody.models import mass_spring_damper, multidof_holonomic
from multibody.models.mass_spring_damper import closed_form
from multibody.models.mass_spring_damper import derive as derive_msd


@pytest.fixture
def seed(seed_model):
    return multidof_holonomic(seed_model)


def _oscillator(force=None):
    """m x'' = -k x + F with a specified F (given by the caller)."""
    m = derive_msd()
    sys = System(m.kane, constants={m.m: 1.0, m.c: 0.0, m.k: 4.0},
                 initial_conditions={m.x: 1.0}, times=np.linspace(0.0, 5.0, 51))
    if force is not None:
        sys.specifieds = {m.F: force}
    return m, sys


# -- 1. misspelled attributes --------------------------------------------------------------

@pytest.mark.parametrize("wrong, right", [
    ("initial_condition", "initial_conditions"), ("constant", "constants"),
    ("specified", "specifieds"), ("time", "times")])
def test_a_misspelled_attribute_is_an_error_that_names_the_right_one(seed, wrong, right):
    with pytest.raises(AttributeError, match=rf"no attribute '{wrong}'; did you mean '{right}'"):
        setattr(seed, wrong, {})
    assert not hasattr(seed, wrong)


def test_real_attributes_still_set(seed):
    seed.trace_inputs = False
    seed.times = np.linspace(0.0, 1.0, 5)
    seed.backend = "numpy"
    assert (seed.trace_inputs, len(seed.times), seed.backend) == (False, 5, "numpy")


# -- 2. specified inputs left at zero -----------------------------------------------------

def test_a_specified_made_by_mistake_warns_once_naming_it():
    x, v, k = me.dynamicsymbols("x v k")          # k(t): meant to be a constant
    m = sm.Symbol("m")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", x * N.x)
    P.set_vel(N, v * N.x)
    kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
    kane.kanes_equations([me.Particle("p", P, m)], [(P, -k * x * N.x)])
    sys = System(kane, constants={m: 1.0}, initial_conditions={x: 1.0},
                 times=np.linspace(0, 1, 5))
    with pytest.warns(UnspecifiedInputWarning,
                      match=r"specified input\(s\) k: they are 0.0") as got:
        x_t = sys.integrate()
    assert len(got) == 1
    assert got[0].filename == __file__              # the user's line, not multibody's
    np.testing.assert_allclose(x_t[:, 0], 1.0)      # no spring: what PyDy does too
    sys.specifieds = {k: 4.0}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sys.integrate()


def test_the_warning_is_one_per_integrate_and_can_be_silenced(seed, seed_model):
    seed.specifieds = {}
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        seed.integrate()
    assert len(got) == 1 and "F, T" in str(got[0].message)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", UnspecifiedInputWarning)
        seed.integrate()


# -- 3. the System's dictionaries are its own ----------------------------------------------

def test_two_systems_from_one_dict_do_not_share_edits(seed_model):
    params = dict(multidof_holonomic(seed_model).constants)
    first = System(seed_model.kane, constants=params)
    second = System(seed_model.kane, constants=params)
    first.constants[seed_model.k] = 1.0
    assert second.constants[seed_model.k] == params[seed_model.k] == 60.0
    del first.constants[seed_model.c]
    assert seed_model.c in params and seed_model.c in second.constants
    ics = {seed_model.q[0]: 1.0}
    first.initial_conditions = ics
    first.initial_conditions[seed_model.q[0]] = 2.0
    assert ics[seed_model.q[0]] == 1.0


def test_times_cannot_be_edited_around_their_checks(seed):
    with pytest.raises(ValueError, match="read-only"):
        seed.times[3] = -1.0
    given = np.linspace(0.0, 1.0, 5)
    seed.times = given
    given[1] = 5.0                                     # the caller's array is not ours
    assert seed.times[1] == 0.25


# -- 4. a failed run keeps nothing stale and loses nothing -------------------------------

def _blows_up():
    # x' = x**2 from x(0) = 1: x = 1 / (1 - t), infinite at t = 1.
    x, v = me.dynamicsymbols("x v")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", x * N.x)
    P.set_vel(N, v * N.x)
    kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - x ** 2])
    kane.kanes_equations([me.Particle("p", P, 1)], [])
    return System(kane, initial_conditions={x: 1.0}, times=np.linspace(0, 0.5, 6))


@pytest.mark.parametrize("backend, method", [("c", "RK45"), ("c", "DOP853"), ("c", "BDF"),
                                             ("numpy", "RK45")])
def test_a_failed_run_clears_results_and_carries_the_partial_trajectory(backend, method):
    sys = _blows_up()
    sys.backend = backend
    sys.integrate(method=method)
    assert len(sys.results.times) == 6
    sys.times = np.linspace(0, 2, 21)
    with pytest.raises(IntegrationError) as failure:
        sys.integrate(method=method)
    with pytest.raises(RuntimeError, match="no results"):
        sys.results
    error = failure.value
    # Up to the pole (an explicit method may step just across it before failing).
    assert 0.9 <= error.times[-1] <= 1.0 and len(error.times) == len(error.states)
    np.testing.assert_allclose(error.times, sys.times[:len(error.times)])
    before = error.times < 0.95
    np.testing.assert_allclose(error.states[before, 0], 1 / (1 - error.times[before]), rtol=1e-5)


def _grows(rate):
    """x' = rate(x), x(0) = 1: a solution that runs away (states x and a still v)."""
    x, v = me.dynamicsymbols("x v")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", x * N.x)
    P.set_vel(N, v * N.x)
    kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - rate(x)])
    kane.kanes_equations([me.Particle("p", P, 1)], [])
    return System(kane, initial_conditions={x: 1.0}, times=np.linspace(0, 2, 21))


@pytest.mark.parametrize("backend, method", [("c", "RK45"), ("c", "DOP853"), ("c", "Radau"),
                                             ("c", "BDF"), ("numpy", "RK45"),
                                             ("numpy", "LSODA")])
def test_a_solution_that_blows_up_is_reported_so_not_as_a_step_size_problem(backend, method):
    """x' = x**2 from 1 is 1 / (1 - t): infinite at t = 1, where every method stops."""
    sys = _grows(lambda x: x ** 2)
    sys.backend = backend
    with pytest.raises(IntegrationError, match=r"(the solution grows without bound|the state "
                                               r"overflows): x reached \S+ \(from 1 at the "
                                               r"start\)") as failure:
        sys.integrate(method=method)
    assert 0.99 < failure.value.time <= 1.0 + 1e-9      # (a step may end just past it)


@pytest.mark.parametrize("backend, method", [("c", "RK45"), ("c", "DOP853"), ("c", "Radau"),
                                             ("numpy", "RK45"), ("numpy", "Radau")])
def test_an_overflowing_exponential_is_reported_as_an_overflow(backend, method):
    """x' = 800 x from 1 is exp(800 t): past the largest double (1.8e308) at t = 0.8872."""
    sys = _grows(lambda x: 800 * x)
    sys.backend = backend
    with pytest.raises(IntegrationError, match=r"the state overflows: x (reached \S+e\+30\d "
                                               r"\(from 1 at the start\)|is -?inf), and the "
                                               r"step from there is not finite") as failure:
        sys.integrate(method=method)
    assert 0.85 < failure.value.time <= np.log(np.finfo(float).max) / 800


# -- 5. gains in inputs are constants, and numbers in inputs never recompile --------------

def test_a_gain_in_an_input_expression_is_a_constant_of_the_system():
    m, sys = _oscillator()
    k_p = sm.Symbol("k_p")
    sys.specifieds = {m.F: -k_p * m.x}
    assert k_p in sys.constants_symbols
    with pytest.raises(MissingConstantError, match="k_p"):
        sys.integrate()
    sys.constants[k_p] = 5.0                        # k + k_p = 9: x = cos(3 t)
    x = sys.integrate()[:, 0]
    np.testing.assert_allclose(x, closed_form(sys.times, 1.0, 0.0, 9.0, 1.0, 0.0), atol=1e-7)
    sys.constants["k_p"] = 12.0                      # by name too: x = cos(4 t)
    x = sys.integrate()[:, 0]
    np.testing.assert_allclose(x, closed_form(sys.times, 1.0, 0.0, 16.0, 1.0, 0.0), atol=1e-7)
    assert len(sys._engines) == 1


def test_a_gain_can_be_given_before_the_input_that_uses_it():
    m, sys = _oscillator()
    k_p = sm.Symbol("k_p")
    sys.constants[k_p] = 5.0                    # checked at integrate, as PyDy does
    with pytest.raises(UnknownSymbolError, match=r"once sys\.specifieds holds that expression"):
        sys.integrate()
    sys.constants = {**sys.constants}   # a whole dict too: checked when used (issue 17)
    with pytest.raises(UnknownSymbolError, match=r"once sys\.specifieds holds that expression"):
        sys.integrate()
    sys.specifieds = {m.F: -k_p * m.x}
    x = sys.integrate()[:, 0]
    np.testing.assert_allclose(x, closed_form(sys.times, 1.0, 0.0, 9.0, 1.0, 0.0), atol=1e-7)


def test_a_stale_gain_is_reported_at_integrate():
    m, sys = _oscillator()
    k_p = sm.Symbol("k_p")
    sys.specifieds = {m.F: -k_p * m.x}
    sys.constants[k_p] = 5.0
    sys.specifieds = {m.F: 0.0}
    with pytest.raises(UnknownSymbolError, match="k_p"):
        sys.integrate()


def test_numbers_in_an_input_expression_are_runtime_parameters():
    t = me.dynamicsymbols._t
    m, sys = _oscillator()
    sys.times = np.linspace(0.0, 20.0, 201)
    runs = {}
    for amplitude, w in ((2.0, 1.5), (3.0, 1.5), (2.0, 0.5)):
        sys.specifieds = {m.F: amplitude * sm.sin(w * t)}
        runs[amplitude, w] = sys.integrate()[:, 0]
        # undamped, driven: x = cos(2t) + A/(4 - w^2) (sin(w t) - w/2 sin(2t))
        exact = (np.cos(2 * sys.times) + amplitude / (4 - w ** 2)
                 * (np.sin(w * sys.times) - w / 2 * np.sin(2 * sys.times)))
        np.testing.assert_allclose(runs[amplitude, w], exact, atol=2e-7)
    assert len(sys._engines) == 1


# -- 6. keys that only look right, and names ------------------------------------------------

def test_a_symbol_with_other_assumptions_says_what_differs(seed, seed_model):
    seed.constants[sm.Symbol("m_a", positive=True)] = 1.0
    with pytest.raises(UnknownSymbolError, match=r"Symbol\('m_a', positive=True\) "
                                                 r"\(the same name, other assumptions\)"):
        seed.integrate()


def test_a_constant_symbol_for_a_function_of_time_says_so(seed):
    with pytest.raises(UnknownSymbolError, match=r"constant Symbol\('F'\), but the system's F "
                                                 r"is the function of time F\(t\)"):
        seed.specifieds = {sm.Symbol("F"): 1.0}
    with pytest.raises(UnknownSymbolError, match=r"function of time q1\(t\)"):
        seed.initial_conditions = {sm.Symbol("q1"): 1.0}
    with pytest.raises(UnknownSymbolError, match=r"function of time k\(t\), but the system's k "
                                                 r"is the constant"):
        seed.constants = {me.dynamicsymbols("k"): 1.0}


def test_names_are_keys(seed, seed_model):
    seed.constants["k"] = 50.0
    seed.initial_conditions = {"q1": 0.5, "u2": 0.1}
    seed.specifieds = {"F": 1.0, ("T",): 2.0}
    assert seed.constants[seed_model.k] == 50.0 and seed.constants["k"] == 50.0
    assert seed.initial_conditions[seed_model.q[0]] == 0.5
    assert set(seed.specifieds) == {seed_model.F, (seed_model.T,)}
    named = seed.integrate()
    seed.constants[seed_model.k] = 50.0
    seed.initial_conditions = {seed_model.q[0]: 0.5, seed_model.u[1]: 0.1}
    seed.specifieds = {seed_model.F: 1.0, seed_model.T: 2.0}
    np.testing.assert_array_equal(named, seed.integrate())
    seed.constants["kk"] = 1.0
    with pytest.raises(UnknownSymbolError, match=r"'kk'.*did you mean 'k'"):
        seed.integrate()


def test_lagrange_speed_names_and_an_ambiguous_name():
    q = me.dynamicsymbols("q")
    m, g, l = sm.symbols("m g l")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (q, N.z))
    O = me.Point("O")
    P = O.locatenew("P", -l * A.y)
    P.set_vel(N, P.pos_from(O).dt(N))
    bob = me.Particle("bob", P, m)
    bob.potential_energy = m * g * P.pos_from(O).dot(N.y)
    lagrange = me.LagrangesMethod(me.Lagrangian(N, bob), [q])
    lagrange.form_lagranges_equations()
    sys = System(lagrange, constants={"m": 1.0, "g": 9.81, "l": 1.0},
                 initial_conditions={"q": 0.1, "q_d": 0.0}, times=[0.0, 0.1])
    assert sys.initial_conditions[q.diff()] == 0.0
    twins = (sm.Symbol("a"), sm.Symbol("a", positive=True))
    from multibody.keys import resolve_key
    with pytest.raises(UnknownSymbolError, match="several of this system's constants"):
        resolve_key("a", twins, "constants")


# -- 7. f(t, x) instead of f(x, t) ---------------------------------------------------------

@pytest.mark.parametrize("force", [
    lambda t, x: -2.0 * x[0],                        # fails: a float is not subscriptable
    lambda time, state: 0.0 * state,                 # the state's shape
    lambda t, x: np.sin(t),                          # runs, silently wrong: caught by name
    lambda a, b: -2.0 * b[0],                        # no names to go by: caught by the call
])
def test_swapped_arguments_are_named(force):
    _, sys = _oscillator(force)
    with pytest.raises(InputError, match=r"\(t, x\)|\(time, state\)|f\(t, x\)"):
        sys.integrate()


def test_a_function_of_x_and_t_named_otherwise_is_not_accused():
    _, sys = _oscillator(lambda state, now: 0.0)
    sys.integrate()


# -- 8. what was tried for a compiler -----------------------------------------------------

def test_a_missing_compiler_is_reported_exactly(monkeypatch):
    monkeypatch.setenv("MULTIBODY_CC", "/nonexistent/gcc-42")
    with pytest.warns(RuntimeWarning) as got:
        mass_spring_damper().integrate()
    message = str(got[0].message)
    assert "MULTIBODY_CC is '/nonexistent/gcc-42'" in message and "does not exist" in message
    assert "cc," not in message and "$CC" not in message
    monkeypatch.delenv("MULTIBODY_CC")
    monkeypatch.setenv("CC", "no-such-compiler")
    with pytest.warns(RuntimeWarning, match="CC is 'no-such-compiler'.*not on PATH"):
        mass_spring_damper().integrate()


def test_a_held_reference_stays_the_systems_dict(seed, seed_model):
    constants = seed.constants
    seed.constants["k"] = 10.0                  # by name, checked at the next integrate
    first = seed.integrate()
    constants[seed_model.k] = 30.0              # after it: still the System's own dict
    assert seed.constants is constants and seed.constants[seed_model.k] == 30.0
    assert np.abs(seed.integrate() - first).max() > 1e-3
    constants["zeta"] = 1.0
    with pytest.raises(UnknownSymbolError, match="zeta"):
        seed.integrate()
    assert constants["zeta"] == 1.0 and constants[seed_model.k] == 30.0   # nothing lost


def test_a_symbol_named_like_a_state_in_an_input_is_not_a_new_constant():
    m, sys = _oscillator()
    with pytest.raises(InputError, match=r"the constant Symbol\('x'\), but the system's x is "
                                         r"the function of time x\(t\)"):
        sys.specifieds = {m.F: -3 * sm.Symbol("x")}
    sys.specifieds[m.F] = -3 * sm.Symbol("t", positive=True)   # not the time t, written in place
    with pytest.raises(InputError, match="is the time t"):
        sys.integrate()


def test_a_new_dict_never_passes_for_an_old_one_checked():
    """The checks are skipped for an unchanged dict: a new one (even at the address
    of a freed one, with the same count of writes) is always checked."""
    m, sys = _oscillator()
    k_p, k_q = sm.symbols("k_p k_q")
    for gain in (k_p, k_q, k_p, k_q):
        sys.specifieds = {m.F: -gain * m.x}
        assert gain in sys.constants_symbols and ({k_p, k_q} - {gain}).isdisjoint(
            sys.constants_symbols)
        with pytest.raises(MissingConstantError, match=str(gain)):
            sys.integrate()


def test_results_are_cleared_by_a_failed_check_too():
    m, sys = _oscillator()
    sys.integrate()
    sys.constants[m.k] = "stiff"
    with pytest.raises(InputError):
        sys.integrate()
    with pytest.raises(RuntimeError, match="no results"):
        sys.results


def test_results_read_from_another_thread_are_always_one_whole_run():
    """A reader never finds the results gone or half-made while another thread integrates."""
    import threading

    sys = mass_spring_damper()
    expected = {}
    for k in (1.0, 4.0):                      # each run's states, from a run of its own
        sys.constants["k"] = k
        expected[k] = sys.integrate().copy()
    seen, problems, done = set(), [], threading.Event()
    latest, shown = [None], threading.Event()

    def read():                                  # all the time, during the runs too
        while not done.is_set():
            try:
                results = sys.results
            except RuntimeError as error:        # cleared between two runs
                problems.append(str(error))
                continue
            try:
                k = {str(c): v for c, v in results.constants.items()}["k"]
            except BaseException as error:       # half-made results: said, not lost
                problems.append(repr(error))
                return
            seen.add(k)
            if not np.array_equal(results.states, expected[k]):
                problems.append(f"the results of k = {k} hold another run's states")
            if k == latest[0]:
                shown.set()
    reader = threading.Thread(target=read)
    reader.start()
    try:
        for i in range(40):
            latest[0] = sys.constants["k"] = (1.0, 4.0)[i % 2]
            shown.clear()
            sys.integrate(progress=False)
            shown.wait(10)                       # the reader has read this run's results
    finally:
        done.set()
        reader.join(30)
    assert not reader.is_alive() and not problems, problems[:3]
    assert seen == {1.0, 4.0}


def test_a_subclass_may_add_attributes_but_not_near_misses():
    m, _ = _oscillator()

    class Labelled(System):
        def __init__(self, *args, label="", **kwargs):
            super().__init__(*args, **kwargs)
            self.label = label

    sys = Labelled(m.kane, label="mass on a spring")
    assert sys.label == "mass on a spring"
    with pytest.raises(AttributeError, match="did you mean 'initial_conditions'"):
        sys.initial_condition = {m.x: 1.0}


def test_a_system_pickles(tmp_path):
    import pickle

    m, sys = _oscillator(0.0)
    sys.constants["k"] = 9.0
    first = sys.integrate()
    back = pickle.loads(pickle.dumps(sys))
    np.testing.assert_array_equal(back.integrate(), first)
    back.constants["k"] = 4.0                         # still the System's own, checked dicts
    assert back.constants[m.k] == 4.0 and type(back.constants).__name__ == "SymbolDict"


def test_an_unpickled_system_keeps_its_times_read_only():
    import pickle

    back = pickle.loads(pickle.dumps(mass_spring_damper()))
    with pytest.raises(ValueError, match="read-only"):
        back.times[100] = 0.5


def test_the_repr_lists_the_states_in_their_order():
    """The state vector's order (x, v), not an alphabetical one (v, x)."""
    text = repr(mass_spring_damper())
    assert text.startswith("System(states=x, v; constants=c, k, m; specifieds=F")


def test_states_that_share_a_name_are_refused():
    """Two states one name: the results' columns, the CSV and a sweep would mix them up."""
    x, x_d = me.dynamicsymbols("x x_d")       # Lagrange names the speed of x 'x_d' too
    N = me.ReferenceFrame("N")
    P = me.Point("O").locatenew("P", x * N.x + x_d * N.y)
    P.set_vel(N, x.diff() * N.x + x_d.diff() * N.y)
    bob = me.Particle("bob", P, 1)
    lagrange = me.LagrangesMethod(me.Lagrangian(N, bob), [x, x_d], frame=N)
    lagrange.form_lagranges_equations()
    with pytest.raises(ModelError, match=r"x_d\(t\) and Derivative\(x\(t\), t\) are both "
                                         r"named 'x_d'"):
        System(lagrange)
    q, u, w = me.dynamicsymbols("q u w")
    q_real = me.dynamicsymbols("q", real=True)
    P = me.Point("O").locatenew("P", q * N.x + q_real * N.y)
    P.set_vel(N, u * N.x + w * N.y)
    kane = me.KanesMethod(N, [q, q_real], [u, w], kd_eqs=[q.diff() - u, q_real.diff() - w])
    kane.kanes_equations([me.Particle("p", P, 1)], [])
    with pytest.raises(ModelError, match=r"named 'q' .* differ only in their assumptions"):
        System(kane)
