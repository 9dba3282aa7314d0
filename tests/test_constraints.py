"""Constrained systems: consistent states, what integrate() solves and checks, drift.

Truths: the four-bar's assembly by the law of cosines, energy conservation,
the Basu-Mandal et al. (2007) accelerations of the benchmark bicycle.
"""

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System
from multibody.errors import ConstraintError, ConvergenceError, InputError, MissingConstantError
from multibody.models import four_bar
from multibody.models.four_bar import DEFAULTS, closed_form_angles
from multibody.outputs import gravitational_potential_energy, kinetic_energy

LENGTHS = tuple(DEFAULTS[k] for k in "abcd")


def test_a_constant_only_in_a_constraint_is_the_systems(four_bar_model):
    m = four_bar_model
    sys = four_bar(m)
    assert m.d in sys.constants_symbols
    assert m.d not in sys.equations.mass_matrix.free_symbols | sys.equations.forcing.free_symbols
    del sys.constants[m.d]
    with pytest.raises(MissingConstantError, match="d"):
        sys.integrate()
    sys.constants["d"] = 3.0
    sys.integrate()


def test_consistent_initial_conditions_solve_the_loop(four_bar_model):
    m = four_bar_model
    sys = four_bar(m)
    sys.initial_conditions = {"q1": 2.0, "u1": 1.5}
    for branch, guess in ((1, {"q2": 0.3, "q3": 1.8}), (-1, {"q2": -1.0, "q3": -2.0})):
        state = sys.consistent_initial_conditions(guess=guess)
        q2, q3 = closed_form_angles(2.0, *LENGTHS, branch=branch)
        assert state[m.q[1]] == pytest.approx(q2, abs=1e-12)
        assert state[m.q[2]] == pytest.approx(np.arctan2(np.sin(q3), np.cos(q3)), abs=1e-12)
        # the rates from the velocity constraints: the loop closure differentiated
        u1, u2, u3 = (state[u] for u in m.u)
        a, b, c, _ = LENGTHS
        q1, q2, q3 = 2.0, state[m.q[1]], state[m.q[2]]
        assert a * np.sin(q1) * u1 + b * np.sin(q2) * u2 - c * np.sin(q3) * u3 == pytest.approx(
            0.0, abs=1e-12)
        assert a * np.cos(q1) * u1 + b * np.cos(q2) * u2 - c * np.cos(q3) * u3 == pytest.approx(
            0.0, abs=1e-12)
    with pytest.raises(InputError, match="independent"):
        sys.consistent_initial_conditions(guess={"q1": 0.1})


def test_consistent_initial_conditions_without_constraints_are_the_initial_conditions():
    from multibody.models import mass_spring_damper

    sys = mass_spring_damper()
    x, v = sys.states
    sys.initial_conditions = {x: 1.0}
    assert sys.consistent_initial_conditions() == {x: 1.0, v: 0.0}
    # a guess would be a value no constraint solves: it is not silently taken as one
    with pytest.raises(InputError, match="no constraints: every state is independent"):
        sys.consistent_initial_conditions(guess={x: 3.0})


def test_integrate_solves_missing_dependent_states_and_checks_given_ones(four_bar_model):
    m = four_bar_model
    sys = four_bar(m, q1=1.0)
    sys.times = np.linspace(0, 1, 11)
    q2, q3 = closed_form_angles(1.0, *LENGTHS)
    # dependent speeds not given: solved (the coordinates are given, consistent)
    sys.initial_conditions = {"q1": 1.0, "q2": q2, "q3": q3, "u1": 2.0}
    x = sys.integrate()
    assert np.abs(sys.results.constraint_residuals.to_numpy()[0]).max() < 1e-12
    assert x[0, 4] != 0.0
    # a given dependent coordinate off by 1e-3: refused, naming the constraint and its
    # residual, b cos(q2) 1e-3 = 0.0025
    sys.initial_conditions["q2"] = q2 + 1e-3
    with pytest.raises(ConstraintError, match=r"configuration constraint 1 \(a\*sin.* "
                                              r"residual is 0.0025 ") as error:
        sys.integrate()
    assert "leave the dependent states out" in str(error.value)
    # a Newton that cannot start: the error says what to do
    sys.initial_conditions = {"q1": 1.0}
    with pytest.raises(ConstraintError, match="guess"):
        sys.integrate()
    # a ground link longer than the other three together: the loop cannot close
    sys.constants["d"] = 7.0
    with pytest.raises(ConvergenceError, match=r"did not converge from q2 = 0.3, q3 = 1.8: "
                                               r"the configuration constraint") as error:
        sys.consistent_initial_conditions(guess={"q2": 0.3, "q3": 1.8})
    assert np.abs(error.value.residual).max() > 0.4


def test_energy_is_conserved_and_drift_is_small(four_bar_model):
    """No damping: kinetic + potential energy is constant; the constraints drift at ~tol."""
    m = four_bar_model
    sys = four_bar(m, q1=1.0, duration=10.0)
    sys.outputs["energy"] = (kinetic_energy(m.N, *m.bodies)
                             + gravitational_potential_energy(-m.g * m.N.y, m.O, *m.bodies))
    drifts = []
    for rtol in (1e-6, 1e-10):
        sys.integrate(rtol=rtol, atol=rtol)
        energy = sys.results["energy"]
        assert np.abs(energy - energy[0]).max() < 1e3 * rtol * abs(energy[0])
        drifts.append(np.abs(sys.results.residuals).max())
        assert list(sys.results.constraint_residuals.columns) == [
            "configuration[0]", "configuration[1]", "velocity[0]", "velocity[1]"]
    assert drifts[1] < 1e-7 < drifts[0] and drifts[1] < drifts[0] / 100


def cartesian_pendulum(length: float = 2.0):
    """A bob at (x, y) on a rod, by Lagrange's method: x^2 + y^2 = l^2, nothing named dependent."""
    x, y = me.dynamicsymbols("x y")
    m, l, g = sm.symbols("m l g")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", x * N.x + y * N.y)
    P.set_vel(N, P.pos_from(O).dt(N))
    bob = me.Particle("bob", P, m)
    bob.potential_energy = m * g * y
    lagrange = me.LagrangesMethod(me.Lagrangian(N, bob), [x, y],
                                  hol_coneqs=[x ** 2 + y ** 2 - l ** 2])
    lagrange.form_lagranges_equations()
    return System(lagrange, constants={m: 1.0, g: 9.81, l: length},
                  times=np.linspace(0, 1, 11)), (x, y)


def test_lagrange_never_moves_a_given_coordinate():
    """x given, y not: y is solved for, or the error names y; x is never moved instead."""
    sys, (x, y) = cartesian_pendulum()
    sys.initial_conditions = {x: 1.0}
    # at y = 0 the constraint's derivative in y vanishes: y cannot be solved from there
    for call in (sys.consistent_initial_conditions, sys.integrate,
                 lambda: sys.linearize({x: 1.0})):
        with pytest.raises(ConstraintError, match=r"cannot be solved for y at this point "
                                                  r"\(y = 0\).*guess"):
            call()
    state = sys.consistent_initial_conditions(guess={y: -1.0})
    assert state[x] == 1.0 and state[y] == pytest.approx(-np.sqrt(3.0), abs=1e-13)
    sys.initial_conditions[y] = -1.0          # a start for y, not a value to keep
    with pytest.raises(ConstraintError, match="residual"):
        sys.integrate()                        # given, so checked: it violates the constraint


def test_a_lagrange_sweep_keeps_the_swept_coordinate():
    """Each run starts at its swept x, with y = -sqrt(l^2 - x^2) (the run labelled 1.9 at 1.9)."""
    sys, (x, y) = cartesian_pendulum()
    sys.initial_conditions = {x: 1.0, y: -np.sqrt(3.0)}
    ds = sys.sweep({x: [0.5, 1.9]})
    assert list(ds["status"].values) == ["ok", "ok"]
    assert list(ds["x"].values[:, 0]) == [0.5, 1.9]
    np.testing.assert_allclose(ds["y"].values[:, 0], -np.sqrt(4.0 - np.array([0.5, 1.9]) ** 2),
                               atol=1e-12)


def test_lagrange_constraint_chooses_and_solves():
    """A Cartesian pendulum (Lagrange, x^2 + y^2 = l^2): y solved from x, then y' from x'."""
    sys, (x, y) = cartesian_pendulum(length=0.8)
    sys.initial_conditions = {x: 0.8 * np.sin(1.0), x.diff(): 0.5}
    sys.times = np.linspace(0, 2, 41)
    state = sys.consistent_initial_conditions(guess={y: -0.5})
    assert state[y] == pytest.approx(-0.8 * np.cos(1.0), abs=1e-13)
    assert state[y.diff()] == pytest.approx(0.5 * np.tan(1.0), abs=1e-12)  # x x' + y y' = 0
    sys.initial_conditions = state
    sys.integrate(method="DOP853", rtol=1e-11, atol=1e-11)
    assert np.abs(sys.results.residuals).max() < 1e-8


def test_lagrange_nonholonomic_knife_edge():
    """A knife edge (Chaplygin sled without mass offset): -sin(th) x' + cos(th) y' = 0."""
    x, y, th = me.dynamicsymbols("x y theta")
    m, inertia = sm.symbols("m I")
    t = me.dynamicsymbols._t
    lagrangian = (m * (x.diff(t) ** 2 + y.diff(t) ** 2) + inertia * th.diff(t) ** 2) / 2
    constraint = -sm.sin(th) * x.diff(t) + sm.cos(th) * y.diff(t)
    lagrange = me.LagrangesMethod(lagrangian, [x, y, th], nonhol_coneqs=[constraint])
    lagrange.form_lagranges_equations()
    sys = System(lagrange, constants={m: 1.0, inertia: 0.1},
                 initial_conditions={th: 0.4, x.diff(): 2.0, th.diff(): 1.0},
                 times=np.linspace(0, 3, 31))
    state = sys.consistent_initial_conditions()
    assert state[y.diff()] == pytest.approx(2.0 * np.tan(0.4), abs=1e-13)
    lin = sys.linearize(state)
    assert lin.states == (x, y, th, x.diff(), th.diff())      # y' the dependent speed
    sys.integrate(method="DOP853", rtol=1e-11, atol=1e-11)
    assert np.abs(sys.results.residuals).max() < 1e-8
    # the sled turns at a constant rate and keeps its speed along its heading
    np.testing.assert_allclose(sys.results["theta"], 0.4 + sys.times, atol=1e-8)
    speed = np.hypot(sys.results["x_d"], sys.results["y_d"])
    np.testing.assert_allclose(speed, 2.0 / np.cos(0.4), rtol=1e-8)


# -- the benchmark bicycle -------------------------------------------------------------

# Basu-Mandal, Chatterjee & Papadopoulos (2007), Table 1, in Moore's coordinates
# (q3 = -theta, q4 = pi/2 - psi, q5 = pi - phi + lambda, q7 = -psi_f; u = minus the
# Basu-Mandal rates): an arbitrary state of the nonlinear benchmark bicycle.
BASU_STATE = {"q3": -0.0, "q4": np.pi / 2 - 0.9501292851472,
              "q5": np.pi - 3.1257073014894 + np.pi / 10, "q7": -0.2311385135743,
              "u4": -0.6068425835418, "u6": -8.9129896614890, "u7": -0.4859824687093}
BASU_DEPENDENT = {"u3": -0.7830033527065, "u5": 0.0119185528069, "u8": -8.0133620584155}
BASU_ACCELERATIONS = {"u3": -0.8353281706379, "u4": 7.8555281128244, "u5": -0.1205543897884,
                      "u6": -1.8472554144217, "u7": 4.6198904039403, "u8": -2.4548072904550}


def test_bicycle_nonlinear_state_matches_basu_mandal(bicycle):
    """The published state satisfies our constraints; its accelerations are Table 1's."""
    sys = bicycle
    saved = dict(sys.initial_conditions)
    try:
        sys.initial_conditions = {**dict.fromkeys(sys.coordinates, 0.0), **BASU_STATE}
        del sys.initial_conditions["q5"]
        state = sys.consistent_initial_conditions(guess={"q5": 0.3})
        by_name = {str(s)[:-3]: v for s, v in state.items()}
        assert by_name["q5"] == pytest.approx(BASU_STATE["q5"], abs=1e-12)
        for name, value in BASU_DEPENDENT.items():
            assert by_name[name] == pytest.approx(value, abs=2e-12)
        xdot = sys.rhs(np.array([state[s] for s in sys.states]))
        for name, value in BASU_ACCELERATIONS.items():
            i = [str(s)[:-3] for s in sys.states].index(name)
            assert xdot[i] == pytest.approx(value, abs=2e-12)
    finally:
        sys.initial_conditions = saved


def test_four_bar_equilibrium_under_gravity(four_bar_model):
    sys = four_bar(four_bar_model, q1=1.0)
    state = sys.equilibrium()
    x = np.array([state[s] for s in sys.states])
    assert np.abs(sys.rhs(x)).max() < 1e-9                   # nothing moves there
    q2, q3 = closed_form_angles(state[four_bar_model.q[0]], *LENGTHS)
    assert state[four_bar_model.q[1]] == pytest.approx(q2, abs=1e-10)   # on the same branch


def test_numpy_backend_solves_and_linearizes_the_same(four_bar_model):
    compiled = four_bar(four_bar_model, q1=0.7, u1=0.3)
    portable = four_bar(four_bar_model, q1=0.7, u1=0.3)
    portable.backend = "numpy"
    guess = {"q2": 0.5, "q3": 1.5}
    a = compiled.consistent_initial_conditions(guess=guess)
    b = portable.consistent_initial_conditions(guess=guess)
    np.testing.assert_allclose(list(b.values()), list(a.values()), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(portable.linearize().A, compiled.linearize().A, rtol=1e-11,
                               atol=1e-12)
    portable.times = compiled.times = np.linspace(0, 1, 11)
    portable.integrate(method="DOP853")
    compiled.integrate(method="DOP853")
    # (SciPy's DOP853 steps differently from the compiled one: the drift, not equal)
    assert np.abs(portable.results.residuals).max() < 1e-8
    assert np.abs(compiled.results.residuals).max() < 1e-8


def test_an_unformed_constrained_model_keeps_its_constraints(monkeypatch):
    """A KanesMethod given before kanes_equations() has its constraints in the System.

    Truth: the same model formed by SymPy (the four-bar as shipped).
    """
    formed = four_bar(duration=1.0)
    with monkeypatch.context() as patch:
        patch.setattr(me.KanesMethod, "kanes_equations", lambda self, *a, **k: None)
        m = four_bar.__globals__["derive"]()
    assert not hasattr(m.kane, "_fr") or m.kane._fr is None
    unformed = System(m.kane, bodies=m.bodies, loads=m.loads, times=formed.times)
    assert unformed.equations.constrained
    assert set(map(str, unformed.constants_symbols)) == set(map(str, formed.constants_symbols))
    unformed.constants = {str(k): v for k, v in formed.constants.items()}
    unformed.specifieds = {"T": 0.0}
    unformed.initial_conditions = {str(k): v for k, v in formed.initial_conditions.items()
                                   if str(k) in ("q1", "u1")}
    formed.initial_conditions = dict(unformed.initial_conditions)
    guess = {"q2": 0.6, "q3": 1.5}
    a = unformed.consistent_initial_conditions(guess=guess)
    b = formed.consistent_initial_conditions(guess=guess)
    assert [a[s] for s in unformed.states] == pytest.approx([b[s] for s in formed.states],
                                                            abs=1e-12)
    unformed.initial_conditions, formed.initial_conditions = a, b
    x_unformed, x_formed = unformed.integrate(), formed.integrate()
    assert np.abs(unformed.results.constraint_residuals.to_numpy()).max() < 1e-8
    assert np.abs(x_unformed - x_formed).max() < 1e-7
