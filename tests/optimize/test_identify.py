"""Parameter identification: constants and initial states recovered from noisy simulated data."""

import numpy as np
import pandas as pd
import pytest

from multibody.models import mass_spring_damper, multidof_holonomic
from multibody.models.mass_spring_damper import closed_form
from multibody.optimize import OptimizeInputError, identify

SEED_UNKNOWNS = {"k": (1.0, 200.0), "c": (0.1, 50.0), "k_T": (0.1, 50.0)}
SEED_GUESS = {"k": 50.0, "c": 8.0, "k_T": 8.0}
SEED_TRUE = np.array([60.0, 10.0, 10.0])
NOISE = 0.01


@pytest.fixture(scope="module")
def seed():
    """The seed at 200 times over 20 s, and its exact states there."""
    system = multidof_holonomic()
    times = np.linspace(0.0, 20.0, 200)
    system.times = times
    return system, times, system.integrate()


@pytest.fixture(scope="module")
def msd():
    """The damped oscillator, c = 0.4, k = 4, x0 = 1, and its closed-form x at 101 times."""
    system = mass_spring_damper(c=0.4, k=4.0)
    times = np.linspace(0.0, 10.0, 101)
    return system, times, closed_form(times, 1.0, 0.4, 4.0, 1.0, 0.0)


def values(fit):
    return np.array(list(fit.values.values()))


def errors(fit):
    return np.array(list(fit.standard_errors.values()))


def test_the_seed_constants_are_recovered_within_a_few_standard_errors(seed):
    system, times, exact = seed
    before = dict(system.constants)
    noisy = exact + np.random.default_rng(0).normal(0.0, NOISE, exact.shape)
    fit = system.identify(SEED_UNKNOWNS, noisy, times, guess=SEED_GUESS)
    assert fit.success, fit.message
    assert [str(s) for s in fit.constants] == ["k", "c", "k_T"]
    assert np.all(np.abs(values(fit) - SEED_TRUE) < 4.0 * errors(fit))
    assert np.all(errors(fit) / SEED_TRUE < 1e-2)
    assert fit.sigma == pytest.approx(NOISE, rel=0.1)
    assert system.constants == before              # the user's system is left as it was
    assert set(fit.residuals) == {str(s)[:-3] for s in system.states}
    assert fit.trajectory.states.shape == exact.shape


def test_the_standard_errors_match_the_scatter_over_noise_draws(seed):
    system, times, exact = seed
    fits = [system.identify(SEED_UNKNOWNS, exact + np.random.default_rng(n).normal(
        0.0, NOISE, exact.shape), times, guess=SEED_GUESS) for n in range(1, 7)]
    scatter = np.std([values(f) for f in fits], axis=0, ddof=1)
    reported = np.mean([errors(f) for f in fits], axis=0)
    # Six draws: the sample standard deviation is within a factor 2 of the true one
    # with high probability.
    assert np.all((scatter / reported > 0.5) & (scatter / reported < 2.0)), (scatter, reported)


def test_the_standard_errors_are_those_of_the_closed_form_jacobian(msd):
    system, times, exact = msd
    noisy = exact + np.random.default_rng(1).normal(0.0, NOISE, exact.shape)
    fit = identify(system, {"c": (0.0, 5.0), "k": (0.1, 20.0)}, {"x": noisy}, times,
                   guess={"c": 1.0, "k": 2.0})
    p, h = np.array([0.4, 4.0]), 1e-6
    jac = np.column_stack([(closed_form(times, 1.0, *(p + d), 1.0, 0.0)
                            - closed_form(times, 1.0, *(p - d), 1.0, 0.0)) / (2 * h)
                           for d in np.eye(2) * h])
    expected = fit.sigma * np.sqrt(np.diag(np.linalg.inv(jac.T @ jac)))
    np.testing.assert_allclose(errors(fit), expected, rtol=0.02)
    assert np.all(np.abs(values(fit) - p) < 4.0 * expected)


def test_an_unknown_initial_condition_is_recovered(msd):
    system, times, _ = msd
    exact = closed_form(times, 1.0, 0.4, 4.0, 0.7, 0.3)
    noisy = exact + np.random.default_rng(2).normal(0.0, NOISE, exact.shape)
    fit = system.identify({"k": (0.1, 20.0), "x": (-2.0, 2.0), "v": (-2.0, 2.0)},
                          {"x": noisy}, times, guess={"k": 3.0, "x": 0.0, "v": 0.0})
    assert fit.success
    found = {str(s)[:-3] if str(s).endswith("(t)") else str(s): v for s, v in fit.values.items()}
    se = {str(s)[:-3] if str(s).endswith("(t)") else str(s): v
          for s, v in fit.standard_errors.items()}
    for name, true in {"k": 4.0, "x": 0.7, "v": 0.3}.items():
        assert abs(found[name] - true) < 4.0 * se[name], name
    assert [str(s) for s in fit.initial_conditions] == ["x(t)", "v(t)"]
    assert system.initial_conditions[system.states[0]] == 1.0


def test_missing_samples_are_left_out(msd):
    system, times, exact = msd
    rng = np.random.default_rng(3)
    noisy = exact + rng.normal(0.0, NOISE, exact.shape)
    noisy[rng.random(times.size) < 0.3] = np.nan
    noisy[40:60] = np.nan
    frame = pd.DataFrame({"x": noisy})
    fit = identify(system, {"c": (0.0, 5.0), "k": (0.1, 20.0)}, frame, times,
                   guess={"c": 1.0, "k": 2.0})
    assert fit.success
    assert np.all(np.abs(values(fit) - [0.4, 4.0]) < 4.0 * errors(fit))
    assert np.array_equal(np.isnan(fit.residuals["x"]), np.isnan(noisy))


def test_outputs_are_data_too(msd):
    _, times, exact = msd
    system = mass_spring_damper(c=0.4, k=4.0)
    k = next(s for s in system.constants_symbols if str(s) == "k")
    system.outputs = {"spring": -k * system.states[0]}
    noisy = -4.0 * exact + np.random.default_rng(4).normal(0.0, NOISE, exact.shape)
    fit = identify(system, {"c": (0.0, 5.0), "k": (0.1, 20.0)}, {"spring": noisy}, times,
                   guess={"c": 1.0, "k": 3.0})
    assert fit.success
    assert np.all(np.abs(values(fit) - [0.4, 4.0]) < 4.0 * errors(fit))


def test_a_start_before_the_first_sample(msd):
    system, times, exact = msd
    fit = identify(system, {"k": (0.1, 20.0)}, {"x": exact[10:]}, times[10:], start=0.0,
                   guess={"k": 3.0})
    assert fit.values[next(iter(fit.values))] == pytest.approx(4.0, rel=1e-6)


def test_multiple_shooting_finds_what_single_shooting_misses(pendulum):
    """A pendulum swinging from 2.8 rad for 30 s, g guessed 3: single shooting stalls."""
    model = pendulum
    system = model.system
    system.specifieds = {model.T: 0.0}
    system.initial_conditions = {model.theta: 2.8, model.omega: 0.0}
    times = np.linspace(0.0, 30.0, 301)
    system.times = times
    noisy = system.integrate() + np.random.default_rng(5).normal(0.0, NOISE, (301, 2))
    single = system.identify({"g": (0.5, 50.0)}, noisy, times, guess={"g": 3.0})
    assert single.sigma > 100 * NOISE                  # a local minimum, far off
    fit = system.identify({"g": (0.5, 50.0)}, noisy, times, guess={"g": 3.0}, segments=10)
    assert fit.success and fit.sigma == pytest.approx(NOISE, rel=0.1)
    assert abs(fit.values[model.g] - 9.81) < 4.0 * fit.standard_errors[model.g]


@pytest.mark.parametrize("change, message", [
    (dict(unknowns={"kk": (0, 1)}), "'kk' is not a constant or state"),
    (dict(unknowns={"k": (5, 1)}), "bounds of k are (5, 1)"),
    (dict(unknowns={"k": 3.0}), "bounds of k must be (lo, hi)"),
    (dict(guess={"k": 30.0}), "guess of k, 30, is outside its bounds (0.1, 20)"),
    (dict(guess={"c": 1.0}), "'c' is not one of the unknowns"),
    (dict(data=np.zeros((101, 3))), "(101, 2) for states x, v; it is (101, 3)"),
    (dict(data={"x": np.zeros(100)}), "data['x'] has shape (100,)"),
    (dict(data={"x": np.full(101, np.nan)}), "data['x'] has no finite sample"),
    (dict(data={"y": np.zeros(101)}), "'y' is not a state or output"),
    (dict(data={"x": np.r_[np.inf, np.zeros(100)]}), "data['x'] has an infinite sample"),
    (dict(times=np.r_[0.0, 0.2, 0.1, np.linspace(0.3, 10, 98)]),
     "times[2] = 0.1 follows times[1] = 0.2"),
    (dict(times=np.zeros((101, 1))), "times must be 1-D"),
    (dict(start=1.0), "start = 1 is after the first sample time 0"),
    (dict(weights={"v": 1.0}), "weights['v']: v is not in the data"),
    (dict(segments=1), "segments = 1 must be from 2 to the number of times - 1, 100"),
])
def test_bad_input_is_named_before_any_work(msd, change, message, monkeypatch):
    system, times, exact = msd
    calls = []
    monkeypatch.setattr(type(system), "integrate", lambda *a, **k: calls.append(1))
    arguments = dict(unknowns={"k": (0.1, 20.0)}, data={"x": exact}, times=times, guess=None)
    options = {key: change.pop(key) for key in ("start", "weights", "segments") if key in change}
    arguments.update(change)
    with pytest.raises(OptimizeInputError) as error:
        identify(system, **arguments, **options)
    assert message in str(error.value)
    assert not calls


def test_data_and_unknowns_by_symbol(msd):
    system, times, exact = msd
    x = system.states[0]
    k = next(s for s in system.constants_symbols if str(s) == "k")
    fit = identify(system, {k: (0.1, 20.0)}, {x: exact}, times, guess={k: 3.0})
    assert list(fit.constants) == [k] and fit.constants[k] == pytest.approx(4.0, rel=1e-6)
