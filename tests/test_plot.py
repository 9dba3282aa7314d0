"""Plots: long trajectories drawn thinned but whole, many lines told apart, angles overridden."""

import numpy as np
import pytest

from multibody.models import mass_spring_damper, n_link_pendulum_on_cart
from multibody.plot import MAX_POINTS, decimate, plot_coordinates, plot_states, save_plots
from multibody.results import Trajectory


def _long(n=1_000_001):
    times = np.linspace(0.0, 100.0, n)
    states = np.column_stack([np.sin(times), np.cos(3 * times)])
    states[777_777, 1] = -9.0                   # a spike a plain stride would miss
    sys = mass_spring_damper()
    return Trajectory(times, states, tuple(sys.states), coordinates=(sys.states[0],))


def test_a_million_outputs_are_drawn_thinned_with_their_envelope(tmp_path):
    trajectory = _long()
    fig = plot_states(trajectory)
    for line, column in zip(fig.axes[0].get_lines(), trajectory.states.T):
        x, y = line.get_data()
        assert len(x) <= MAX_POINTS + 2
        assert y.min() == column.min() and y.max() == column.max()
        assert np.all(np.diff(x) > 0) and x[0] == 0.0 and x[-1] == 100.0
    assert len(save_plots(trajectory, tmp_path)) == 2


def test_short_trajectories_are_drawn_as_they_are():
    t = np.linspace(0, 1, 50)
    td, vd = decimate(t, t ** 2)
    assert td is t or np.array_equal(td, t)


def test_more_than_ten_states_have_distinct_styles():
    sys = n_link_pendulum_on_cart(5)                # 12 states
    sys.times = np.linspace(0.0, 0.1, 3)
    fig = plot_states(sys)
    styles = {(line.get_color(), line.get_linestyle()) for line in fig.axes[0].get_lines()}
    assert len(styles) == len(sys.states) == 12


def test_angles_can_be_given():
    sys = mass_spring_damper()
    sys.integrate()
    assert [ax.get_ylabel() for ax in plot_coordinates(sys).axes] == ["$x$ [m]"]
    assert [ax.get_ylabel() for ax in plot_coordinates(sys, angles=["x"]).axes] == \
        ["Angle [deg]"]
    line = plot_coordinates(sys, angles=[sys.states[0]]).axes[0].get_lines()[0]
    np.testing.assert_allclose(line.get_ydata(), np.rad2deg(sys.results["x"]))
    with pytest.raises(ValueError, match="'v' is not a coordinate"):
        plot_coordinates(sys, angles=["v"])
