"""The Carvallo-Whipple bicycle against the benchmark of Meijaard et al. (2007).

The model is derived here with Kane's method (nonholonomic rolling, pitch
dependent); these numbers are the paper's (Tables 1 and 2, and the
coefficient matrices of its linearized equations), not ours.
"""

import numpy as np
import pytest

from multibody import Event
from multibody.demos import lean_steer_matrix, weave_and_capsize_speeds

G = 9.81
# M q'' + v C1 q' + (g K0 + v^2 K2) q = f, q = [roll, steer] (Meijaard et al. 2007, eq. A 21)
M = np.array([[80.81722, 2.31941332208709], [2.31941332208709, 0.29784188199686]])
C1 = np.array([[0.0, 33.86641391492494], [-0.85035641456978, 1.68540397397560]])
K0 = np.array([[-80.95, -2.59951685249872], [-2.59951685249872, -0.80329488458618]])
K2 = np.array([[0.0, 76.59734589573222], [0.0, 2.65431523794604]])

# Table 2: weave (real, imaginary), capsize, castering eigenvalues at v = 0 ... 10 m/s.
TABLE_2 = {
    1: (3.52696170990070, 0.80774027519930, -3.13423125066578, -7.11008014637442),
    2: (2.68234517512745, 1.68066296590675, -3.07158645641514, -8.67387984831735),
    3: (1.70675605663975, 2.31582447384325, -2.63366137253667, -10.35101467245920),
    4: (0.41325331521125, 3.07910818603206, -1.42944427361326, -12.15861426576447),
    5: (-0.77534188219585, 4.46486771378823, -0.32286642900409, -14.07838969279822),
    6: (-1.52644486584142, 5.87673060598709, -0.00406690076970, -16.08537123098026),
    7: (-2.13875644258362, 7.19525913329805, 0.10268170574766, -18.15788466125262),
    8: (-2.69348683581097, 8.46037971396931, 0.14327879765713, -20.27940894394569),
    9: (-3.21675402252485, 9.69377351531791, 0.15790184030917, -22.43788559040858),
    10: (-3.72016840437287, 10.90681139476287, 0.16105338653172, -24.62459635017404),
}


def benchmark_a(v: float) -> np.ndarray:
    inverse = np.linalg.inv(M)
    return np.block([[np.zeros((2, 2)), np.eye(2)],
                     [-inverse @ (G * K0 + v ** 2 * K2), -v * inverse @ C1]])


@pytest.mark.parametrize("v", [0.0, 2.0, 5.0, 5.2, 8.0])
def test_lean_and_steer_rows_are_the_benchmark_matrices(bicycle, v):
    np.testing.assert_allclose(lean_steer_matrix(bicycle, v), benchmark_a(v), rtol=0,
                               atol=1e-12 * max(1.0, v ** 2) * 40)


def test_inputs_enter_through_the_inverse_mass_matrix(bicycle):
    lin = bicycle.linearize({"q4": 0.0, "q7": 0.0, "u4": 0.0, "u7": 0.0, "u6": -5.0 / 0.3})
    assert [str(s) for s in lin.inputs] == ["T_roll(t)", "T_steer(t)"]
    rows = [lin.state_names.index(n) for n in ("q4", "q7", "u4", "u7")]
    np.testing.assert_allclose(lin.B[rows], np.vstack([np.zeros((2, 2)), np.linalg.inv(M)]),
                               atol=1e-13)
    assert lin.state_names == ["q1", "q2", "q3", "q4", "q6", "q7", "q8", "u4", "u6", "u7"]
    # the pitch is the dependent coordinate: solved upright to the steer axis tilt
    pitch = lin.operating_point[bicycle.coordinates[-1]]
    assert pitch == pytest.approx(np.pi / 10, abs=1e-15)


@pytest.mark.parametrize("v", sorted(TABLE_2))
def test_eigenvalues_are_table_2(bicycle, v):
    weave_re, weave_im, capsize, castering = TABLE_2[v]
    expected = np.sort_complex([weave_re + 1j * weave_im, weave_re - 1j * weave_im,
                                capsize, castering])
    values = np.sort_complex(np.linalg.eigvals(lean_steer_matrix(bicycle, v)))
    np.testing.assert_allclose(values, expected, rtol=1e-11, atol=1e-11)


def test_full_reduced_model_at_5_ms_has_the_benchmark_eigenvalues_and_zeros(bicycle):
    lin = bicycle.linearize({"q4": 0.0, "q7": 0.0, "u4": 0.0, "u7": 0.0, "u6": -5.0 / 0.3})
    values = lin.eigenvalues()
    nonzero = np.sort_complex(values[np.abs(values) > 1e-9])
    expected = np.sort_complex([-14.07838969279822, -0.32286642900409,
                                -0.77534188219585 + 4.46486771378823j,
                                -0.77534188219585 - 4.46486771378823j])
    np.testing.assert_allclose(nonzero, expected, atol=1e-8)
    assert (np.abs(values) <= 1e-9).sum() == 6        # yaw, contact point, wheel angles, u6
    modes = lin.modes()
    weave = modes[np.isclose(modes["imag"], 4.46486771378823)].iloc[0]
    assert weave["frequency_hz"] == pytest.approx(4.46486771378823 / (2 * np.pi))


def test_weave_and_capsize_speeds(bicycle):
    v_weave, v_capsize = weave_and_capsize_speeds(bicycle)
    assert v_weave == pytest.approx(4.29238253634111, abs=1e-8)
    assert v_capsize == pytest.approx(6.02426201538837, abs=1e-8)


def test_simulations_at_5_and_3_ms(bicycle, bicycle_model):
    """Self-stable at 5 m/s (the lean decays), the weave grows at 3 m/s; small pushes
    follow the benchmark's linear equations (not our linearization: its matrices)."""
    from scipy.linalg import expm

    m = bicycle_model
    sys = bicycle
    saved = dict(sys.initial_conditions), sys.times
    try:
        sys.times = np.linspace(0.0, 2.0, 201)
        growth = {}
        for speed in (5.0, 3.0):
            sys.initial_conditions = {**{q: 0.0 for q in m.q if q is not m.q[4]},
                                      m.u[1]: 0.01, m.u[3]: -speed / 0.3}
            sys.integrate(events=[Event(m.q[3], name="upright")])
            roll = sys.results["q4"]
            a = benchmark_a(speed)
            linear = np.array([(expm(a * t) @ [0.0, 0.0, 0.01, 0.0])[0] for t in sys.times])
            peak = np.abs(linear).max()
            assert np.abs(roll - linear).max() < 0.02 * peak
            growth[speed] = np.abs(roll[150:]).max() / np.abs(roll[:50]).max()
            events = sys.results.events
            assert len(events) >= 1 and np.abs(events["q4"]).max() < 1e-12
            # the rolling constraints hold along the run (they are only integrated)
            assert np.abs(sys.results.residuals).max() < 1e-8
        assert growth[5.0] < 0.5 and growth[3.0] > 5
    finally:
        sys.initial_conditions, sys.times = saved


def test_upright_steady_motion_is_an_equilibrium_of_the_speeds(bicycle):
    """From a leaned guess, with the steer held, Gauss-Newton finds the upright roll."""
    state = bicycle.equilibrium(guess={"q4": 0.05}, fixed={"u6": -5.0 / 0.3, "q7": 0.0})
    by_name = {str(s)[:-3]: v for s, v in state.items()}
    assert by_name["q4"] == pytest.approx(0.0, abs=1e-10)
    assert by_name["q5"] == pytest.approx(np.pi / 10, abs=1e-12)   # the dependent pitch
    assert by_name["u8"] == pytest.approx(-5.0 / 0.35, abs=1e-10)  # the front wheel rolls
    xdot = bicycle.rhs(np.array([state[s] for s in bicycle.states]))
    speeds = [str(s)[:-3] for s in bicycle.states].index("u4")
    assert np.abs(xdot[speeds:]).max() < 1e-9
