"""Outputs along trajectories, the eigenvalue plot and the bicycle demo."""

import numpy as np
import pandas as pd
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System
from multibody.errors import InputError, MissingConstantError
from multibody.models import multidof_holonomic
from multibody.outputs import (constraint_forces, gravitational_potential_energy,
                               kinetic_energy, position, spring_potential_energy, velocity)
from multibody.plot import plot_eigenvalues


def test_seed_energy_output_is_conserved_and_in_the_table(seed_model, tmp_path):
    m = seed_model
    sys = multidof_holonomic(m)
    sys.constants[m.c] = 0.0
    sys.specifieds = {m.F: 0.0, m.T: 0.0}
    sys.times = np.linspace(0.0, 5.0, 101)
    energy = (kinetic_energy(m.N, *m.bodies)
              + gravitational_potential_energy(-m.g * m.N.y, m.O, *m.bodies)
              + spring_potential_energy(m.k, m.q[0]) + spring_potential_energy(m.kT, m.q[2]))
    sys.outputs = {"energy": energy, **position(m.Pc, m.O, m.N, "bob"),
                   "accel": m.u[0].diff(me.dynamicsymbols._t)}
    x = sys.integrate(rtol=1e-11, atol=1e-11)
    results = sys.results
    assert results.output_names == ("energy", "bob_x", "bob_y", "bob_z", "accel")
    assert np.ptp(results["energy"]) < 1e-8 * np.abs(results["energy"]).max()
    # the bob's position from the states, by hand
    q1, q2, q3 = x[:, 0], x[:, 1], x[:, 2]
    np.testing.assert_allclose(results["bob_x"], q1 + 2 * np.sin(q2) + 2 * np.sin(q2 + q3),
                               atol=1e-12)
    np.testing.assert_allclose(results["bob_y"], -2 * np.cos(q2) - 2 * np.cos(q2 + q3),
                               atol=1e-12)
    # u1' output: the rhs at each time
    expected = np.array([sys.rhs(xi, ti)[3] for xi, ti in zip(x, sys.times)])
    np.testing.assert_allclose(results["accel"], expected, rtol=1e-12, atol=1e-12)
    frame = results.to_dataframe()
    assert list(frame.columns) == ["q1", "q2", "q3", "u1", "u2", "u3", "energy", "bob_x",
                                   "bob_y", "bob_z", "accel"]
    results.to_csv(tmp_path / "out.csv")
    back = pd.read_csv(tmp_path / "out.csv", index_col="time")
    np.testing.assert_array_equal(back["energy"].to_numpy(), results["energy"])


def test_outputs_are_checked_when_written(seed_model):
    m = seed_model
    sys = multidof_holonomic(m)
    h = sm.Symbol("h")
    sys.outputs["height"] = m.Pc.pos_from(m.O).dot(m.N.y) - h
    assert h in sys.constants_symbols
    with pytest.raises(MissingConstantError, match="h"):
        sys.integrate()
    sys.constants[h] = 1.0
    sys.integrate()
    z = me.dynamicsymbols("z")
    t = me.dynamicsymbols._t
    with pytest.raises(InputError, match=r"uses z\(t\)"):
        sys.outputs["bad"] = z + 1
    with pytest.raises(InputError, match="first time derivatives"):
        sys.outputs["bad"] = m.q[0].diff(t, 2)
    with pytest.raises(InputError, match="scalar"):
        sys.outputs["bad"] = m.Pc.pos_from(m.O)
    with pytest.raises(InputError, match="already a state"):
        sys.outputs["q1"] = m.q[0]
    with pytest.raises(InputError, match="string"):
        sys.outputs[m.q[0]] = m.q[0]
    assert list(sys.outputs) == ["height"]


def test_velocity_helper_and_an_input_in_an_output(seed_model):
    m = seed_model
    sys = multidof_holonomic(m)
    sys.times = np.linspace(0, 1, 11)
    sys.outputs.update(velocity(m.Pab, m.N, "block"))
    sys.outputs["power"] = m.F * m.u[0]
    x = sys.integrate()
    np.testing.assert_allclose(sys.results["block_vx"], x[:, 3], atol=1e-14)
    force = 5 * np.sin(2 * np.pi * sys.times)             # the seed's F
    np.testing.assert_allclose(sys.results["power"], force * x[:, 3], atol=1e-12)


def test_constraint_force_from_an_auxiliary_speed():
    """A pendulum's rod tension m (g cos q + l q'^2), exposed by an auxiliary speed."""
    q, u, ua = me.dynamicsymbols("q u ua")
    R = me.dynamicsymbols("R")
    m, l, g = sm.symbols("m l g")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (q, N.z))
    A.set_ang_vel(N, u * N.z)
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", -l * A.y)
    P.set_vel(N, l * u * A.x + ua * A.y)        # ua: along the rod, zero in fact
    kane = me.KanesMethod(N, [q], [u], kd_eqs=[q.diff() - u], u_auxiliary=[ua])
    kane.kanes_equations([me.Particle("bob", P, m)], [(P, -m * g * N.y + R * A.y)])
    sys = System(kane, constants={m: 2.0, l: 0.5, g: 9.81}, initial_conditions={q: 1.0},
                 times=np.linspace(0, 2, 41))
    sys.outputs.update(constraint_forces(kane, [R], names=["tension"]))
    x = sys.integrate(rtol=1e-11, atol=1e-11)
    expected = 2.0 * (9.81 * np.cos(x[:, 0]) + 0.5 * x[:, 1] ** 2)
    np.testing.assert_allclose(sys.results["tension"], expected, rtol=1e-9)


def test_plot_eigenvalues_draws_what_it_is_given():
    k = np.linspace(0.0, 3.0, 7)
    values = [np.roots([1.0, 0.5, kk]) for kk in k]
    fig = plot_eigenvalues(k, values, parameter="stiffness")
    ax = fig.axes[0]
    real, imag = ax.get_lines()[:2]
    expected_real = np.concatenate([v.real[np.abs(v) > 1e-9] for v in values])
    np.testing.assert_allclose(np.sort(real.get_ydata()), np.sort(expected_real))
    expected_imag = np.concatenate([v.imag[v.imag > 0] for v in values])
    np.testing.assert_allclose(np.sort(imag.get_ydata()), np.sort(expected_imag))
    assert ax.get_xlabel() == "stiffness"
    with pytest.raises(ValueError, match="one model or eigenvalue array per value"):
        plot_eigenvalues(k[:3], values)
    with pytest.raises(ValueError, match="at stiffness = 0 are not all finite"):
        plot_eigenvalues([0.0, 1.0], [[np.nan, -1.0], [-1.0, -2.0]], parameter="stiffness")


def _shaded(fig):
    return sorted((round(p.get_x(), 12), round(p.get_x() + p.get_width(), 12))
                  for p in fig.axes[0].patches)


def test_plot_eigenvalues_shades_only_where_every_model_is_stable():
    # two models at 1.0, one unstable: nothing is stable at 1.0
    assert _shaded(plot_eigenvalues([0.0, 1.0, 1.0, 2.0],
                                    [[-1.0], [-1.0, -2.0], [1.0], [-3.0]])) == []
    assert _shaded(plot_eigenvalues([0.0, 1.0, 2.0], [[-1.0], [-2.0], [0.5]])) == [(0.0, 1.0)]


def test_bicycle_demo_writes_its_files(bicycle_model, tmp_path, capsys):
    from multibody.demos import bicycle_demo

    written = bicycle_demo(tmp_path, model=bicycle_model)
    names = sorted(p.name for p in written)
    assert names == ["animation.html", "eigenvalues.png", "simulations.png",
                     "trajectory_3ms.csv", "trajectory_5ms.csv"]
    out = capsys.readouterr().out
    assert "weave speed   4.2923825363" in out and "capsize speed 6.0242620153" in out
    assert "<canvas" in (tmp_path / "animation.html").read_text()


def test_cli_demo_names():
    from multibody.cli import _parser

    assert _parser().parse_args(["demo", "bicycle"]).name == "bicycle"
    assert _parser().parse_args(["demo"]).name == "seed"
    with pytest.raises(SystemExit):
        _parser().parse_args(["demo", "unicycle"])


def test_plot_eigenvalues_reads_round_off_as_zero_on_the_rolling_disc():
    # SymPy's rolling disc upright at spin rate w: lean, lean rate and yaw rate give
    # lambda**2 = 4 g / (5 r) - 12 w**2 / 5 (by hand from SymPy's own rhs in test_kane), so
    # it is unstable below w = sqrt(g / (3 r)) = 3.3015 rad/s and undamped (marginally
    # stable) above; the computed real parts there are +-1e-15 at random
    from sympy_test_models import rolling_disc

    from multibody import System

    kane, (r, m, g) = rolling_disc()
    sys = System(kane, constants={r: 0.3, m: 1.0, g: 9.81})
    speeds = np.arange(0.0, 10.001, 0.25)
    models = [sys.linearize({"u2": w}) for w in speeds]
    square = 4 * 9.81 / (5 * 0.3) - 12 * speeds ** 2 / 5
    critical = np.sqrt(9.81 / (3 * 0.3))
    ax = plot_eigenvalues(speeds, models, parameter="spin rate [rad/s]").axes[0]
    spans = sorted((p.get_gid(), round(p.get_x(), 12), round(p.get_x() + p.get_width(), 12))
                   for p in ax.patches)
    above = speeds[speeds > critical]
    assert spans == [("marginal", a, b) for a, b in zip(above[:-1], above[1:])]
    from multibody.plot import stability

    assert [stability(lin.eigenvalues()) for lin in models] == \
        ["unstable" if w < critical else "marginal" for w in speeds]
    imag = ax.get_lines()[1]
    np.testing.assert_allclose(imag.get_ydata(), np.sqrt(-square[square < 0]), rtol=1e-12)
    np.testing.assert_allclose(imag.get_xdata(), speeds[square < 0])
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["real part", "imaginary part", "marginally stable"]


def test_stability_classes_and_bad_tolerance():
    from multibody.plot import stability

    assert stability([-1.0, -1e-3]) == "stable"
    assert stability([-1.0, -1e-9]) == "marginal"          # 1e-9 of the size: zero
    assert stability([-1.0, -1e-9], tolerance=0.0) == "stable"
    assert stability([2e-15 + 9j, 2e-15 - 9j]) == "marginal"
    assert stability([1e-3, -1.0]) == "unstable"
    with pytest.raises(ValueError, match="tolerance must be a finite number >= 0"):
        stability([-1.0], tolerance=-1.0)
    with pytest.raises(ValueError, match="tolerance must be a finite number >= 0"):
        plot_eigenvalues([0.0, 1.0], [[-1.0], [-1.0]], tolerance=float("nan"))
    # stable and marginal are shaded apart, one legend entry each
    ax = plot_eigenvalues([0.0, 1.0, 2.0, 3.0],
                          [[-1.0], [-2.0], [1e-16 + 1j, 1e-16 - 1j], [3j, -3j]]).axes[0]
    assert [(p.get_gid(), p.get_x()) for p in ax.patches] == [("stable", 0.0),
                                                              ("marginal", 2.0)]
