"""No compiler: NumPy with one warning; a compiler error: raised with its message."""

import warnings

import numpy as np
import pytest

from multibody.codegen import CompilerError, build_engine
from multibody.codegen.c_engine import CompilerNotFoundError
from multibody.models import mass_spring_damper, multidof_holonomic


def test_no_compiler_falls_back_with_one_warning(seed_model, monkeypatch):
    system = multidof_holonomic(seed_model)
    system.times = np.linspace(0.0, 2.0, 21)
    compiled = system.integrate()
    monkeypatch.setenv("MULTIBODY_CC", "/nonexistent")
    fallback = multidof_holonomic(seed_model)
    fallback.times = system.times
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        x = fallback.integrate()
        fallback.integrate(method="DOP853")
        fallback.rhs(np.zeros(6))
    assert len(caught) == 1, [str(w.message) for w in caught]
    assert "no working C compiler" in str(caught[0].message)
    assert type(next(iter(fallback._engines.values()))).__name__ == "NumpyEngine"
    np.testing.assert_allclose(x, compiled, atol=1e-7)


def test_disabled_by_environment(monkeypatch):
    monkeypatch.setenv("MULTIBODY_DISABLE_C", "1")
    with pytest.warns(RuntimeWarning, match="no working C compiler"):
        engine = build_engine(mass_spring_damper().equations, {})
    assert type(engine).__name__ == "NumpyEngine"
    with pytest.raises(CompilerNotFoundError):
        build_engine(mass_spring_damper().equations, {}, backend="c")


def test_compiler_error_is_shown(monkeypatch):
    monkeypatch.setenv("MULTIBODY_CFLAGS", "-O2 -include /nonexistent/multibody_missing.h")
    with pytest.raises(CompilerError, match=r"multibody_missing\.h") as info:
        build_engine(mass_spring_damper().equations, {})
    assert "No such file" in str(info.value)
