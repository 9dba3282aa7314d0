"""The seed port gives PyDy's trajectories to 1e-6 at every output time.

Reference data: ``tests/data/pydy_seed.npz``, written by
``tests/data/make_reference.py`` from an independent PyDy run (odeint at
rtol = atol = 1e-12; PyDy's default tolerances are themselves 3.3e-6 off on
the q1 = 5 variant).
"""

import os
import runpy
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = np.load(ROOT / "tests" / "data" / "pydy_seed.npz")


@pytest.fixture(scope="module")
def port(tmp_path_factory):
    """The namespace of the ported seed script after it ran (in a temporary folder)."""
    folder = tmp_path_factory.mktemp("port")
    here = os.getcwd()
    os.chdir(folder)
    try:
        namespace = runpy.run_path(str(ROOT / "examples" / "multidof_holonomic.py"))
    finally:
        os.chdir(here)
    namespace["folder"] = folder
    return namespace


def test_port_runs_and_matches_pydy(port):
    assert "multibodyViewer" in (port["folder"] / "multidof_holonomic.html").read_text()
    x = port["x"]
    assert x.shape == (500, 6)
    np.testing.assert_array_equal(port["sys"].times, REFERENCE["times"])
    assert np.abs(x - REFERENCE["function_for_tuple"]).max() < 1e-6


@pytest.mark.parametrize("case", ["constants", "array", "function_per_symbol",
                                  "function_for_tuple"])
def test_every_specifieds_form_matches_pydy(port, case):
    ns = port
    F, T = ns["F"], ns["T"]
    forms = {
        "constants": {F: 0.0, T: 1.0},
        "array": {(F, T): np.array([0.0, 1.0])},
        "function_per_symbol": {F: ns["sin_f"], T: 1.0},
        "function_for_tuple": {(F, T): ns["sin_f_t"]},
    }
    sys = ns["sys"]
    sys.specifieds = forms[case]
    error = np.abs(sys.integrate() - REFERENCE[case]).max()
    assert error < 1e-6, f"{case}: max error {error:.3g}"


def test_in_place_initial_condition_edit_matches_pydy(port):
    sys, q1 = port["sys"], port["q1"]
    sys.specifieds = {(port["F"], port["T"]): port["sin_f_t"]}
    sys.initial_conditions[q1] = 5.0
    try:
        error = np.abs(sys.integrate() - REFERENCE["function_for_tuple_q1_5"]).max()
    finally:
        sys.initial_conditions[q1] = 1.0
    assert error < 1e-6


def test_specifieds_are_a_live_dict(port):
    """Like the other dicts, edits in place count at the next integrate()."""
    sys, F, T = port["sys"], port["F"], port["T"]
    sys.specifieds = {F: 0.0, T: 1.0}
    sys.specifieds[F] = port["sin_f"]  # the seed's third form, made by editing the second
    assert np.abs(sys.integrate() - REFERENCE["function_per_symbol"]).max() < 1e-6


def test_a_matrix_of_expressions_for_a_tuple(port):
    import sympy as sm
    import sympy.physics.mechanics as me

    t = me.dynamicsymbols._t
    sys, F, T = port["sys"], port["F"], port["T"]
    sys.specifieds = {(F, T): sm.Matrix([5 * sm.sin(2 * sm.pi * t), 10 * sm.cos(2 * sm.pi * t)])}
    assert np.abs(sys.integrate() - REFERENCE["function_for_tuple"]).max() < 1e-6


def test_symbolic_inputs_match_the_callable(port):
    import sympy as sm
    import sympy.physics.mechanics as me

    t = me.dynamicsymbols._t
    sys, F, T = port["sys"], port["F"], port["T"]
    sys.specifieds = {F: 5 * sm.sin(2 * sm.pi * t), T: 10 * sm.cos(2 * sm.pi * t)}
    assert np.abs(sys.integrate() - REFERENCE["function_for_tuple"]).max() < 1e-6


def test_catalog_model_is_the_seed():
    from multibody.models import multidof_holonomic

    sys = multidof_holonomic()
    assert np.abs(sys.integrate() - REFERENCE["function_for_tuple"]).max() < 1e-6


def test_default_accuracy_against_tight_reference(seed_model):
    """The defaults are at least as accurate as PyDy's (3e-7 on the seed)."""
    from multibody.models import multidof_holonomic

    sys = multidof_holonomic(seed_model)
    tight = sys.integrate(method="DOP853", rtol=1e-13, atol=1e-13)
    pydy_error = np.abs(REFERENCE["pydy_defaults"] - tight).max()
    our_error = np.abs(sys.integrate() - tight).max()
    assert our_error <= 3e-8  # 1.1e-8 measured: ten times better than PyDy's 3.0e-7
    assert our_error < pydy_error / 10
