"""Outputs along trajectories, the eigenvalue plot and the bicycle demo."""

import itertools
import warnings

import numpy as np
import pandas as pd
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System
from multibody.errors import InputError, MissingConstantError, UnknownSymbolError
from multibody.models import multidof_holonomic
from multibody.outputs import (
    constraint_forces,
    gravitational_potential_energy,
    kinetic_energy,
    position,
    spring_potential_energy,
    velocity,
)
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


def _rod_pendulum_with_auxiliary_speed(unknown_force: bool):
    """A pendulum whose bob may move along the rod by ``ua``, zero in fact."""
    q, u, ua, R = me.dynamicsymbols("q u ua R")
    m, l, g = sm.symbols("m l g")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (q, N.z))
    A.set_ang_vel(N, u * N.z)
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", -l * A.y)
    P.set_vel(N, l * u * A.x + ua * A.y)
    kane = me.KanesMethod(N, [q], [u], kd_eqs=[q.diff() - u], u_auxiliary=[ua])
    pull = R * A.y if unknown_force else 0 * A.y
    kane.kanes_equations([me.Particle("bob", P, m)], [(P, -m * g * N.y + pull)])
    return kane, (m, l, g, q, ua)


@pytest.mark.parametrize("unknown_force, name", [(True, "R"), (False, "reaction_ua")])
def test_the_rod_tension_is_an_output_of_the_auxiliary_speed(unknown_force, name):
    """T = m g cos q + m l q'^2, by hand: in sys.results by name, nothing to add.

    With an unknown force R(t) along the auxiliary speed, the output is R;
    without one, the generalized reaction along ua (the same tension).
    """
    kane, (m, l, g, q, ua) = _rod_pendulum_with_auxiliary_speed(unknown_force)
    sys = System(kane, constants={m: 2.0, l: 0.5, g: 9.81}, initial_conditions={q: 1.0},
                 times=np.linspace(0, 2, 41))
    assert list(sys.outputs) == [name] and list(sys.reactions) == [name]
    assert not sys.specifieds_symbols and ua not in sys.states
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        x = sys.integrate(rtol=1e-11, atol=1e-11)
    expected = 2.0 * (9.81 * np.cos(x[:, 0]) + 0.5 * x[:, 1] ** 2)
    np.testing.assert_allclose(sys.results[name], expected, rtol=1e-9)
    with pytest.raises(UnknownSymbolError, match="ua is an auxiliary speed, zero in the motion"):
        sys.specifieds = {"ua": 1.0}


def test_reactions_mix_unknown_forces_and_generalized_ones_or_say_why_not():
    """Two auxiliary speeds, one unknown force: solved for it along the rod, the
    generalized reaction across (zero: nothing pushes out of the plane)."""
    from multibody.formulation import FormulationWarning

    q, u, ua, ub, R = me.dynamicsymbols("q u ua ub R")
    m, l, g = sm.symbols("m l g")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (q, N.z))
    A.set_ang_vel(N, u * N.z)
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", -l * A.y)
    P.set_vel(N, l * u * A.x + ua * A.y + ub * A.z)

    def kane(pull):
        kane = me.KanesMethod(N, [q], [u], kd_eqs=[q.diff() - u], u_auxiliary=[ua, ub])
        kane.kanes_equations([me.Particle("bob", P, m)], [(P, -m * g * N.y + pull)])
        return kane
    reactions = System(kane(R * A.y)).reactions
    assert reactions == {"reaction_ub": 0, "R": reactions["R"]}
    assert sm.simplify(reactions["R"] - m * (g * sm.cos(q) + l * u**2)) == 0
    with pytest.warns(FormulationWarning, match=r"no reaction outputs for R\(t\): 2 aux"):
        assert System(kane(R * A.y + R * A.z)).reactions == {}


def _kane_exercise_8_12():
    """SymPy's test_kane2 test_sub_qdot (Kane 1985, 8.12 and 8.17), rebuilt.

    The kinematic equations contain the auxiliary speed u3 (the yaw rate of
    A about A.z): SymPy's mass_matrix_full and forcing_full set it to zero.
    """
    q1, q2, q3 = me.dynamicsymbols("q1:4")
    u1, u2, u3 = me.dynamicsymbols("u1:4")
    R, M, g, e, f, theta = sm.symbols("R M g e f theta")
    a, b, mA, mB, IA, J, K = sm.symbols("a b mA mB IA J K")
    IA22, IA23, IA33, Q1, Q2, Q3 = sm.symbols("IA22 IA23 IA33 Q1 Q2 Q3")
    F = me.ReferenceFrame("F")
    P = F.orientnew("P", "axis", [-theta, F.y])
    A = P.orientnew("A", "axis", [q1, P.x])
    A.set_ang_vel(F, u1 * A.x + u3 * A.z)
    B = A.orientnew("B", "axis", [q2, A.z])
    C = A.orientnew("C", "axis", [q3, A.z])
    pD = me.Point("D")
    pD.set_vel(A, 0)
    pD.set_vel(F, u2 * A.y)
    pS = pD.locatenew("S*", e * A.y)
    pQ = pD.locatenew("Q", f * A.y - R * A.x)
    pA = pD.locatenew("A*", a * A.y)
    pB = pD.locatenew("B*", b * A.z)
    pC = pD.locatenew("C*", -b * A.z)
    for p in [pS, pQ, pA, pB, pC]:
        p.v2pt_theory(pD, F, A)
    pB_hat = pB.locatenew("B^", -R * A.x)
    pC_hat = pC.locatenew("C^", -R * A.x)
    pB_hat.v2pt_theory(pB, F, B)
    pC_hat.v2pt_theory(pC, F, C)
    kde = [me.dot(p.vel(F), A.y) for p in [pB_hat, pC_hat]] + [u1 - q1.diff()]
    bodies = [me.RigidBody("rbA", pA, A, mA, (me.inertia(A, IA, IA22, IA33, 0, IA23, 0), pA)),
              me.RigidBody("rbB", pB, B, mB, (me.inertia(B, K, K, J), pB)),
              me.RigidBody("rbC", pC, C, mB, (me.inertia(C, K, K, J), pC))]
    km = me.KanesMethod(F, [q1, q2, q3], [u1, u2], kd_eqs=kde, u_auxiliary=[u3])
    km.kanes_equations(bodies, [(pS, -M * g * F.x), (pQ, Q1 * A.x + Q2 * A.y + Q3 * A.z)])
    return km, u3


def test_an_auxiliary_speed_is_no_input_and_zero_as_in_sympys_full_equations():
    """Listed as a specified input before (a nonzero value changed the motion)."""
    km, u3 = _kane_exercise_8_12()
    sys = System(km)
    assert not sys.specifieds_symbols
    with pytest.raises(UnknownSymbolError, match="u3 is an auxiliary speed"):
        sys.specifieds = {u3: 1.0}
    # the rhs is SymPy's mass_matrix_full^-1 forcing_full (which set u3 = 0)
    states, constants = list(sys.states), list(sys.constants_symbols)
    sympy_rhs = sm.lambdify([states, constants],
                            km.mass_matrix_full.LUsolve(km.forcing_full))
    rng = np.random.default_rng(4)
    for _ in range(3):
        x = rng.uniform(-1, 1, len(states))
        p = rng.uniform(0.5, 2.0, len(constants))
        sys.constants = dict(zip(constants, p))
        np.testing.assert_allclose(sys.rhs(x), np.ravel(sympy_rhs(x, p)), rtol=1e-12)
    # its reaction needs Q1, which the motion does not: kept aside, not an output
    (name, value), = sys.reactions.items()
    assert name == "reaction_u3" and not sys.outputs
    assert sm.expand(value + km.auxiliary_eqs[0]) == 0


def _rolling_disc_with_contact_force():
    """SymPy's test_kane test_aux disc, with a third auxiliary speed and the contact force.

    The contact point C may move (u4, u5 in the ground plane, u6 off it):
    auxiliary speeds, zero in fact, and f1, f2, f3 the contact force along them.
    """
    q1, q2, q3, u1, u2, u3 = me.dynamicsymbols("q1 q2 q3 u1 u2 u3")
    u4, u5, u6, f1, f2, f3 = me.dynamicsymbols("u4 u5 u6 f1 f2 f3")
    r, m, g = sm.symbols("r m g")
    N = me.ReferenceFrame("N")
    Y = N.orientnew("Y", "Axis", [q1, N.z])
    L = Y.orientnew("L", "Axis", [q2, Y.x])
    R = L.orientnew("R", "Axis", [q3, L.y])
    w_R_N_qd = R.ang_vel_in(N)
    R.set_ang_vel(N, u1 * L.x + u2 * L.y + u3 * L.z)
    C = me.Point("C")
    C.set_vel(N, u4 * L.x + u5 * (Y.z ^ L.x) + u6 * Y.z)
    Dmc = C.locatenew("Dmc", r * L.z)
    Dmc.v2pt_theory(C, N, R)
    kd = [me.dot(R.ang_vel_in(N) - w_R_N_qd, uv) for uv in L]
    disc = me.RigidBody("disc", Dmc, R, m,
                        (me.inertia(L, m / 4 * r**2, m / 2 * r**2, m / 4 * r**2), Dmc))
    loads = [(Dmc, -m * g * Y.z), (C, f1 * L.x + f2 * (Y.z ^ L.x) + f3 * Y.z)]
    kane = me.KanesMethod(N, q_ind=[q1, q2, q3], u_ind=[u1, u2, u3], kd_eqs=kd,
                          u_auxiliary=[u4, u5, u6])
    kane.kanes_equations([disc], loads)
    directions = (L.x, Y.z ^ L.x, Y.z)
    aux_zero = {**{s.diff(): 0 for s in (u4, u5, u6)}, **dict.fromkeys((u4, u5, u6), 0)}
    acceleration = Dmc.acc(N).xreplace(aux_zero)         # xreplace: u' before u
    return kane, (r, m, g, q2, u2), directions, acceleration


def test_a_rolling_discs_contact_force_is_newtons_law_on_its_centre():
    """f = m a_cm - m g along L.x, Y.z x L.x and Y.z, at every output time."""
    kane, (r, m, g, q2, u2), directions, acceleration = _rolling_disc_with_contact_force()
    sys = System(kane, constants={r: 0.3, m: 2.0, g: 9.81},
                 initial_conditions={q2: 0.2, u2: -8.0, "u1": 0.3},
                 times=np.linspace(0, 1.5, 31))
    assert list(sys.reactions) == ["f1", "f2", "f3"] and not sys.specifieds_symbols
    newton = {f"newton_{i}": m * acceleration.dot(d) for i, d in enumerate(directions)}
    newton["newton_2"] += m * g                 # the normal force holds the weight too
    sys.outputs.update(newton)
    sys.integrate(rtol=1e-10, atol=1e-10)
    for i, name in enumerate(["f1", "f2", "f3"]):
        want = sys.results[f"newton_{i}"]
        np.testing.assert_allclose(sys.results[name], want, rtol=1e-10,
                                   atol=1e-10 * np.abs(want).max())
    normal = sys.results["f3"]
    assert np.ptp(normal) > 0.1 and normal.min() > 0      # it varies, and pushes up


def test_contact_force_with_dependent_speeds_is_newtons_law_too():
    """SymPy's test_kane2 test_aux_dep disc (rolling: 3 dependent speeds, 3 auxiliary),
    with the contact force Fx, Fy, Fz unknown functions of time instead of constants."""
    t = me.dynamicsymbols._t
    r, m, g, I, J = sm.symbols("r m g I J")
    Fx, Fy, Fz = me.dynamicsymbols("Fx Fy Fz")
    q, u, ua = me.dynamicsymbols("q:4"), me.dynamicsymbols("u:6"), me.dynamicsymbols("ua:3")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", [q[0], N.z])
    B = A.orientnew("B", "Axis", [q[1], A.x])
    C = B.orientnew("C", "Axis", [q[2], B.y])
    C.set_ang_vel(N, u[0] * B.x + u[1] * B.y + u[2] * B.z)
    C.set_ang_acc(N, C.ang_vel_in(N).diff(t, B) + me.cross(B.ang_vel_in(N), C.ang_vel_in(N)))
    P = me.Point("P")
    P.set_vel(N, ua[0] * A.x + ua[1] * A.y + ua[2] * A.z)
    O = P.locatenew("O", q[3] * A.z + r * sm.sin(q[1]) * A.y)
    O.set_vel(N, u[3] * A.x + u[4] * A.y + u[5] * A.z)
    O.set_acc(N, O.vel(N).diff(t, A) + me.cross(A.ang_vel_in(N), O.vel(N)))
    w_qd = q[0].diff() * A.z + q[1].diff() * B.x + q[2].diff() * B.y
    v_qd = O.pos_from(P).diff(t, A) + me.cross(A.ang_vel_in(N), O.pos_from(P))
    kd = [me.dot(w_qd - C.ang_vel_in(N), uv) for uv in B] + [me.dot(v_qd - O.vel(N), A.z)]
    f_v = [me.dot(O.vel(N) - (P.vel(N) + me.cross(C.ang_vel_in(N), O.pos_from(P))),
                  ai).expand() for ai in A]
    kane = me.KanesMethod(N, q_ind=q[:3], u_ind=u[:3], kd_eqs=kd, q_dependent=q[3:],
                          configuration_constraints=[me.dot(-r * B.z, A.z) - q[3]],
                          u_dependent=u[3:], velocity_constraints=f_v, u_auxiliary=ua)
    kane.kanes_equations([me.RigidBody("disc", O, C, m, (me.inertia(B, I, J, I), O))],
                         [(O, m * g * A.z), (P, Fx * A.x + Fy * A.y + Fz * A.z)])
    sys = System(kane, constants={r: 0.3, m: 2.0, g: 9.81, I: 0.045, J: 0.09},
                 initial_conditions={q[1]: 0.2, q[3]: -0.3 * np.cos(0.2), u[0]: 0.3,
                                     u[2]: -8.0},
                 times=np.linspace(0, 1, 21))
    assert list(sys.outputs) == ["Fx", "Fy", "Fz"] and not sys.specifieds_symbols
    weight = m * g * A.z          # this model's gravity points along +A.z
    sys.outputs.update({f"newton_{i}": m * O.acc(N).dot(d) - weight.dot(d)
                        for i, d in enumerate((A.x, A.y, A.z))})
    sys.integrate(rtol=1e-10, atol=1e-10)
    for i, name in enumerate(["Fx", "Fy", "Fz"]):
        want = sys.results[f"newton_{i}"]
        np.testing.assert_allclose(sys.results[name], want, rtol=1e-10,
                                   atol=1e-10 * np.abs(want).max())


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
    from multibody import System
    from sympy_test_models import rolling_disc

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
    assert spans == [("marginal", a, b) for a, b in itertools.pairwise(above)]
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
