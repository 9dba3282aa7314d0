"""opty's gallery scripts with ``from opty import`` renamed to ``from multibody.opty import``.

The scripts' bodies are opty's (fixed duration pendulum swing-up, variable
duration swing-up, the double pendulum on a cart in minimum time, Betts &
Huffman 2003), with the random guesses seeded; the objectives are opty 1.5's
(research/optimize.md, benchmarks/OPTIMIZE.md).
"""

import matplotlib.pyplot as plt
import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

pytest.importorskip("cyipopt")

from multibody.opty import OptyInputError, Problem, create_objective_function
from multibody.opty.utils import parse_free


def _swing_up(integration_method="backward euler", objective=None):
    # opty's examples-gallery/beginner/plot_pendulum_swing_up_fixed_duration.py
    duration = 10.0  # seconds
    num_nodes = 501
    interval_value = duration/(num_nodes - 1)
    I, m, g, d, t = sm.symbols('I, m, g, d, t')
    theta, omega, T = sm.symbols('theta, omega, T', cls=sm.Function)
    state_symbols = (theta(t), omega(t))
    eom = sm.Matrix([theta(t).diff() - omega(t),
                     I*omega(t).diff() + m*g*d*sm.sin(theta(t)) - T(t)])
    par_map = {I: 1.0, m: 1.0, g: 9.81, d: 1.0}
    obj = sm.Integral(T(t)**2, t)
    target_angle = np.pi  # radians
    instance_constraints = (
        theta(0.0),
        theta(duration) - target_angle,
        omega(0.0),
        omega(duration),
    )
    bounds = {T(t): (-2.0, 2.0)}
    obj_grad = None
    if objective == "functions":
        obj, obj_grad = create_objective_function(obj, state_symbols, (T(t),), (), num_nodes,
                                                  interval_value, integration_method, t)
    prob = Problem(obj, obj_grad, eom, state_symbols, num_nodes, interval_value,
                   known_parameter_map=par_map,
                   instance_constraints=instance_constraints,
                   bounds=bounds,
                   time_symbol=t,
                   integration_method=integration_method,
                   backend='numpy')
    np.random.seed(0)
    initial_guess = np.random.randn(prob.num_free)
    return prob, initial_guess


def test_fixed_duration_swing_up_reaches_optys_objective():
    prob, initial_guess = _swing_up()
    solution, info = prob.solve(initial_guess)
    assert info['status'] == 0, info['status_msg']
    assert info['obj_val'] == pytest.approx(15.64155362, abs=1e-6)
    assert prob.num_free == 1503 and prob.collocator.num_constraints == 1004
    time = prob.time_vector()
    assert time[-1] == pytest.approx(10.0) and time.shape == (501,)
    angle = solution[:501]
    assert angle[0] == pytest.approx(0.0, abs=1e-9)
    assert angle[-1] == pytest.approx(np.pi, abs=1e-9)
    assert np.abs(solution[1002:]).max() <= 2.0 + 1e-8
    assert np.abs(prob.con(solution)).max() < 1e-8
    assert len(prob.obj_value) > 1
    prob.plot_jacobian_sparsity()
    prob.plot_trajectories(solution)
    prob.plot_constraint_violations(solution)
    prob.plot_objective_value()
    plt.close("all")


def test_python_objective_and_optys_limited_memory_hessian_agree():
    prob, initial_guess = _swing_up(objective="functions")
    prob.add_option('max_iter', 500)
    solution, info = prob.solve(initial_guess)
    assert info['status'] == 0, info['status_msg']
    assert info['obj_val'] == pytest.approx(15.64155362, abs=1e-6)
    with pytest.raises(OptyInputError, match="symbolic objective"):
        prob.add_option('hessian_approximation', 'exact')
        prob.solve(initial_guess)


def test_midpoint_is_opty_midpoint():
    prob, initial_guess = _swing_up("midpoint")
    solution, info = prob.solve(initial_guess)
    assert info['status'] == 0, info['status_msg']
    # The midpoint defect of the first equation, written out.
    x, w = solution[:501], solution[501:1002]
    h = 10.0 / 500
    assert np.allclose((x[1:] - x[:-1]) / h, (w[1:] + w[:-1]) / 2, atol=1e-8)
    assert np.allclose(prob.con(solution)[:500], (x[1:] - x[:-1]) / h - (w[1:] + w[:-1]) / 2)


def test_variable_duration_swing_up_problem():
    # opty's examples-gallery/beginner/plot_pendulum_swing_up_variable_duration.py, up to
    # the solve (its solve from 1e-10 takes IPOPT's limited-memory Hessian hundreds of
    # iterations; the free duration is solved in the cart test below).
    target_angle = np.pi
    num_nodes = 501
    m, g, d, t, h = sm.symbols('m, g, d, t, h', real=True)
    theta, omega, T = sm.symbols('theta, omega, T', cls=sm.Function)
    state_symbols = (theta(t), omega(t))
    eom = sm.Matrix([theta(t).diff() - omega(t),
                     m*d**2*omega(t).diff() + m*g*d*sm.sin(theta(t)) - T(t)])
    par_map = {m: 1.0, g: 9.81, d: 1.0}

    def obj(prob, free):
        _, T_vals, _, h_val = prob.parse_free(free)
        return h_val*np.sum(T_vals**2)

    def obj_grad(prob, free):
        T_vals = prob.extract_values(free, T(t))
        h_val = prob.extract_values(free, h)
        grad = np.zeros_like(free)
        prob.fill_free(grad, 2.0*h_val*T_vals, T(t))
        prob.fill_free(grad, np.sum(T_vals**2), h)
        return grad

    instance_constraints = (theta(0*h),
                            theta((num_nodes - 1)*h) - target_angle,
                            omega(0*h),
                            omega((num_nodes - 1)*h))
    prob = Problem(obj, obj_grad, eom, state_symbols, num_nodes, h,
                   known_parameter_map=par_map,
                   instance_constraints=instance_constraints,
                   time_symbol=t,
                   bounds={T(t): (-2.0, 2.0), h: (0.0, 0.5)},
                   backend='numpy')
    assert prob.num_free == 3 * 501 + 1
    assert prob.lower_bound[-1] == 0.0 and prob.upper_bound[-1] == 0.5
    assert prob.upper_bound[1002:1503].max() == 2.0
    z = np.random.default_rng(4).normal(size=prob.num_free)
    z[-1] = 0.02
    states, T_vals, params, h_val = prob.parse_free(z)
    assert states.shape == (2, 501) and T_vals.shape == (501,) and params.size == 0
    assert prob.obj(z) == pytest.approx(0.02 * np.sum(z[1002:1503]**2))
    eps = 1e-6
    grad = prob.gradient(z)
    for j in (0, 1100, 1503):
        e = np.eye(prob.num_free)[j] * eps
        assert grad[j] == pytest.approx((prob.obj(z + e) - prob.obj(z - e)) / (2 * eps),
                                        abs=1e-6)
    # theta((num_nodes - 1)*h) is the last node's theta.
    con = prob.con(z)
    assert con[-3] == pytest.approx(z[500] - np.pi)
    h_ = 0.02
    assert con[0] == pytest.approx((z[1] - z[0]) / h_ - z[502])
    assert prob.time_vector(solution=z)[-1] == pytest.approx(10.0)
    with pytest.raises(OptyInputError, match="pass the solution"):
        prob.time_vector()


def _variable_swing_up(bounds=(0.0, 0.5), interval=None):
    # The gallery's variable duration swing-up with its objective written symbolically,
    # so that the exact Hessian of the Lagrangian is used (interval=None: h is free).
    num_nodes = 501
    m, g, d, t, h = sm.symbols('m, g, d, t, h', real=True)
    theta, omega, T = sm.symbols('theta, omega, T', cls=sm.Function)
    eom = sm.Matrix([theta(t).diff() - omega(t),
                     m*d**2*omega(t).diff() + m*g*d*sm.sin(theta(t)) - T(t)])
    step = h if interval is None else interval
    end = (num_nodes - 1)*step
    instance_constraints = (theta(0*step) if interval is None else theta(0.0),
                            theta(end) - np.pi,
                            omega(0*step) if interval is None else omega(0.0),
                            omega(end))
    box = {T(t): (-2.0, 2.0)}
    if interval is None:
        box[h] = bounds
    return Problem(sm.Integral(T(t)**2, t), None, eom, (theta(t), omega(t)), num_nodes,
                   step, known_parameter_map={m: 1.0, g: 9.81, d: 1.0},
                   instance_constraints=instance_constraints, time_symbol=t, bounds=box)


def test_variable_duration_swing_up_solves_with_the_exact_hessian():
    # From the fixed 10 s optimum (h = 0.02) the free interval moves to where the
    # optimal effort is stationary in the duration. The truth is the fixed-duration
    # problem (h a number, no h in the variables or derivatives): at the found h it
    # gives the same objective, and at h 2 % either side a larger one.
    fixed, guess = _swing_up()
    start, info = fixed.solve(guess)
    assert info['status'] == 0 and info['obj_val'] == pytest.approx(15.64155362, abs=1e-6)
    prob = _variable_swing_up()
    assert prob.num_free == 1504
    solution, info = prob.solve(np.concatenate([start, [0.02]]))
    assert info['status'] == 0, info['status_msg']
    h_found, best = solution[-1], info['obj_val']
    assert 0.0 < h_found < 0.5 and abs(h_found - 0.02) > 1e-4
    assert best < 15.64155362
    assert np.abs(prob.con(solution)).max() < 1e-8
    assert prob.time_vector(solution=solution)[-1] == pytest.approx(500 * h_found)
    for factor in (1.0, 0.98, 1.02):
        check = _variable_swing_up(interval=float(h_found * factor))
        _, fixed_info = check.solve(solution[:-1])
        assert fixed_info['status'] == 0, fixed_info['status_msg']
        if factor == 1.0:
            assert fixed_info['obj_val'] == pytest.approx(best, rel=1e-6)
        else:
            assert fixed_info['obj_val'] > best + 1e-6


def _cart():
    # opty's examples-gallery/intermediate/plot_two_link_pendulum_on_a_cart.py
    N, A1, A2 = sm.symbols('N A1, A2', cls=me.ReferenceFrame)
    t = me.dynamicsymbols._t
    O, P1, P2, P3 = sm.symbols('O P1 P2 P3', cls=me.Point)
    O.set_vel(N, 0)
    q1, q2, q3, u1, u2, u3, F = me.dynamicsymbols('q1 q2 q3 u1 u2 u3 F')
    lx, m1, m2, m3, g, iZZ1, iZZ2 = sm.symbols('lx, m1, m2, m3 g, iZZ1, iZZ2')
    A1.orient_axis(N, q2, N.z)
    A1.set_ang_vel(N, u2 * N.z)
    A2.orient_axis(N, q3, N.z)
    A2.set_ang_vel(N, u3 * N.z)
    P1.set_pos(O, q1 * N.x)
    P2.set_pos(P1, lx * A1.x)
    P2.v2pt_theory(P1, N, A1)
    P3.set_pos(P2, lx * A2.x)
    P3.v2pt_theory(P2, N, A2)
    P1a = me.Particle('P1a', P1, m1)
    I1 = me.inertia(A1, 0, 0, iZZ1)
    P2a = me.RigidBody('P2a', P2, A1, m2, (I1, P2))
    I2 = me.inertia(A2, 0, 0, iZZ2)
    P3a = me.RigidBody('P3a', P3, A2, m3, (I2, P3))
    bodies = [P1a, P2a, P3a]
    loads = [(P1, F * N.x - m1*g*N.y), (P2, -m2*g*N.y), (P3, -m3*g*N.y)]
    kd = sm.Matrix([q1.diff(t) - u1, q2.diff(t) - u2, q3.diff(t) - u3])
    q_ind = [q1, q2, q3]
    u_ind = [u1, u2, u3]
    KM = me.KanesMethod(N, q_ind=q_ind, u_ind=u_ind, kd_eqs=kd)
    fr, frstar = KM.kanes_equations(bodies, loads=loads)
    eom = kd.col_join(fr + frstar)
    h = sm.symbols('h')
    state_symbols = tuple((*q_ind, *u_ind))  # noqa: C409 (the script as opty wrote it)
    target_angle = np.pi/2.0
    num_nodes = 300
    duration = (num_nodes - 1) * h
    interval_value = h
    par_map = {lx: 2.0, m1: 1.0, m2: 1.0, m3: 1.0, g: 9.81, iZZ1: 2.0, iZZ2: 2.0}

    def obj(free):
        """Minimize h, the time interval between nodes."""
        return free[-1]

    def obj_grad(free):
        grad = np.zeros_like(free)
        grad[-1] = 1.0
        return grad

    initial_state_constraints = {q1: 0.0, q2: -np.pi/2.0, q3: -np.pi/2.0,
                                 u1: 0.0, u2: 0.0, u3: 0.0}
    final_state_constraints = {q2: target_angle, q3: target_angle, u1: 0.0, u2: 0.0, u3: 0.0}
    instance_constraints = (tuple(xi.subs({t: 0}) - xi_val for xi, xi_val in
                                  initial_state_constraints.items()) +
                            tuple(xi.subs({t: duration}) - xi_val for xi, xi_val in
                                  final_state_constraints.items()))
    bounds = {F: (-150.0, 150.0), q1: (-5.0, 5.0), h: (0.0, 1.0)}
    prob = Problem(obj, obj_grad, eom, state_symbols, num_nodes, interval_value,
                   known_parameter_map=par_map, instance_constraints=instance_constraints,
                   time_symbol=t, bounds=bounds)
    initial_guess = np.zeros(prob.num_free)
    initial_guess[1*num_nodes:2*num_nodes] = np.linspace(-target_angle, target_angle,
                                                         num=num_nodes)
    initial_guess[2*num_nodes:3*num_nodes] = np.linspace(-target_angle, target_angle,
                                                         num=num_nodes)
    initial_guess[6*num_nodes:7*num_nodes] = 50.0*np.ones(num_nodes)
    initial_guess[-1] = 0.01
    return prob, initial_guess


def test_double_pendulum_on_a_cart_in_minimum_time():
    prob, initial_guess = _cart()
    solution, info = prob.solve(initial_guess)
    assert info['status'] == 0, info['status_msg']
    # From this first guess opty 1.5 stops at h = 0.0074325227 (numpy backend) and
    # 0.0074329466 (cython); the gallery's 0.009780127706 is from a stored guess.
    assert solution[-1] <= 0.0074325227 + 1e-9
    assert np.abs(prob.con(solution)).max() < 1e-7
    state_sol, f, _, h_var = parse_free(solution, 6, 1, 300, variable_duration=True)
    assert state_sol.shape == (6, 300) and h_var == solution[-1]
    assert state_sol[1, -1] == pytest.approx(np.pi / 2, abs=1e-8)
    assert np.abs(f).max() <= 150.0 + 1e-6


def _betts(known_time_scale=1.0):
    # opty's examples-gallery/beginner/plot_betts2003.py (seeded noise)
    duration = 1.0
    num_nodes = 100
    interval = duration / (num_nodes - 1)
    mu, p, t = sm.symbols('mu, p, t')
    y1, y2, T = sm.symbols('y1, y2, T', cls=sm.Function)
    state_symbols = (y1(t), y2(t))
    eom = sm.Matrix([y1(t).diff(t) - y2(t),
                     y2(t).diff(t) - mu**2 * y1(t) + (mu**2 + p**2) *
                     sm.sin(p * T(t))])
    par_map = {}
    par_map[mu] = 60.0
    time = np.linspace(0.0, 1.0, num_nodes)
    rng = np.random.default_rng(1)
    y1_m = np.sin(np.pi * time) + rng.normal(scale=0.05, size=len(time))

    def obj(free):
        return interval * np.sum((y1_m - free[:num_nodes])**2)

    def obj_grad(free):
        grad = np.zeros_like(free)
        grad[:num_nodes] = 2.0 * interval * (free[:num_nodes] - y1_m)
        return grad

    instance_constraints = (y1(0.0), y2(0.0) - np.pi)
    prob = Problem(obj, obj_grad,
                   eom, state_symbols,
                   num_nodes, interval,
                   known_parameter_map=par_map,
                   known_trajectory_map={T(t): known_time_scale * time},
                   instance_constraints=instance_constraints,
                   time_symbol=t,
                   integration_method='midpoint')
    initial_guess = np.random.default_rng(2).normal(size=prob.num_free)
    return prob, initial_guess, p


def test_betts_2003_identifies_p_through_the_known_trajectory():
    prob, initial_guess, p = _betts()
    assert prob.collocator.unknown_parameters == (p,) and prob.num_free == 201
    solution, info = prob.solve(initial_guess)
    assert info['status'] == 0, info['status_msg']
    assert solution[-1] == pytest.approx(np.pi, rel=2e-2)
    # The known trajectory is honoured: with T = 2 t the sine's argument is 2 p t, so
    # p comes out near pi / 2 (not exactly half: p also scales the amplitude).
    prob2, initial_guess, _ = _betts(2.0)
    solution2, info2 = prob2.solve(initial_guess)
    assert info2['status'] == 0
    assert solution2[-1] == pytest.approx(np.pi / 2, rel=2e-2)
    assert abs(solution2[-1] - solution[-1] / 2) > 1e-4
    prob.plot_trajectories(solution)
    plt.close("all")


def test_create_objective_function_gradient():
    t, h = sm.symbols('t h')
    x, u = sm.symbols('x u', cls=sm.Function)
    k = sm.Symbol('k')
    for method in ('backward euler', 'midpoint'):
        obj, grad = create_objective_function(sm.Integral(k * x(t)**2 * u(t)**2, t), (x(t),),
                                              (u(t),), (k,), 5, h, method, t)
        z = np.random.default_rng(3).normal(size=12)
        z[-1] = abs(z[-1])
        eps = 1e-6
        fd = np.array([(obj(z + eps * e) - obj(z - eps * e)) / (2 * eps) for e in np.eye(12)])
        assert np.allclose(grad(z), fd, atol=1e-7)


def test_bad_input_gets_a_clear_error():
    t = sm.symbols('t')
    x, v, f, g = sm.symbols('x v f g', cls=sm.Function)
    c = sm.Symbol('c')
    eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) + c * x(t) - f(t)])
    obj = sm.Integral(f(t)**2, t)
    args = (obj, None, eom, (x(t), v(t)), 11, 0.1)
    kw = dict(time_symbol=t, known_parameter_map={c: 1.0})
    with pytest.raises(OptyInputError, match="2 equations of motion for 1 states"):
        Problem(obj, None, eom, (x(t),), 11, 0.1, **kw)
    with pytest.raises(OptyInputError, match=r"shape \(5,\)"):
        Problem(*args, known_trajectory_map={f(t): np.zeros(5)}, **kw)
    with pytest.raises(OptyInputError, match="do not have"):
        Problem(*args, known_trajectory_map={g(t): np.zeros(11)}, **kw)
    with pytest.raises(OptyInputError, match="not a state"):
        Problem(*args, bounds={g(t): (0, 1)}, **kw)
    with pytest.raises(OptyInputError, match="must not exceed"):
        Problem(*args, bounds={f(t): (1, 0)}, **kw)
    with pytest.raises(OptyInputError, match="not at a node"):
        Problem(*args, instance_constraints=(x(0.05),), **kw)
    with pytest.raises(OptyInputError, match="not at a node"):
        Problem(*args, instance_constraints=(x(2.0),), **kw)
    with pytest.raises(ValueError, match="'backward euler' or 'midpoint'"):
        Problem(*args, integration_method='rk4', **kw)
    with pytest.raises(OptyInputError, match="known_parameter_map has symbols"):
        Problem(*args, time_symbol=t, known_parameter_map={sm.Symbol('zz'): 1.0})
    with pytest.raises(OptyInputError, match="SymPy Integral"):
        Problem(lambda z: 0.0, None, *args[2:], **kw)
    with pytest.raises(OptyInputError, match="not a function of the time symbol"):
        Problem(obj, None, eom, (x(t), sm.Symbol('v')), 11, 0.1, **kw)
    with pytest.raises(TypeError, match="does not support: nonsense"):     # as opty's
        Problem(*args, nonsense={0: (0, 1)}, **kw)
    prob = Problem(*args, instance_constraints=(x(0.0) - 1, x(1.0)), **kw)
    with pytest.raises(OptyInputError, match="33 free values"):
        prob.solve(np.zeros(5))
