"""Events located during integration, against closed-form crossing times."""

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody import Event, System
from multibody.errors import InputError
from multibody.models import mass_spring_damper

METHODS = ["RK45", "DOP853", "Radau", "BDF", "LSODA"]


@pytest.fixture
def oscillator():
    """x'' = -x, x(0) = 1: x = cos t, crossing zero downwards at pi/2 + 2 k pi."""
    sys = mass_spring_damper(k=1.0)
    sys.times = np.linspace(0.0, 10.0, 21)
    return sys


@pytest.mark.parametrize("method", METHODS)
def test_crossing_times_are_as_accurate_as_the_integration(oscillator, method):
    x = oscillator.states[0]
    errors = []
    for rtol in (1e-6, 1e-10):
        oscillator.integrate(method=method, rtol=rtol, atol=rtol * 1e-2,
                             events=[Event(x, direction=-1, name="down")])
        events = oscillator.results.events
        assert list(events.columns) == ["event", "t", "x", "v"]
        assert list(events["event"]) == ["down", "down"]
        error = np.abs(events["t"].to_numpy() - [np.pi / 2, 5 * np.pi / 2]).max()
        errors.append(error)
        # the state recorded is on the interpolant at the root: x there is ~0
        assert np.abs(events["x"]).max() < 1e-12
        np.testing.assert_allclose(events["v"], -1.0, atol=10 * error + 1e-9)
    assert errors[1] < 1e-8 and errors[1] < errors[0] / 50   # not one step's length


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_directions_and_a_terminal_event(oscillator, backend):
    oscillator.backend = backend
    x, v = oscillator.states
    oscillator.integrate(method="RK45", events=[Event(x, name="both"),
                                                Event(x, direction=1, name="up"),
                                                Event(v - 0.5, direction=-1, name="v down")])
    events = oscillator.results.events
    both = events[events.event == "both"]["t"].to_numpy()
    np.testing.assert_allclose(both, np.pi / 2 + np.pi * np.arange(3), atol=1e-7)
    np.testing.assert_allclose(events[events.event == "up"]["t"], [1.5 * np.pi], atol=1e-7)
    # v = -sin t = 0.5 decreasing: t = 2 pi + pi/6 (and 5 pi/6 + ...: increasing there)
    np.testing.assert_allclose(events[events.event == "v down"]["t"], [2 * np.pi - np.pi / 6],
                               atol=1e-7)
    assert list(events["t"]) == sorted(events["t"])
    states = oscillator.integrate(method="RK45",
                                  events=[Event(x - 0.5, terminal=True, direction=-1)])
    results = oscillator.results
    assert results.stopped == ("x(t) - 0.5", pytest.approx(np.pi / 3, abs=1e-7))
    assert "stopped at t = 1.04719755 by the terminal event" in results.message
    assert len(states) == len(results.times) == 3         # 0, 0.5, 1.0 <= pi/3
    np.testing.assert_allclose(results.times, [0.0, 0.5, 1.0])
    np.testing.assert_allclose(states[:, 0], np.cos(results.times), atol=1e-8)


@pytest.mark.parametrize("method, backend", [("DOP853", "c"), ("BDF", "c"),
                                             ("DOP853", "numpy")])
def test_falling_ball_hits_the_ground(method, backend):
    """h - g t^2 / 2 = 0 at t = sqrt(2 h / g): a terminal event in closed form."""
    y, v = me.dynamicsymbols("y v")
    g, h = sm.symbols("g h")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", y * N.y)
    P.set_vel(N, v * N.y)
    kane = me.KanesMethod(N, [y], [v], kd_eqs=[y.diff() - v])
    kane.kanes_equations([me.Particle("ball", P, 1)], [(P, -g * N.y)])
    sys = System(kane, constants={g: 9.81, h: 2.0}, outputs={"height": y - h},
                 initial_conditions={y: 2.0}, times=np.linspace(0, 2, 201), backend=backend)
    assert h in sys.constants_symbols                    # only the output uses it
    sys.integrate(method=method, rtol=1e-10, atol=1e-12,
                  events=[Event(y, terminal=True, name="ground")])
    (t_hit,) = sys.results.events["t"]
    assert t_hit == pytest.approx(np.sqrt(2 * 2.0 / 9.81), abs=1e-9)
    assert sys.results.times[-1] <= t_hit < sys.results.times[-1] + 0.01
    np.testing.assert_allclose(sys.results["height"], sys.results["y"] - 2.0)


def test_event_of_an_input_given_as_expression_or_function(oscillator):
    """The event sees the inputs as the equations do, however they are given."""
    F = oscillator.specifieds_symbols[0]
    t = me.dynamicsymbols._t
    for value in (0.8 * sm.sin(t), lambda x, t: 0.8 * np.sin(t)):
        oscillator.specifieds = {F: value}
        oscillator.trace_inputs = False
        oscillator.integrate(events=[Event(F - 0.4, direction=1)])
        np.testing.assert_allclose(oscillator.results.events["t"].to_numpy()[:2],
                                   [np.pi / 6, 2 * np.pi + np.pi / 6], atol=1e-8)


@pytest.mark.parametrize("method", ["RK45", "Radau"])
def test_python_function_events(oscillator, method):
    oscillator.integrate(method=method,
                         events=[Event(lambda x, t: x[0] + 0.5, direction=-1, name="f"),
                                 Event(oscillator.states[0], direction=-1)])
    events = oscillator.results.events
    t_f = events[events.event == "f"]["t"].to_numpy()
    np.testing.assert_allclose(t_f[:2], [2 * np.pi / 3, 2 * np.pi + 2 * np.pi / 3], atol=1e-7)


def test_numbers_in_events_are_parameters_not_recompiled(oscillator):
    x = oscillator.states[0]
    oscillator.integrate(events=[Event(x - 0.5)])
    size = len(oscillator._analysis)
    oscillator.integrate(events=[Event(x - 0.7)])
    assert len(oscillator._analysis) == size
    assert oscillator.results.events["t"][0] == pytest.approx(np.arccos(0.7), abs=1e-8)


def test_bad_events_are_refused_before_integrating(oscillator):
    x, v = oscillator.states
    z = me.dynamicsymbols("z")
    with pytest.raises(InputError, match=r"uses z\(t\), which the system does not have"):
        oscillator.integrate(events=[Event(x - z)])
    with pytest.raises(InputError, match="uses w"):
        oscillator.integrate(events=[Event(x - sm.Symbol("w"))])
    with pytest.raises(InputError, match="derivative"):
        oscillator.integrate(events=[Event(x.diff())])
    with pytest.raises(InputError, match="direction must be 0, 1 or -1"):
        Event(x, direction=2)
    with pytest.raises(InputError, match=r"multibody\.Event"):
        oscillator.integrate(events=[x])
    with pytest.raises(InputError, match="failed when called as f"):
        oscillator.integrate(events=[Event(lambda x, t: x[7])])
    # the results' table names the event that fired: two with one name are ambiguous
    with pytest.raises(InputError, match="two events are labelled 'zero'"):
        oscillator.integrate(events=[Event(x, name="zero"), Event(v, name="zero")])
    with pytest.raises(InputError, match=r"labelled 'x\(t\)'.*name="):
        oscillator.integrate(events=[Event(x, direction=1), Event(x, direction=-1)])


@pytest.mark.parametrize("method", ["DOP853", "LSODA"])
def test_a_zero_at_the_start_is_not_an_event(oscillator, method):
    v = oscillator.states[1]                       # v(0) = 0, then v = -sin t
    oscillator.integrate(method=method, events=[Event(v, terminal=True)])
    assert oscillator.results.stopped[1] == pytest.approx(np.pi, abs=1e-7)


def test_no_events_is_an_empty_table(oscillator):
    oscillator.integrate()
    assert len(oscillator.results.events) == 0
    assert list(oscillator.results.events.columns) == ["event", "t", "x", "v"]


@pytest.mark.parametrize("method", ["RK45", "DOP853", "Radau", "LSODA"])
def test_an_event_functions_own_error_reaches_the_user(oscillator, method):
    def g(x, t):
        if t > 3.0:
            raise ZeroDivisionError("my bug at t > 3")
        return x[0]
    with pytest.raises(ZeroDivisionError, match="my bug"):
        oscillator.integrate(method=method, events=[Event(g)])


@pytest.mark.parametrize("method", ["DOP853", "Radau", "LSODA"])
def test_an_event_without_a_value_is_an_error_not_a_crossing(oscillator, method):
    from multibody.errors import IntegrationError

    def g(x, t):
        return np.nan if 2.0 <= t < 3.0 else 2.5 - t
    with pytest.raises(IntegrationError, match="NaN"):
        oscillator.integrate(method=method, events=[Event(g)])
    x = oscillator.states[0]
    with pytest.raises(IntegrationError, match="NaN"):   # a compiled expression too
        oscillator.integrate(method=method, events=[Event(sm.sqrt(x - 0.5))])


def test_the_stiffness_warning_stays_when_a_terminal_event_ends_the_run():
    from multibody.integrators.notices import StiffnessWarning

    sys = mass_spring_damper(c=1e4)
    sys.times = np.linspace(0.0, 1.0, 21)
    x = sys.states[0]
    with pytest.warns(StiffnessWarning):
        sys.integrate(method="DOP853", events=[Event(x - 0.9999, terminal=True)])  # t ~ 0.25
    assert len(sys.results.times) < 21


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_outputs_beside_an_event_with_a_number(oscillator, backend):
    """An event's number is a runtime parameter; the outputs still evaluate on both backends."""
    oscillator.backend = backend
    x, v = oscillator.states
    oscillator.outputs["energy"] = (x ** 2 + v ** 2) / 2
    oscillator.integrate(method="RK45", rtol=1e-10, atol=1e-12,
                         events=[Event(x - 0.5, direction=-1)])
    results = oscillator.results
    np.testing.assert_allclose(results.events["t"], [np.pi / 3, 2 * np.pi + np.pi / 3],
                               atol=1e-8)
    np.testing.assert_allclose(results.outputs["energy"], 0.5, atol=1e-9)


def _damped_oscillator_roots(level: float, t_end: float) -> tuple[list, list]:
    """Closed-form crossings of x = level for x'' + 0.4 x' + 4 x = 0, x(0) = 1, x'(0) = 0.

    x = e^{-0.2 t} (cos w t + 0.2 / w sin w t), w = sqrt(3.96); the roots by
    brentq on that formula (rising ones, falling ones), never on multibody's output.
    """
    from scipy.optimize import brentq

    w = np.sqrt(3.96)

    def g(t):
        return np.exp(-0.2 * t) * (np.cos(w * t) + 0.2 / w * np.sin(w * t)) - level
    grid = np.linspace(1e-9, t_end, 20001)
    values = g(grid)
    rising, falling = [], []
    for a, b, ga, gb in zip(grid[:-1], grid[1:], values[:-1], values[1:]):
        if ga * gb < 0:
            root = brentq(g, a, b, xtol=1e-15)
            (rising if gb > ga else falling).append(root)
    return rising, falling


@pytest.mark.parametrize("method", ["DOP853", "RK45", "BDF"])
def test_a_relation_means_exactly_the_crossing_it_names(method):
    # Issue 17 item 6: Event(x > 0) reported times where x was -0.17 (the
    # relation compiled as a 0/1 step), Event(Eq(x, 0.5)) found nothing.
    sys = mass_spring_damper(c=0.4, k=4.0)          # m = 1, x(0) = 1
    sys.times = np.linspace(0.0, 8.0, 41)
    x = sys.states[0]
    up, down = _damped_oscillator_roots(0.0, 8.0)
    up_half, down_half = _damped_oscillator_roots(0.5, 8.0)
    cases = [(x > 0, up), (x >= 0, up), (x < 0, down),
             (0 > x, down),  # noqa: SIM300 - a user's spelling: sympy reverses it to x < 0
             (sm.Eq(x, 0.5), sorted(up_half + down_half)), (x < 0.5, down_half),
             (x - 0.5 > 0, up_half)]
    assert len(up) >= 2 and len(down) >= 2 and len(up_half + down_half) >= 3
    for relation, want in cases:
        sys.integrate(method=method, rtol=1e-10, atol=1e-12, events=[Event(relation)])
        events = sys.results.events
        assert list(events["event"]) == [str(relation)] * len(want), relation
        np.testing.assert_allclose(events["t"], want, atol=1e-7, err_msg=str(relation))
    # the direction of Eq is the user's; a terminal inequality stops on entering
    sys.integrate(method=method, events=[Event(sm.Eq(x, 0.5), direction=1)])
    np.testing.assert_allclose(sys.results.events["t"], up_half, atol=1e-7)
    sys.integrate(method=method, events=[Event(x > 0, terminal=True)])
    assert sys.results.stopped[1] == pytest.approx(up[0], abs=1e-7)


def test_a_relation_that_names_no_crossing_is_refused_with_the_expression_form(oscillator):
    x = oscillator.states[0]
    with pytest.raises(InputError, match=r"Event\(x\(t\) - 0.5, direction=-1\)"):
        Event(x > 0.5, direction=-1)
    for bad in (sm.Ne(x, 0), sm.And(x > 0, x < 1), True):
        with pytest.raises(InputError, match=r"Event\(lhs - rhs\)"):
            Event(bad)
    assert Event(x > 0.5, direction=1).direction == 1 and Event(x).direction == 0
