"""PyDy's documentation examples, as they simulate, with only ``pydy`` renamed ``multibody``.

The models are derived as the examples derive them (``pydy_doc_examples.py``);
PyDy 0.9.4's own ``generate_ode_function`` with its 'lambdify' generator is
the oracle for every value.
"""

import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sm
from scipy.integrate import odeint

pytest.importorskip("pydy")
from pydy.codegen.ode_function_generators import generate_ode_function as pydy_generate

sys.path.insert(0, str(Path(__file__).resolve().parent))
from pydy_doc_examples import astrobee, carvallo_whipple, three_link_conical_pendulum

from multibody import System
from multibody.errors import ConstraintError


@pytest.fixture(scope="module")
def conical():
    return three_link_conical_pendulum()


@pytest.mark.parametrize("generator", ["cython", "lambdify"])
def test_three_link_conical_pendulum_runs_as_the_docs_run_it(conical, generator):
    from multibody.codegen.ode_function_generators import generate_ode_function

    m = conical
    kane = m.kane
    right_hand_side = generate_ode_function(kane.forcing_full, m.q, m.u, m.param_syms,
                                            mass_matrix=kane.mass_matrix_full,
                                            generator=generator, linear_sys_solver="sympy")
    theirs = pydy_generate(kane.forcing_full, m.q, m.u, m.param_syms,
                           mass_matrix=kane.mass_matrix_full)
    p = dict(zip(m.param_syms, m.param_vals))
    rng = np.random.default_rng(17)
    for _ in range(3):
        x = rng.normal(size=12)
        np.testing.assert_allclose(right_hand_side(x, 0.0, p), theirs(x, 0.0, p),
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(right_hand_side(x, 0.0, np.array(m.param_vals)),
                                   theirs(x, 0.0, p), rtol=1e-12, atol=1e-12)
    t = m.times[:121]                                   # the first 2 s of the docs' 10
    ours = odeint(right_hand_side, m.x0, t, args=(p,), rtol=1e-11, atol=1e-11)
    reference = odeint(theirs, m.x0, t, args=(p,), rtol=1e-11, atol=1e-11)
    np.testing.assert_allclose(ours, reference, atol=1e-7)
    assert "alpha0(t)" in right_hand_side.__doc__
    # the example's visualization, fed the trajectory
    from multibody.viz.scene import Scene
    from multibody.viz.shapes import Cylinder, Sphere
    from multibody.viz.visualization_frame import VisualizationFrame

    viz_frames = []
    for i, (link, particle) in enumerate(zip(m.links, m.particles)):
        link_shape = Cylinder(name=f"cylinder{i}", radius=m.link_radius, length=m.link_length,
                              color="red")
        viz_frames.append(VisualizationFrame(f"link_frame{i}", link, link_shape))
        particle_shape = Sphere(name=f"sphere{i}", radius=1.0, color="blue")
        viz_frames.append(VisualizationFrame(f"particle_frame{i}", link.frame, particle,
                                             particle_shape))
    scene = Scene(m.I, m.O, *viz_frames)
    scene.times = t
    scene.constants = p
    scene.states_symbols = m.q + m.u
    scene.states_trajectories = ours
    assert "<html" in scene.to_html().lower()


def _pydy_forms(model):
    """(name, arguments) of PyDy's three forms of the same equations."""
    kane = model.eom_method
    q, u = list(kane.q), list(kane.u)
    kd = kane.kindiffdict()
    qdot = sm.Matrix([kd[qi.diff()] for qi in q])
    full = kane.mass_matrix_full.LUsolve(kane.forcing_full)
    return [("full mass matrix", (kane.forcing_full, q, u),
             {"mass_matrix": kane.mass_matrix_full}),
            ("min mass matrix", (kane.forcing, q, u),
             {"mass_matrix": kane.mass_matrix, "coordinate_derivatives": qdot}),
            ("full rhs", (full, q, u), {})]


@pytest.fixture(scope="module")
def nlink():
    from pydy.models import n_link_pendulum_on_cart

    return n_link_pendulum_on_cart(2, cart_force=True, joint_torques=True)


@pytest.mark.parametrize("generator", ["cython", "lambdify"])
def test_the_three_forms_and_the_argument_types_give_pydys_rhs(nlink, generator):
    from multibody.codegen.ode_function_generators import generate_ode_function

    constants = sorted(nlink.constants_symbols, key=str)
    specifieds = [sorted(nlink.specifieds_symbols, key=str)[i] for i in (2, 0, 1)]  # r: any order
    values = np.linspace(0.5, 2.0, len(constants))
    r = np.array([0.3, -1.2, 0.7])
    rng = np.random.default_rng(3)
    for name, args, matrices in _pydy_forms(nlink):
        theirs = pydy_generate(*args, constants, specifieds=specifieds, **matrices)
        ours = generate_ode_function(*args, constants, specifieds=specifieds,
                                     generator=generator, **matrices)
        typed = generate_ode_function(*args, constants, specifieds=specifieds,
                                      generator=generator, constants_arg_type="array",
                                      specifieds_arg_type="function", time_first=True,
                                      **matrices)
        for _ in range(2):
            x = rng.normal(size=6)
            expected = np.array(theirs(x, 0.1, r, values))
            for got in (ours(x, 0.1, r, values), ours(x, 0.1, r, dict(zip(constants, values))),
                        ours(x, 0.1, dict(zip(specifieds, r)), values),
                        typed(0.1, x, lambda x, t: r, values)):
                np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12, err_msg=name)


def test_every_linear_solver_pydy_names_is_taken_and_bad_ones_are_named(nlink):
    from multibody.codegen.ode_function_generators import generate_ode_function

    (_, args, matrices), *_ = _pydy_forms(nlink)
    constants, specifieds = list(nlink.constants_symbols), list(nlink.specifieds_symbols)
    theirs = pydy_generate(*args, constants, specifieds=specifieds, **matrices)
    x, r, p = np.linspace(-1, 1, 6), np.ones(3), np.linspace(1, 2, len(constants))
    for solver in ("numpy", "scipy", "sympy", "sympy:LU", "sympy:CRAMER", "sympy:CH"):
        ours = generate_ode_function(*args, constants, specifieds=specifieds, generator="cython",
                                     linear_sys_solver=solver, **matrices)
        np.testing.assert_allclose(ours(x, 0.0, r, p), theirs(x, 0.0, r, p), rtol=1e-12)
    with pytest.raises(ValueError, match=r"sympy:FOO is not a valid solver.*CRAMER"):
        generate_ode_function(*args, constants, specifieds=specifieds,
                              linear_sys_solver="sympy:FOO", **matrices)
    with pytest.raises(ValueError, match="'lapack' is not a valid solver"):
        generate_ode_function(*args, constants, specifieds=specifieds,
                              linear_sys_solver="lapack", **matrices)
    with pytest.raises(NotImplementedError, match="inside the compiled code"):
        generate_ode_function(*args, constants, specifieds=specifieds,
                              linear_sys_solver=np.linalg.solve, **matrices)


def test_what_the_arguments_leave_out_is_named(nlink):
    from multibody.codegen.ode_function_generators import generate_ode_function

    (_, args, matrices), *_ = _pydy_forms(nlink)
    constants, specifieds = sorted(nlink.constants_symbols, key=str), nlink.specifieds_symbols
    with pytest.raises(ValueError, match=r"constant\(s\) g, which constants does not list"):
        generate_ode_function(*args, [c for c in constants if str(c) != "g"],
                              specifieds=specifieds, **matrices)
    with pytest.raises(ValueError, match="give them as specifieds="):
        generate_ode_function(*args, constants, **matrices)
    with pytest.raises(ValueError, match=r"mass_matrix has shape \(6, 6\).*need \(3, 3\)"):
        generate_ode_function(*args, constants, specifieds=specifieds,
                              mass_matrix=matrices["mass_matrix"],
                              coordinate_derivatives=sm.Matrix(args[2]))


def test_astrobee_imports_and_simulates():
    from multibody.codegen.ode_function_generators import generate_ode_function  # noqa: F401

    m = astrobee()
    sys = System(m.kane)
    sys.constants = m.constants
    sys.times = m.times
    sys.initial_conditions = m.initial_conditions
    sys.specifieds = m.specifieds
    states = sys.integrate()
    # no loads, equal moments of inertia: it drifts at 0.2 m/s and spins at 0.5 rad/s
    # about N.z (the body's z, q1 = q2 = 0 throughout)
    t = m.times
    np.testing.assert_allclose(states[:, 0], 0.2 * t, atol=1e-9)
    np.testing.assert_allclose(states[:, 5], 0.5 * t, atol=1e-7)
    np.testing.assert_allclose(states[:, [1, 2, 3, 4]], 0.0, atol=1e-9)
    from multibody.viz import Box, Scene, VisualizationFrame

    l = 0.32
    shapes = [Box(l, (1 / 2) * l, (2 / 3) * l, color="black", name="body_m_shape"),
              Box(l, (1 / 4) * l, l, color="green", name="body_l_shape"),
              Box(l, (1 / 4) * l, l, color="green", name="body_r_shape")]
    offsets = [(1 / 6) * l * m.B.z, (3 / 8) * l * -m.B.y, (3 / 8) * l * m.B.y]
    frames = [VisualizationFrame(f"Body_{i}", m.B, m.C.locatenew(f"C_{i}", offset), shape)
              for i, (offset, shape) in enumerate(zip(offsets, shapes))]
    scene = Scene(m.ISS, m.O, system=sys)
    scene.visualization_frames = frames
    assert "<html" in scene.to_html(axes_arrow_length=1.0).lower()


def test_carvallo_whipple_generates_with_cramers_solver_and_refuses_its_initial_state():
    m = carvallo_whipple()
    sys = System(m.kane)
    sys.constants = m.constants
    sys.times = m.times
    rhs = sys.generate_ode_function(generator="cython", linear_sys_solver="sympy:CRAMER")
    assert rhs is sys.evaluate_ode_function
    assert rhs.options["linear_sys_solver"] == "sympy:CRAMER"
    sys.initial_conditions = m.initial_conditions
    # u1 = 4.6 m/s with yaw q3 = 0: the rear contact's velocity constraint
    # u1 cos q3 + u2 sin q3 (+ ...) = 0 does not hold, and nothing may change u1
    with pytest.raises(ConstraintError):
        sys.integrate()
    x = np.array([m.initial_conditions.get(s, 0.0) for s in sys.states])
    r = np.zeros(len(sys.specifieds_symbols))
    p = dict(m.constants)
    assert np.isfinite(rhs(x, 0.0, r, p)).all()
