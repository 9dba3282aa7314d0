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
"""

import importlib.util
import re
import sys
import types
from pathlib import Path

import pytest

from multibody.errors import MissingConstantError

pytest.importorskip("pydy")

_HERE = Path(__file__).resolve().parent
if str(_HERE) not in sys.path:
    sys.path.insert(0, str(_HERE))

_PYDY = Path(importlib.util.find_spec("pydy").origin).parent

#: (file inside the pydy package, the package its relative imports start from)
FILES = {
    "system": ("tests/test_system.py", "pydy.tests"),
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
        def missing():
            raise error
        return {f"test_{key}__import": missing}
    found = {}
    expected = NEEDS_A_CONSTANT_DEFAULT.get(key, {})
    for name, obj in vars(module).items():
        if isinstance(obj, type) and name.startswith("Test"):
            if "__init__" in vars(obj):
                for method in (m for m in vars(obj) if m.startswith("test")):
                    found[f"test_{key}__{name}__{method}"] = _mark(
                        _method_runner(obj, method), expected.get(f"{name}::{method}"))
            else:
                for method in (m for m in vars(obj) if m.startswith("test")):
                    if f"{name}::{method}" in expected:
                        setattr(obj, method, _mark(getattr(obj, method),
                                                   expected[f"{name}::{method}"]))
                found[f"Test_{key}__{name}"] = obj
        elif callable(obj) and name.startswith("test") and isinstance(obj, types.FunctionType):
            found[f"test_{key}__{name}"] = _mark(obj, expected.get(name))
    return found


def _mark(function, also: str | None):
    """An expected failure (strict) for a test that integrates without a constant's value."""
    if also is None:
        return function
    return pytest.mark.xfail(strict=True, raises=MissingConstantError,
                             reason="a constant has no value: multibody never defaults one "
                                    "(PyDy uses 1.0)" + also)(function)


for _key in FILES:
    globals().update(_collect(_key))
