"""PyDy 0.9.4's own test suite, run against multibody with only its imports renamed.

The test files are read from the installed ``pydy`` package (a test
dependency; nothing of PyDy is copied here). Their relative imports of
``pydy.system``, ``pydy.viz.*`` are redirected to ``multibody``; the models
they import are PyDy's, wrapped in :class:`multibody.System`
(``pydy_models.py``), and ``pydy.utils`` stays PyDy's (test plumbing only).
Not one other character of the files is changed.

The class in ``test_visualization_frame_scene.py`` defines ``__init__``, so
pytest would collect none of its methods (under PyDy too); they are run as
pytest runs methods, with a fresh instance for each.

Tests that fail only because a constant has no value are expected failures
(strict: if one starts passing, this file must be updated): multibody never
defaults a constant, where PyDy silently uses 1.0.

One more expected failure (strict), for another reason: PyDy's
``TestScene::test_generate_simulation_dict`` expects ``x(0.01)`` as
``scipy.integrate.odeint`` computes it at its default tolerances,
0.0906240547, to a relative 1e-7; the exact value (the closed form of the
mass-spring-damper) is 0.0906240674, 1.4e-7 away, and multibody's is within
1e-14 of it. :func:`test_pydys_scene_test_expects_odeints_error` proves both
and that nothing else in the test differs.

PyDy's viz tests write ``pydy-resources/`` and JSON files into the current
directory and their teardown deletes ``*.json`` there: every test here runs
in a temporary directory of its own.
"""

import importlib.util
import re
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from multibody.errors import MissingConstantError
from multibody.viz.scene import Scene

pytest.importorskip("pydy")

_HERE = Path(__file__).resolve().parent
if str(_HERE) not in sys.path:
    sys.path.insert(0, str(_HERE))

_PYDY = Path(importlib.util.find_spec("pydy").origin).parent

#: (file inside the pydy package, the package its relative imports start from)
FILES = {
    "system": ("tests/test_system.py", "pydy.tests"),
    "shapes": ("viz/tests/test_shapes.py", "pydy.viz.tests"),
    "scene": ("viz/tests/test_scene.py", "pydy.viz.tests"),
    "visualization_frame_scene": ("viz/tests/test_visualization_frame_scene.py",
                                  "pydy.viz.tests"),
}

#: Where each PyDy module's import goes instead.
REDIRECT = {
    "pydy.system": "multibody.system",
    "pydy.models": "pydy_models",
    "pydy.utils": "pydy.utils",
    "pydy.viz.shapes": "multibody.viz.shapes",
    "pydy.viz.scene": "multibody.viz.scene",
    "pydy.viz.visualization_frame": "multibody.viz.visualization_frame",
    "pydy.viz.camera": "multibody.viz.camera",
    "pydy.viz.light": "multibody.viz.light",
}

#: Tests that fail because a constant has no value (PyDy: 1.0), with what else
#: differs: with 1.0 given for the missing constants, test_specifieds and
#: test_c_contiguous pass; test_integrate then still fails on its comparison of
#: integrate() (multibody's own integrator) with odeint's result to 1e-7
#: relative: at t = 0.0101 multibody gives 5.084344e-05, the exact solution is
#: 5.08434e-05, odeint 5.083105e-05.
NEEDS_A_CONSTANT_DEFAULT = {
    "system": {"TestSystem::test_integrate": " (and it compares integrate() with odeint to "
                                             "1e-7 relative; multibody's default integrator "
                                             "is closer to the exact solution than odeint)",
               "TestSystem::test_specifieds": "",
               "TestSystem::test_c_contiguous": ""},
}

#: Tests whose expected number is odeint's approximation, further from the exact value
#: than the test's tolerance (see test_pydys_scene_test_expects_odeints_error).
EXPECTS_ODEINTS_ERROR = {
    "scene": {"TestScene::test_generate_simulation_dict"},
}


@pytest.fixture(autouse=True)
def _in_a_temporary_directory(tmp_path, monkeypatch):
    # Set up before the classes' setup_method and undone after their teardown_method
    # (a module's autouse fixture encloses the class's own), so teardown's
    # glob("*.json") deletions happen here, never in the directory pytest was started in.
    monkeypatch.chdir(tmp_path)
    yield
    assert Path.cwd() == tmp_path


def _absolute(package: str, dots: str, name: str) -> str:
    base = package.split(".")
    if len(dots) > 1:
        base = base[:-(len(dots) - 1)]
    return ".".join(base + [name])


def _renamed(source: str, package: str) -> str:
    """``source`` with each ``from ..x import`` line pointed at multibody."""
    def replace(match):
        target = _absolute(package, match.group(2), match.group(3))
        if target not in REDIRECT:
            raise KeyError(f"no redirect for {target} (in {match.group(0)!r})")
        return f"{match.group(1)}from {REDIRECT[target]} import"
    return re.sub(r"^(\s*)from (\.+)([\w.]+) import", replace, source, flags=re.M)


def load(key: str) -> types.ModuleType:
    path, package = FILES[key]
    source = _renamed((_PYDY / path).read_text(), package)
    module = types.ModuleType(f"pydy_suite_{key}")
    module.__file__ = str(_PYDY / path)
    exec(compile(source, module.__file__, "exec"), module.__dict__)
    return module


def _method_runner(cls, name):
    def run():
        getattr(cls(), name)()   # a fresh instance per method, as pytest does
    run.__name__ = f"test_{cls.__name__}_{name}"
    return run


def _collect(key: str) -> dict:
    try:
        module = load(key)
    except ImportError as error:   # a viz module multibody does not have yet
        reason = error  # `error` is unbound when the except block ends

        def missing():
            raise reason
        return {f"test_{key}__import": missing}
    found = {}

    def why(test: str) -> tuple[str, str] | None:
        if test in NEEDS_A_CONSTANT_DEFAULT.get(key, {}):
            return "constant", NEEDS_A_CONSTANT_DEFAULT[key][test]
        if test in EXPECTS_ODEINTS_ERROR.get(key, set()):
            return "odeint", ""
        return None

    for name, obj in vars(module).items():
        if isinstance(obj, type) and name.startswith("Test"):
            if "__init__" in vars(obj):
                for method in (m for m in vars(obj) if m.startswith("test")):
                    found[f"test_{key}__{name}__{method}"] = _mark(
                        _method_runner(obj, method), why(f"{name}::{method}"))
            else:
                for method in (m for m in vars(obj) if m.startswith("test")):
                    if why(f"{name}::{method}"):
                        setattr(obj, method, _mark(getattr(obj, method),
                                                   why(f"{name}::{method}")))
                found[f"Test_{key}__{name}"] = obj
        elif callable(obj) and name.startswith("test") and isinstance(obj, types.FunctionType):
            found[f"test_{key}__{name}"] = _mark(obj, why(name))
    return found


def _mark(function, why: tuple[str, str] | None):
    """A strict expected failure, for one of the two reasons this file documents."""
    if why is None:
        return function
    reason, also = why
    if reason == "constant":
        return pytest.mark.xfail(strict=True, raises=MissingConstantError,
                                 reason="a constant has no value: multibody never defaults "
                                        "one (PyDy uses 1.0)" + also)(function)
    return pytest.mark.xfail(strict=True, raises=AssertionError,
                             reason="PyDy expects odeint's x(0.01), 1.4e-7 from the exact "
                                    "value multibody computes (see "
                                    "test_pydys_scene_test_expects_odeints_error)")(function)


for _key in FILES:
    globals().update(_collect(_key))


def test_pydys_scene_test_expects_odeints_error():
    """Why ``TestScene::test_generate_simulation_dict`` fails, and that nothing else does.

    PyDy's test expects the block at ``x(0.01)`` where odeint (PyDy's
    integrator) puts it; multibody puts it where the closed form does. Every
    other number of that test's expected data is multibody's to 1e-15.
    """
    from scipy.integrate import odeint

    text = (_PYDY / "viz/tests/test_scene.py").read_text()
    (expected,) = {float(v) for v in re.findall(r"\b0\.0906\d+", text)}   # what it expects
    case = load("scene").TestScene()
    case.setup_method()
    scene = Scene(case.ref_frame, case.origin, case.viz_frame, system=case.sys)
    info = scene._generate_simulation_dict()
    frame, camera, light = (np.array(info[id(item)]) for item in
                            (case.viz_frame, scene.cameras[0], scene.lights[0]))
    for matrices, position in ((frame, [[0.1, 0, 0], [expected, 0, 0]]),
                               (camera, [[0, 0, 10]] * 2), (light, [[0, 0, 10]] * 2)):
        assert matrices.shape == (2, 16)
        np.testing.assert_allclose(matrices[:, :12], np.tile(np.eye(4)[:3].ravel(), (2, 1)),
                                   atol=1e-15)
        np.testing.assert_allclose(matrices[:, 15], 1.0)
        np.testing.assert_allclose(matrices[:, 12:15], position, rtol=2e-7, atol=1e-15)
    # m x'' = m g - k x - c v with m, k, c, g = 1, 2, 3, 9.8 and x(0), v(0) = 0.1, -1
    exact = 4.9 - 10.6 * np.exp(-0.01) + 5.8 * np.exp(-0.02)
    assert abs(frame[1, 12] - exact) < 1e-14
    by_odeint = odeint(lambda x, t: [x[1], 9.8 - 2.0 * x[0] - 3.0 * x[1]], [0.1, -1.0],
                       [0.0, 0.01])[1, 0]
    assert abs(by_odeint - expected) < 1e-14 * expected
    assert abs(expected - exact) > 1e-7 * exact        # beyond the test's rtol of 1e-7
