"""Tracing input functions f(x, t) into SymPy expressions (multibody.codegen.tracing)."""

import math

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody.codegen.tracing import MAX_RETRACES, N_SAMPLES, trace_callable
from multibody.inputs import resolve_inputs
from multibody.models import multidof_holonomic
from multibody.models.multidof_holonomic import derive

T_SYM = me.dynamicsymbols._t
Q = tuple(me.dynamicsymbols("q0:3"))


# -- the seed's own input functions, verbatim ---------------------------------------

def sin_f(x, t):
    """Returns the force F given the state vector x and time value t."""
    return 1.0 * np.sin(2 * np.pi * t)


def sin_f_t(x, t):
    return np.array([5.0 * np.sin(2.0 * np.pi * t),
                     10.0 * np.cos(2.0 * np.pi * t)])


# -- functions that must stay callbacks ---------------------------------------------

def step_branch(x, t):
    if t > 1:
        return 2.0
    return 0.0


def interpolated(x, t):
    return np.interp(t, [0.0, 5.0, 10.0, 20.0], [0.0, 3.0, -1.0, 2.0])


def via_float(x, t):
    return 3.0 * math.sin(float(t))


def noisy(x, t, _rng=np.random.default_rng(1)):  # noqa: B008 - one generator for every call
    return np.sin(t) + 0.01 * _rng.standard_normal()


def where_late(x, t):
    return np.where(t < 5, 5.0 * np.sin(2.0 * np.pi * t), 0.0)


def python_min(x, t):
    return min(t, 5.0)


def sneaky(x, t):
    # Right at t0 and for the proxies, wrong later: only the sample check sees it.
    if isinstance(t, float) and t > 5.0:
        return 0.0
    return 2.0 * np.sin(t)


def state_feedback(x, t):
    return -2.0 * x[0] + 0.5 * np.cos(x[1]) - 0.1 * x[3]


@pytest.fixture(scope="module")
def model():
    return derive()


def seed_with(model, specifieds, trace=True):
    sys = multidof_holonomic(model)
    sys.specifieds = specifieds
    sys.trace_inputs = trace
    return sys


def plan_of(sys):
    eom = sys.equations
    x0 = np.array([sys.initial_conditions.get(s, 0.0) for s in eom.states])
    return resolve_inputs(sys.specifieds, eom.specifieds, eom.states, eom.constants,
                          eom.time, x0, float(sys.times[0]), sys.trace_inputs,
                          float(sys.times[-1]))


# -- the seed ------------------------------------------------------------------------

@pytest.mark.parametrize("make", [
    lambda m: {(m.F, m.T): sin_f_t},
    lambda m: {m.F: sin_f, m.T: 1.0},
], ids=["sin_f_t", "sin_f"])
def test_seed_functions_trace_and_match_the_callback_path(model, make):
    traced = seed_with(model, make(model))
    plan = plan_of(traced)
    assert not plan.callbacks and plan.expressions
    called = seed_with(model, make(model), trace=False)
    assert plan_of(called).callbacks
    assert np.max(np.abs(traced.integrate() - called.integrate())) < 1e-9


def test_seed_trace_is_the_formula(model):
    exprs = trace_callable(sin_f_t, (), T_SYM, 2, t_end=20.0)
    expected = [5.0 * sm.sin(2 * np.pi * T_SYM), 10.0 * sm.cos(2 * np.pi * T_SYM)]
    for got, want in zip(exprs, expected):
        assert float(sm.N((got - want).subs(T_SYM, 0.3))) == pytest.approx(0.0, abs=1e-14)


# -- what must fall back, and still give the right numbers ---------------------------

@pytest.mark.parametrize("function", [step_branch, interpolated, via_float,
                                      where_late, python_min, sneaky])
def test_untraceable_functions_stay_callbacks(model, function):
    traced = seed_with(model, {model.F: function, model.T: 1.0})
    plan = plan_of(traced)
    assert len(plan.callbacks) == 1 and not plan.expressions
    # The same path as with tracing off, so exactly the same numbers.
    called = seed_with(model, {model.F: function, model.T: 1.0}, trace=False)
    assert np.array_equal(traced.integrate(), called.integrate())


def test_random_noise_stays_a_callback(model):
    assert trace_callable(noisy, Q, T_SYM, 1, t_end=20.0) is None
    plan = plan_of(seed_with(model, {model.F: noisy, model.T: 1.0}))
    assert len(plan.callbacks) == 1 and not plan.expressions


def test_sneaky_branch_caught_by_the_sample_check_and_integrates_correctly(model):
    assert trace_callable(sneaky, Q, T_SYM, 1, t_end=20.0) is None
    sys = seed_with(model, {model.F: sneaky, model.T: 0.0})
    reference = seed_with(model, {model.F: sm.Piecewise(
        (0.0, T_SYM > 5.0), (2.0 * sm.sin(T_SYM), True)), model.T: 0.0})
    # The compiled Piecewise reference is exact; integrators cross the kink
    # at t = 5 with steps of their own, so only tolerance-level agreement.
    assert np.max(np.abs(sys.integrate() - reference.integrate())) < 1e-5


def test_mixed_tuple_traces_only_if_every_value_does(model):
    def half(x, t):
        return np.array([np.sin(t), 1.0 if t > 2 else 0.0])
    plan = plan_of(seed_with(model, {(model.F, model.T): half}))
    assert len(plan.callbacks) == 1 and not plan.expressions


# -- state-dependent inputs ----------------------------------------------------------

def test_state_dependent_function_traces(model):
    states = tuple(multidof_holonomic(model).states)
    (expr,) = trace_callable(state_feedback, states, T_SYM, 1, t_end=20.0)
    q1, q2, _, u1, _, _ = states
    assert sm.simplify(expr - (-2 * q1 + 0.5 * sm.cos(q2) - 0.1 * u1)) == 0
    traced = seed_with(model, {model.F: state_feedback, model.T: 1.0})
    assert not plan_of(traced).callbacks
    called = seed_with(model, {model.F: state_feedback, model.T: 1.0}, trace=False)
    assert np.max(np.abs(traced.integrate() - called.integrate())) < 1e-9


# -- trace_callable on its own -------------------------------------------------------

@pytest.mark.parametrize("function, n", [
    (lambda x, t: np.exp(-t) * np.sqrt(1.0 + x[0] ** 2) + np.tanh(x[1]), 1),
    (lambda x, t: np.arctan2(x[0], 1.0 + t) + np.abs(x[2]) - np.log1p(t), 1),
    (lambda x, t: np.sin(x[:2]) * np.cos(t), 2),
    (lambda x, t: x @ np.array([1.0, -2.0, 0.5]), 1),
    (lambda x, t: [t, 2.0], 2),
    (lambda x, t: np.maximum(np.sin(t), 0.0), 1),
    (lambda x, t: np.float64(3.0) * t ** 2 - x[1] / 4, 1),
])
def test_elementwise_math_traces_and_checks_out(function, n):
    exprs = trace_callable(function, Q, T_SYM, n, x0=np.array([0.1, -0.2, 0.3]),
                           t_end=10.0)
    assert exprs is not None and len(exprs) == n
    f = sm.lambdify((T_SYM, Q), exprs)
    x, t = np.array([0.4, 0.5, -0.6]), 1.7
    assert np.allclose(np.array(f(t, x), dtype=float).ravel(),
                       np.asarray(function(x, t), dtype=float).ravel(), rtol=1e-13)


@pytest.mark.parametrize("function, n", [
    (lambda x, t: np.sin(t, out=np.empty(())), 1),      # out= keyword
    (lambda x, t: np.floor(t), 1),                        # ufunc not traced
    (lambda x, t: np.array([t, t]), 1),                   # wrong number of values
    (lambda x, t: np.array([[t]]), 1),                    # wrong shape
    (lambda x, t: 1.0 if x[0] > 0 else -1.0, 1),          # state-dependent branch
    (lambda x, t: np.array([t], dtype=float), 1),         # float conversion
    (lambda x, t: 1.0 / 0.0, 1),                          # raises
    (lambda x, t: np.log(-1.0 - t * t), 1),               # not finite
])
def test_untraceable(function, n):
    assert trace_callable(function, Q, T_SYM, n, t_end=10.0) is None


def test_called_a_bounded_number_of_times():
    calls = []

    def counted(x, t):
        calls.append(t)
        return np.sin(t)
    assert trace_callable(counted, Q, T_SYM, 1, t_end=10.0) is not None
    assert len(calls) == 1 + 2 + N_SAMPLES  # proxies, twice at (x0, t0), the samples


def test_tracing_off_keeps_every_callback(model):
    sys = seed_with(model, {(model.F, model.T): sin_f_t}, trace=False)
    plan = plan_of(sys)
    assert len(plan.callbacks) == 1 and not plan.expressions


def test_a_function_whose_captured_number_changes_reuses_the_compiled_code():
    """The remembered trace is checked at every integrate(); once the function's
    values change (a swept gain) it is traced again and the new number is a
    runtime parameter: right numbers, and no new code."""
    model = derive()
    sys = multidof_holonomic(model)
    settings = {"gain": 1.0}

    def force(x, t):
        return settings["gain"] * np.sin(t)

    sys.specifieds = {model.F: force, model.T: 0.0}
    sys.times = np.linspace(0.0, 2.0, 21)
    runs = {}
    gains = [1.0 + 0.5 * i for i in range(3 * MAX_RETRACES)]   # many more than the forms
    for gain in gains:
        settings["gain"] = gain
        runs[gain] = sys.integrate()
        assert not plan_of(sys).callbacks
    assert len(sys._engines) == 1
    assert np.abs(runs[gains[1]] - runs[gains[0]]).max() > 1e-4
    sys.trace_inputs = False
    for gain in gains[::4]:
        settings["gain"] = gain
        np.testing.assert_allclose(runs[gain], sys.integrate(), atol=1e-9)


def test_a_function_whose_form_keeps_changing_becomes_a_callback():
    from multibody.models import mass_spring_damper

    sys = mass_spring_damper()
    sys.times = np.linspace(0.0, 0.2, 3)
    settings = {"power": 1}

    def force(x, t):
        return np.sin(t) ** settings["power"] + x[0]

    sys.specifieds = {sys.specifieds_symbols[0]: force}
    for power in range(1, MAX_RETRACES + 4):
        settings["power"] = power
        sys.integrate()
    assert plan_of(sys).callbacks
    assert len(sys._engines) <= MAX_RETRACES + 2  # the traced forms, and the callback's


def test_tiny_noise_is_not_traced():
    rng = np.random.default_rng(1)
    t, q = sm.symbols("t q")
    assert trace_callable(lambda x, t: 1e-13 * rng.standard_normal(), (q,), t, 1) is None


# -- a function not called again between runs (inputs.behaviour_key) ----------------

GAIN = 2.0


def gained(x, t):
    return GAIN * np.sin(t) + math.cos(t)


def _driven(function):
    from multibody.models import mass_spring_damper

    sys = mass_spring_damper()
    sys.specifieds = {"F": function}
    return sys


def test_a_global_rebound_between_runs_is_picked_up():
    global GAIN
    sys = _driven(gained)
    first = sys.integrate()
    try:
        GAIN = 3.0
        second = sys.integrate()
    finally:
        GAIN = 2.0
    direct = _driven(lambda x, t: 3.0 * np.sin(t) + math.cos(t)).integrate()
    assert not np.array_equal(first, second)
    np.testing.assert_allclose(second, direct, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(sys.integrate(), first)   # GAIN back at 2.0


def test_a_list_changed_in_place_between_runs_is_picked_up():
    gains = [2.0]
    sys = _driven(lambda x, t: gains[0] * np.sin(t))
    first = sys.integrate()
    gains[0] = 3.0
    second = sys.integrate()
    direct = _driven(lambda x, t: 3.0 * np.sin(t)).integrate()
    assert not np.array_equal(first, second)
    np.testing.assert_allclose(second, direct, rtol=0, atol=1e-12)


def test_an_unchanged_function_is_not_called_again(monkeypatch):
    import multibody.inputs as inputs

    sys = _driven(gained)
    first = sys.integrate()
    checks = []
    real = inputs.Callback.check
    monkeypatch.setattr(inputs.Callback, "check",
                        lambda self, x0, t0: checks.append(t0) or real(self, x0, t0))
    np.testing.assert_array_equal(sys.integrate(), first)
    assert not checks                                 # its code, numbers and np: the same
    sys.initial_conditions["x"] = 0.5                 # another start: checked there
    sys.integrate()
    assert checks == [0.0]


@pytest.mark.parametrize("function", [
    lambda x, t: np.random.normal() * t,          # NumPy's random state
    lambda x, t: float(open(__file__).read(1) == "x") * t,   # a file  # noqa: SIM115
    lambda x, t: np.loadtxt(__file__)[0] * t,
    interpolated.__get__(1),                      # a bound method
])
def test_functions_that_read_what_can_change_have_no_key(function):
    from multibody.inputs import behaviour_key

    assert behaviour_key(function) is None


def test_a_key_is_of_the_very_same_objects():
    from multibody.inputs import _same_behaviour, behaviour_key

    def make(a):
        return lambda x, t: a * np.sin(t)
    f = make(2.0)
    key = behaviour_key(f)
    assert key is not None and _same_behaviour(key, f)
    assert _same_behaviour(key, make(2.0))         # the same code, the same 2.0
    assert not _same_behaviour(key, make(2.5))
    f.__defaults__ = (1.0,)
    assert not _same_behaviour(key, f)
