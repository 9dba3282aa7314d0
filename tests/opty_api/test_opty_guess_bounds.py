"""opty's ``create_linear_initial_guess`` and ``eom_bounds``, against opty 1.5 itself."""

import numpy as np
import pytest
import sympy as sm

pytest.importorskip("cyipopt")
opty_dc = pytest.importorskip("opty.direct_collocation")
opty_utils = pytest.importorskip("opty.utils")

from multibody.opty import OptyInputError, Problem  # noqa: E402

I, m, g, d, t, h = sm.symbols("I, m, g, d, t, h")
theta, omega, T = sm.symbols("theta, omega, T", cls=sm.Function)
STATES = (theta(t), omega(t))
EOM = sm.Matrix([theta(t).diff() - omega(t),
                 I * omega(t).diff() + m * g * d * sm.sin(theta(t)) - T(t)])


def _both(N, interval, instance, bounds, par_map, method="backward euler", eom_bounds=None):
    """The same pendulum problem made by opty (numpy backend) and by multibody.opty."""
    unknown = sorted({I, m, g, d} - set(par_map), key=str)
    if isinstance(interval, sm.Symbol):
        unknown.append(interval)
    obj, grad = opty_utils.create_objective_function(
        sm.Integral(T(t) ** 2, t), STATES, (T(t),), tuple(unknown), N, interval, method, t)
    common = dict(known_parameter_map=par_map, instance_constraints=instance, bounds=bounds,
                  time_symbol=t, integration_method=method)
    if eom_bounds is not None:
        common["eom_bounds"] = eom_bounds
    theirs = opty_dc.Problem(obj, grad, EOM, STATES, N, interval, backend="numpy", **common)
    ours = Problem(obj, grad, EOM, STATES, N, interval, **common)
    return theirs, ours


PAR = {I: 1.0, m: 1.0, g: 9.81, d: 1.0}


@pytest.mark.parametrize("case", ["ends", "midway", "one-sided bounds", "two states"])
def test_linear_guess_of_a_fixed_interval_is_optys(case):
    N, duration = 21, 10.0
    instance = [theta(0.0), theta(duration) - np.pi, omega(0.0), omega(duration)]
    bounds = {T(t): (-2.0, 2.0)}
    par = PAR
    if case == "midway":
        instance.append(theta(5.0) - 1.0)
    if case == "one-sided bounds":
        bounds = {T(t): (-np.inf, 3.0), m: (0.5, np.inf), theta(t): (-4.0, 4.0)}
        par = {I: 1.0, g: 9.81, d: 1.0}                       # m is found
    if case == "two states":
        instance = [theta(0.0) - omega(0.0), theta(duration) - np.pi, omega(duration)]
    theirs, ours = _both(N, duration / (N - 1), tuple(instance), bounds, par)
    expected = theirs.create_linear_initial_guess()
    got = ours.create_linear_initial_guess()
    assert got.shape == (ours.num_free,) == expected.shape
    np.testing.assert_array_equal(got, expected)


@pytest.mark.parametrize("bounded", [True, False])
def test_linear_guess_of_a_free_interval_is_optys(bounded):
    N = 31
    instance = (theta(0 * h), theta((N - 1) * h) - np.pi, omega(0 * h), omega((N - 1) * h))
    bounds = {T(t): (-2.0, 2.0)}
    if bounded:
        bounds[h] = (0.0, 0.5)
    theirs, ours = _both(N, h, instance, bounds, PAR)
    for end_time in (1.0, 6.0):
        np.testing.assert_array_equal(ours.create_linear_initial_guess(end_time),
                                      theirs.create_linear_initial_guess(end_time))


def test_eom_bounds_loosen_an_equation_as_opty_does():
    # Lifted to 1 rad in 2 s, the torque equation within +-0.5 N m at every interval:
    # a free push of up to 0.5 helps the motor, so the least effort drops; opty and
    # multibody.opty agree.
    N, duration = 41, 2.0
    instance = (theta(0.0), theta(duration) - 1.0, omega(0.0), omega(duration))
    eom_bounds = {1: (-0.5, 0.5)}
    theirs, ours = _both(N, duration / (N - 1), instance, {T(t): (-20.0, 20.0)}, PAR,
                         eom_bounds=eom_bounds)
    assert ours.eom_bounds == theirs.eom_bounds == eom_bounds
    z = np.random.default_rng(0).normal(size=ours.num_free)
    np.testing.assert_allclose(ours.con(z), theirs.con(z), rtol=1e-12, atol=1e-12)
    guess = theirs.create_linear_initial_guess()
    for p in (theirs, ours):
        p.add_option("print_level", 0)
        p.add_option("tol", 1e-10)
    loose, info = ours.solve(guess)
    assert info["status"] == 0, info["status_msg"]
    their_loose, their_info = theirs.solve(guess)
    assert their_info["status"] == 0, their_info["status_msg"]
    assert info["obj_val"] == pytest.approx(their_info["obj_val"], rel=1e-6)
    defects = ours.con(loose)[N - 1:2 * (N - 1)]
    assert defects.min() >= -0.5 - 1e-8 and defects.max() <= 0.5 + 1e-8
    assert np.abs(defects).max() == pytest.approx(0.5, abs=1e-6)    # the bound is used
    _, tight = _both(N, duration / (N - 1), instance, {T(t): (-20.0, 20.0)}, PAR)
    tight.add_option("tol", 1e-10)
    _, tight_info = tight.solve(guess)
    assert info["obj_val"] < tight_info["obj_val"]


def test_eom_bounds_that_cannot_be_right():
    instance = (theta(0.0), omega(0.0))

    def make(eom_bounds):
        return Problem(lambda z: 0.0, lambda z: np.zeros_like(z), EOM, STATES, 11, 0.1,
                       known_parameter_map=PAR, instance_constraints=instance, time_symbol=t,
                       eom_bounds=eom_bounds)

    # opty's words for a key that is no equation's index
    with pytest.raises(OptyInputError, match=r"Keys \[2\] in eom_bounds do not correspond"):
        make({2: (0.0, 1.0)})
    with pytest.raises(OptyInputError, match=r"eom_bounds\[0\] = \(1.0, 0.0\)"):
        make({0: (1.0, 0.0)})
    with pytest.raises(OptyInputError, match=r"eom_bounds\[1\] must be a pair"):
        make({1: 0.5})


def test_check_bounds_conflict_names_the_symbol():
    instance = (theta(0.0), omega(0.0))
    _, ours = _both(11, 0.1, instance, {T(t): (-2.0, 2.0)}, PAR)
    z = np.zeros(ours.num_free)
    ours.check_bounds_conflict(z)
    z[-1] = 3.0
    with pytest.raises(OptyInputError, match=r"The initial guesses for \[T\(t\)\] are in "
                                             "conflict with their bounds"):
        ours.solve(z, respect_bounds=True)
